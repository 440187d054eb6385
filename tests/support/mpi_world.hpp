#pragma once
#include "nasrl/dist/mpi.hpp"

// The MPI_COMM_WORLD communicator of this test process (set up in tests/mpi_catch_main.cpp).
nasrl::dist::MpiCommunicator& world();
