#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nasrl/core/rng.hpp>
#include <nasrl/deploy/c_header.hpp>
#include <string>
#include <vector>

using namespace nasrl;
namespace fs = std::filesystem;

namespace {

constexpr int samples = 1000;

// A fresh directory per test case and process, so parallel test runs do not collide.
fs::path scratch_dir(const std::string& label) {
  const fs::path dir = fs::temp_directory_path() / ("nasrl_deploy_" + label + "_" +
                                                    std::to_string(static_cast<long>(::getpid())));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Observation statistics with per-entry offsets and scales, so normalisation matters.
rl::RunningNorm<> fitted_norm(Index dim, double clip, core::Rng& rng) {
  rl::RunningNorm<> norm(dim, clip);
  Matrix<double> batch(dim, 500);
  for (Index i = 0; i < dim; ++i) {
    const double offset = rng.uniform(-3.0, 3.0);
    const double scale = std::exp(rng.uniform(-2.0, 2.0));
    for (Index j = 0; j < batch.cols(); ++j) batch(i, j) = offset + scale * rng.normal();
  }
  norm.update(batch);
  return norm;
}

// The C program reads observations (obs_dim floats each) and writes one action per line.
std::string driver_source(const std::string& name) {
  const std::string macro = [&] {
    std::string upper = name;
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return upper;
  }();
  return "#include <stdio.h>\n#include \"" + name + ".h\"\n" +
         "static int read_observation(FILE* in, float obs[" + macro +
         "_OBS_DIM]) {\n"
         "  int i;\n"
         "  for (i = 0; i < " +
         macro +
         "_OBS_DIM; ++i)\n"
         "    if (fscanf(in, \"%f\", &obs[i]) != 1) return 0;\n"
         "  return 1;\n"
         "}\n"
         "int main(int argc, char** argv) {\n"
         "  float obs[" +
         macro +
         "_OBS_DIM];\n"
         "  float act[" +
         macro +
         "_ACT_DIM];\n"
         "  FILE* in;\n"
         "  FILE* out;\n"
         "  int i;\n"
         "  if (argc != 3) return 2;\n"
         "  in = fopen(argv[1], \"r\");\n"
         "  out = fopen(argv[2], \"w\");\n"
         "  if (!in || !out) return 3;\n"
         "  while (read_observation(in, obs)) {\n"
         "    " +
         name +
         "_act(obs, act);\n"
         "    for (i = 0; i < " +
         macro +
         "_ACT_DIM; ++i) fprintf(out, \"%.9g \", (double)act[i]);\n"
         "    fprintf(out, \"\\n\");\n"
         "  }\n"
         "  fclose(in);\n"
         "  return fclose(out) == 0 ? 0 : 4;\n"
         "}\n";
}

}  // namespace

TEST_CASE("An exported C header compiles with cc -std=c99 and matches the library's forward",
          "[deploy]") {
  struct Shape {
    const char* name;
    Index obs_dim;
    std::vector<Index> hidden;
    Index act_dim;
  };
  const Shape shape =
      GENERATE(Shape{"quad_small", 18, {16}, 4}, Shape{"quad_deep", 18, {64, 64}, 4},
               Shape{"linear_policy", 3, {}, 1});
  INFO("policy " << shape.name);
  core::Rng rng(11);
  nn::DynamicMlp<float, nn::Relu> policy(shape.obs_dim, shape.hidden, shape.act_dim);
  policy.init_fan_in_uniform(rng);
  // Larger output weights push some actions past +-1, so the clipping is exercised.
  policy.weight(policy.num_layers() - 1).value *= 3.0f;
  const rl::RunningNorm<> norm = fitted_norm(shape.obs_dim, 3.0, rng);

  const fs::path dir = scratch_dir(shape.name);
  const auto report =
      deploy::export_c_header(policy, norm, dir / (std::string(shape.name) + ".h"), shape.name);
  const std::string header = read_text(dir / (std::string(shape.name) + ".h"));
  CHECK(header.find("#include") == std::string::npos);
  CHECK(header.find(std::to_string(report.weight_bytes) + " bytes") != std::string::npos);
  CHECK(header.find(std::to_string(report.stack_bytes) + " bytes") != std::string::npos);

  // Observations up to 4 standard deviations out, so that some normalised entries hit the clip.
  Batch<float> obs(shape.obs_dim, samples);
  const Vector<double> std_dev = norm.variance().cwiseSqrt();
  {
    std::ofstream file(dir / "obs.txt");
    for (Index j = 0; j < samples; ++j) {
      for (Index i = 0; i < shape.obs_dim; ++i) {
        obs(i, j) = static_cast<float>(norm.mean()[i] + 1.5 * std_dev[i] * rng.normal());
        char text[32];
        std::snprintf(text, sizeof(text), "%.9g ", static_cast<double>(obs(i, j)));
        file << text;
      }
      file << '\n';
    }
  }
  {
    std::ofstream file(dir / "main.c");
    file << driver_source(shape.name);
  }
  const std::string compile = "cc -std=c99 -Wall -Wextra -Werror -pedantic -o '" +
                              (dir / "driver").string() + "' '" + (dir / "main.c").string() +
                              "' 2> '" + (dir / "cc.log").string() + "'";
  const int compiled = std::system(compile.c_str());
  INFO("compiler output:\n" << read_text(dir / "cc.log"));
  REQUIRE(compiled == 0);
  const std::string run = "'" + (dir / "driver").string() + "' '" + (dir / "obs.txt").string() +
                          "' '" + (dir / "act.txt").string() + "'";
  REQUIRE(std::system(run.c_str()) == 0);

  Batch<float> normalised(shape.obs_dim, samples);
  norm.normalize(obs, normalised);
  CHECK((normalised.array().abs() == 3.0f).any());
  const Batch<float> expected = policy.forward(normalised).cwiseMax(-1.0f).cwiseMin(1.0f);
  std::ifstream actions(dir / "act.txt");
  double worst = 0.0;
  int clipped = 0;
  for (Index j = 0; j < samples; ++j)
    for (Index k = 0; k < shape.act_dim; ++k) {
      double value = 0.0;
      REQUIRE(static_cast<bool>(actions >> value));
      worst = std::max(worst, std::abs(value - static_cast<double>(expected(k, j))));
      if (std::abs(expected(k, j)) == 1.0f) ++clipped;
    }
  double extra = 0.0;
  CHECK_FALSE(static_cast<bool>(actions >> extra));
  INFO("worst |C - library| = " << worst << ", clipped actions " << clipped);
  CHECK(worst <= 1e-5);
  CHECK(clipped > 0);
  CHECK(clipped < samples * shape.act_dim);
  fs::remove_all(dir);
}

TEST_CASE("export_c_header reports the bytes of weights and stack", "[deploy]") {
  core::Rng rng(3);
  nn::DynamicMlp<float, nn::Relu> policy(18, {16}, 4);
  policy.init_fan_in_uniform(rng);
  const rl::RunningNorm<18> norm;
  const fs::path dir = scratch_dir("report");
  const auto report = deploy::export_c_header(policy, norm, dir / "p.h", "p");
  // (18 + 1) * 16 + (16 + 1) * 4 = 372 parameters, plus 18 means and 18 inverse deviations.
  CHECK(report.params == 372);
  CHECK(report.weight_bytes == (372 + 36) * 4);
  CHECK(report.stack_bytes == 2 * 18 * 4);  // two buffers as wide as the 18-entry observation
  CHECK(report.total_bytes == report.weight_bytes + report.stack_bytes);

  deploy::ExportOptions exact;
  exact.ram_budget_bytes = report.total_bytes;
  CHECK_NOTHROW(deploy::export_c_header(policy, norm, dir / "p.h", "p", exact));
  fs::remove_all(dir);
}

TEST_CASE("export_c_header refuses a policy above the RAM budget and leaves the file alone",
          "[deploy]") {
  core::Rng rng(5);
  nn::DynamicMlp<float, nn::Relu> policy(18, {64, 64}, 4);
  policy.init_fan_in_uniform(rng);
  const rl::RunningNorm<18> norm;
  const fs::path dir = scratch_dir("budget");
  const fs::path path = dir / "policy.h";
  {
    std::ofstream file(path);
    file << "previous export\n";
  }
  const auto needed = deploy::export_c_header(policy, norm, dir / "probe.h", "policy");
  deploy::ExportOptions tight;
  tight.ram_budget_bytes = needed.total_bytes - 1;
  try {
    deploy::export_c_header(policy, norm, path, "policy", tight);
    FAIL("expected nasrl::Error");
  } catch (const Error& error) {
    const std::string message = error.what();
    INFO(message);
    CHECK(message.find(std::to_string(needed.total_bytes) + " bytes") != std::string::npos);
    CHECK(message.find(std::to_string(tight.ram_budget_bytes)) != std::string::npos);
  }
  CHECK(read_text(path) == "previous export\n");
  CHECK_FALSE(fs::exists(dir / "policy.h.tmp"));
  fs::remove_all(dir);
}

TEST_CASE("export_c_header refuses names that are not C identifiers", "[deploy]") {
  core::Rng rng(7);
  nn::DynamicMlp<float, nn::Relu> policy(3, {4}, 1);
  policy.init_fan_in_uniform(rng);
  const rl::RunningNorm<3> norm;
  const fs::path dir = scratch_dir("names");
  const std::string bad = GENERATE(as<std::string>{}, "", "2fast", "my-policy", "int", "a b");
  INFO("name '" << bad << "'");
  try {
    deploy::export_c_header(policy, norm, dir / "p.h", bad);
    FAIL("expected nasrl::Error");
  } catch (const Error& error) {
    CHECK(std::string(error.what()).find("'" + bad + "'") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(dir / "p.h"));
  CHECK_NOTHROW(deploy::export_c_header(policy, norm, dir / "p.h", "_Policy_2"));
  fs::remove_all(dir);
}

TEST_CASE("export_c_header checks the normaliser size against the policy", "[deploy]") {
  nn::DynamicMlp<float, nn::Relu> policy(18, {4}, 4);
  const rl::RunningNorm<3> norm;
  CHECK_THROWS_WITH(deploy::export_c_header(policy, norm, "unused.h", "p"),
                    Catch::Contains("size 3") && Catch::Contains("18"));
}
