#pragma once
// The examples run as one process or under `mpirun -np K` unchanged: with MPI available (CMake
// found it and defined NASRL_EXAMPLES_WITH_MPI) the communicator spans the mpirun job (a plain
// launch is a job of one rank); without it, a LocalCommunicator.

#include "nasrl/core/communicator.hpp"
#if NASRL_EXAMPLES_WITH_MPI
#include "nasrl/dist/mpi.hpp"
#endif

namespace nasrl_examples {

class JobCommunicator {
 public:
#if NASRL_EXAMPLES_WITH_MPI
  JobCommunicator(int& argc, char**& argv) : session_(argc, argv) {}
  nasrl::core::Communicator& get() {
    return session_.world();
  }
#else
  JobCommunicator(int&, char**&) {}
  nasrl::core::Communicator& get() {
    return local_;
  }
#endif

 private:
#if NASRL_EXAMPLES_WITH_MPI
  nasrl::dist::MpiSession session_;
#else
  nasrl::core::LocalCommunicator local_;
#endif
};

}  // namespace nasrl_examples
