// rl::TrainerActor names everything Trainer calls on an actor: a type lacking any of it is refused
// at the trainer's template, not deep inside the rollout or the update.

#include <catch2/catch.hpp>
#include <nasrl/rl/actor.hpp>
#include <nasrl/rl/hyper_ppo.hpp>
#include <nasrl/rl/trainer_state.hpp>

using namespace nasrl;

namespace {

// Everything a trainer calls; each flag removes one member.
template <bool CriticFeatures, bool VisitParams>
struct MinimalActor {
  static constexpr bool per_architecture_std = false;
  static constexpr int critic_feature_dim = 0;
  [[nodiscard]] std::size_t groups() const { return 1; }
  void begin_iteration(core::Rng&, core::ThreadPool&) {}
  nn::DynamicMlp<float, nn::Relu>& policy(std::size_t);
  [[nodiscard]] std::size_t architecture_id(std::size_t) const { return 0; }
  template <class Out>
  void critic_features(std::size_t, Out&&) const requires CriticFeatures {}
  void refresh(core::ThreadPool&) {}
  template <class Beside>
  void accumulate(core::ThreadPool&, Beside&& beside) {
    beside();
  }
  template <class F>
  void visit_params(F&&) requires VisitParams {}
  void save(core::CheckpointWriter&, const std::string&) {}
  void load(const core::CheckpointReader&, const std::string&) {}
};

}  // namespace

TEST_CASE("TrainerActor requires critic_features and visit_params besides the iteration calls",
          "[rl][actor]") {
  STATIC_REQUIRE(rl::TrainerActor<MinimalActor<true, true>>);
  STATIC_REQUIRE_FALSE(rl::TrainerActor<MinimalActor<false, true>>);
  STATIC_REQUIRE_FALSE(rl::TrainerActor<MinimalActor<true, false>>);
  STATIC_REQUIRE(rl::TrainerActor<rl::FixedActor<float>>);
  STATIC_REQUIRE(rl::TrainerActor<rl::GhnActor<float, 4>>);
}
