#pragma once
#include "nasrl/dist/mpi.hpp"

// The MPI_COMM_WORLD communicator of this test process (set up in main.cpp).
nasrl::dist::MpiCommunicator& world();
