#pragma once
// Communicator: the collective operations data-parallel training needs, as an interface, so that
// trainers and evaluation work unchanged on one process (LocalCommunicator) or over MPI
// (dist::MpiCommunicator in nasrl/dist/mpi.hpp, the only place that includes <mpi.h>).
// Every rank must call the same collectives in the same order with the same sizes.
//
// On top of it: GradientAverager (all gradients of some models as one flat buffer, averaged in
// one all-reduce) and broadcast_params (parameter values from one rank to all).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

class Communicator {
 public:
  virtual ~Communicator() = default;
  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int size() const = 0;
  // In place: every rank ends with the element-wise sum over ranks.
  virtual void allreduce_sum(std::span<float> data) = 0;
  virtual void allreduce_sum(std::span<double> data) = 0;
  // `all` receives every rank's `mine` in rank order; all.size() == size() * mine.size().
  virtual void allgather(std::span<const double> mine, std::span<double> all) = 0;
  // Variable-length blobs (not for hot loops): element r is rank r's text.
  virtual std::vector<std::string> allgather(const std::string& mine) = 0;
  // Variable-length float buffers for hot loops: `all` receives every rank's `mine` in rank
  // order and `counts[r]` rank r's length; both are resized, so reusing them allocates nothing
  // once they have grown to their largest size.
  virtual void allgatherv(std::span<const float> mine, std::vector<float>& all,
                          std::vector<int>& counts) = 0;
  virtual void allgatherv(std::span<const double> mine, std::vector<double>& all,
                          std::vector<int>& counts) = 0;
  virtual void broadcast(std::span<std::byte> data, int root) = 0;
  virtual void barrier() = 0;
  // Ends every process of the job, printing `message` (a failing rank must not leave the others
  // waiting in a collective).
  [[noreturn]] void abort(const std::string& message) {
    abort_job(message);
    std::abort();  // abort_job ends the job or throws; never falls through
  }

  [[nodiscard]] bool is_root() const { return rank() == 0; }

 protected:
  virtual void abort_job(const std::string& message) = 0;
};

// One process: collectives are identities; abort throws nasrl::Error so a caller can clean up.
class LocalCommunicator final : public Communicator {
 public:
  [[nodiscard]] int rank() const override { return 0; }
  [[nodiscard]] int size() const override { return 1; }
  void allreduce_sum(std::span<float>) override {}
  void allreduce_sum(std::span<double>) override {}
  void allgather(std::span<const double> mine, std::span<double> all) override {
    require(all.size() == mine.size(), "LocalCommunicator::allgather: output of ", all.size(),
            " values, expected ", mine.size());
    std::memcpy(all.data(), mine.data(), mine.size_bytes());
  }
  std::vector<std::string> allgather(const std::string& mine) override { return {mine}; }
  void allgatherv(std::span<const float> mine, std::vector<float>& all,
                  std::vector<int>& counts) override {
    gather_own(mine, all, counts);
  }
  void allgatherv(std::span<const double> mine, std::vector<double>& all,
                  std::vector<int>& counts) override {
    gather_own(mine, all, counts);
  }
  void broadcast(std::span<std::byte>, int root) override {
    require(root == 0, "LocalCommunicator::broadcast: root ", root, ", expected 0");
  }
  void barrier() override {}

 protected:
  void abort_job(const std::string& message) override { fail(message); }

 private:
  template <class S>
  static void gather_own(std::span<const S> mine, std::vector<S>& all, std::vector<int>& counts) {
    all.assign(mine.begin(), mine.end());
    counts.assign(1, static_cast<int>(mine.size()));
  }
};

// A seed for `rank` derived from a run's seed: rank 0 keeps it (a one-rank run equals the
// undistributed one), the others get well-separated values.
inline std::uint64_t rank_seed(std::uint64_t seed, int rank) {
  if (rank == 0) return seed;
  std::uint64_t x = seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(rank));
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Averages the gradients of models over all ranks: one flat buffer, one all-reduce. The buffer
// is sized on first use and reused; every rank must visit the same parameters in the same order.
template <class Scalar>
class GradientAverager {
 public:
  template <class... Models>
  void average(Communicator& comm, Models&... models) {
    if (comm.size() == 1) return;
    std::size_t total = 0;
    (models.visit_params([&](auto& param) { total += static_cast<std::size_t>(param.size()); }),
     ...);
    if (buffer_.size() != total) buffer_.resize(total);
    std::size_t offset = 0;
    (models.visit_params([&](auto& param) {
      std::memcpy(buffer_.data() + offset, param.grad.data(),
                  static_cast<std::size_t>(param.size()) * sizeof(Scalar));
      offset += static_cast<std::size_t>(param.size());
    }),
     ...);
    comm.allreduce_sum(std::span<Scalar>(buffer_));
    const Scalar inverse = Scalar(1) / static_cast<Scalar>(comm.size());
    offset = 0;
    (models.visit_params([&](auto& param) {
      for (Index k = 0; k < param.size(); ++k)
        param.grad.data()[k] = buffer_[offset + static_cast<std::size_t>(k)] * inverse;
      offset += static_cast<std::size_t>(param.size());
    }),
     ...);
  }

  // Values exchanged per call (for communication-volume estimates).
  [[nodiscard]] std::size_t values_per_call() const { return buffer_.size(); }

 private:
  std::vector<Scalar> buffer_;
};

// Copies the parameter values of `root` into every rank's models.
template <class... Models>
void broadcast_params(Communicator& comm, int root, Models&... models) {
  if (comm.size() == 1) return;
  std::size_t bytes = 0;
  (models.visit_params([&](auto& param) {
    bytes += static_cast<std::size_t>(param.size()) *
             sizeof(typename std::remove_cvref_t<decltype(param)>::scalar_type);
  }),
   ...);
  std::vector<std::byte> buffer(bytes);
  std::size_t offset = 0;
  auto copy = [&](bool pack) {
    offset = 0;
    (models.visit_params([&](auto& param) {
      const std::size_t n = static_cast<std::size_t>(param.size()) *
                            sizeof(typename std::remove_cvref_t<decltype(param)>::scalar_type);
      if (pack)
        std::memcpy(buffer.data() + offset, param.value.data(), n);
      else
        std::memcpy(param.value.data(), buffer.data() + offset, n);
      offset += n;
    }),
     ...);
  };
  if (comm.rank() == root) copy(true);
  comm.broadcast(std::span<std::byte>(buffer), root);
  if (comm.rank() != root) copy(false);
}

// Element-wise mean over ranks, in place.
inline void allreduce_mean(Communicator& comm, std::span<double> data) {
  if (comm.size() == 1) return;
  comm.allreduce_sum(data);
  for (double& value : data) value /= static_cast<double>(comm.size());
}

}  // namespace nasrl::core
