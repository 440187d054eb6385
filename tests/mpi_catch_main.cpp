// The Catch2 main of MPI test modules: every rank runs the same test cases in the same order, so
// the collectives inside them match up. A failed check on one rank is reported by that rank.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "support/mpi_world.hpp"

namespace {
nasrl::dist::MpiCommunicator* world_communicator = nullptr;
}

nasrl::dist::MpiCommunicator& world() {
  return *world_communicator;
}

int main(int argc, char** argv) {
  nasrl::dist::MpiSession mpi(argc, argv);
  world_communicator = &mpi.world();
  return Catch::Session().run(argc, argv);
}
