// The op names before 0.2.0 still compile, as aliases of the current ones, for one release
// (CHANGELOG.md); a user's build sees a deprecation warning where it names them.
#include <catch2/catch.hpp>

#include <type_traits>

#include "nasrl/nn/darts/op.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
namespace darts = nasrl::nn::darts;
static_assert(std::is_same_v<darts::Zero<float>, darts::ZeroOp<float>>);
static_assert(std::is_same_v<darts::Skip<float>, darts::SkipOp<float>>);
static_assert(std::is_same_v<darts::Dense<double>, darts::DenseOp<double>>);
static_assert(std::is_same_v<darts::DenseRelu<float>, darts::DenseReluOp<float>>);
static_assert(std::is_same_v<darts::DenseTanh<float>, darts::DenseTanhOp<float>>);
static_assert(std::is_same_v<darts::Relu<float>, darts::ReluOp<float>>);
static_assert(std::is_same_v<darts::Tanh<float>, darts::TanhOp<float>>);
using OldNames = darts::OpSet<darts::Zero, darts::Skip, darts::DenseRelu, darts::Tanh>;
#pragma GCC diagnostic pop

TEST_CASE("an op set spelled with the names before 0.2.0 is the current op set", "[nn_darts]") {
  using Current = darts::OpSet<darts::ZeroOp, darts::SkipOp, darts::DenseReluOp, darts::TanhOp>;
  STATIC_REQUIRE(std::is_same_v<OldNames::Tuple<float>, Current::Tuple<float>>);
  STATIC_REQUIRE(OldNames::zero_index == Current::zero_index);
}
