// The main job's exported policy on the Crazyflie's microcontroller, emulated: the bare-metal
// harness of tests/qemu_m4 runs it on QEMU's netduinoplus2 (an STM32F405, Cortex-M4F) on
// observations recorded in flight (the simulator flown by the policy, every 30th observation, as
// tests/deploy_flight records them), and the actions are compared with the host's:
//  - both without FP contraction: bit for bit;
//  - the firmware's flags (-Os with contraction, fused multiply-adds): within a bound in ULPs;
// and one call's executed instructions are counted in QEMU's trace (-singlestep: one instruction
// per translation block, logged once per execution; QEMU models no cycles).

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cfloat>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nasrl/env/bullet/quadrotor_error_integral.hpp>
#include <nasrl/eval/evaluate.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "compiled_c.hpp"

using namespace nasrl;
using env::bullet::QuadrotorConfig;
using env::bullet::QuadrotorWithGoalShift;
using env::bullet::Scenario;
namespace fs = std::filesystem;
namespace cf = nasrl_crazyflie_test;

namespace {

using Observation = std::array<float, NASRL_OBS_DIM>;
using Bits = std::array<std::uint32_t, NASRL_ACT_DIM>;

constexpr int episodes = 20;
constexpr int keep_every = 30;
constexpr int counted_calls = 100;

// The observations the policy met flying the simulator (with the goal shift, as the main job
// judges it), every keep_every-th step of each episode.
std::vector<Observation> record_flight(const cf::App& app) {
  QuadrotorWithGoalShift env(QuadrotorConfig::only(Scenario::static_goal));
  std::vector<Observation> visited;
  for (int k = 0; k < episodes; ++k) {
    auto obs = env.reset(eval::episode_seed(2024, k));
    for (int t = 0; t < env.max_episode_steps(); ++t) {
      Observation o;
      for (int i = 0; i < NASRL_OBS_DIM; ++i) o[i] = static_cast<float>(obs[i]);
      if (t % keep_every == 0) visited.push_back(o);
      float act[NASRL_ACT_DIM];
      app.policy(o.data(), act);
      const auto step = env.step(Eigen::Map<Eigen::Vector4f>(act).cast<double>());
      obs = step.observation;
      if (step.terminated || step.truncated) break;
    }
  }
  return visited;
}

// The observations as C, exact (hex float literals).
fs::path write_observations(const std::vector<Observation>& observations, std::size_t count,
                            const fs::path& path) {
  std::ofstream out(path);
  out << "const float nasrl_observations[][" << NASRL_OBS_DIM << "] = {\n";
  char literal[32];
  for (std::size_t n = 0; n < count; ++n) {
    out << "  {";
    for (const float v : observations[n]) {
      std::snprintf(literal, sizeof literal, "%af, ", static_cast<double>(v));
      out << literal;
    }
    out << "},\n";
  }
  out << "};\nconst int nasrl_observation_count = " << count << ";\n";
  return path;
}

std::uint32_t bits_of(float value) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// Floats apart, counting each representable value in between once (+0 and -0 are one).
std::int64_t ulp_distance(std::uint32_t a, std::uint32_t b) {
  const auto ordered = [](std::uint32_t u) {
    return (u >> 31) != 0 ? -static_cast<std::int64_t>(u & 0x7fffffffu) : std::int64_t{u};
  };
  return std::abs(ordered(a) - ordered(b));
}

std::string run(const std::string& command, const fs::path& log, int& status) {
  status = std::system((command + " > '" + log.string() + "' 2>&1").c_str());
  return nasrl_test::read_text(log);
}

// The firmware's code generation flags (crazyflie-firmware's Makefile and tools/kbuild), with
// `contraction` appended.
std::string arm_flags(const std::string& contraction) {
  return "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=gnu11 -Os "
         "-fno-math-errno -fno-strict-aliasing -ffunction-sections -fdata-sections "
         "-fno-delete-null-pointer-checks -fomit-frame-pointer "
         "-fno-inline-functions-called-once -fno-strict-overflow -fconserve-stack -ffreestanding "
         "-Wall -Wextra -Wpedantic -Werror -Wdouble-promotion " +
         contraction;
}

// Links the harness with `observations` into `elf`.
void build_harness(const std::string& flags, const fs::path& observations, const fs::path& elf,
                   const fs::path& dir) {
  const std::string harness = NASRL_QEMU_HARNESS;
  const cf::CompileResult built = cf::run_compiler(
      "arm-none-eabi-gcc",
      flags + " " + cf::policy_flags(NASRL_MAIN_JOB_POLICY, "quad_policy") + " -I'" + harness +
          "' '" + harness + "/startup.c' '" + harness + "/harness.c' -nostdlib -T '" + harness +
          "/link.ld' -Wl,--gc-sections -o '" + elf.string() + "'",
      observations, dir, elf.stem().string());
  INFO(built.log);
  REQUIRE(built.ok);
}

const std::string qemu =
    "timeout 120 qemu-system-arm -M netduinoplus2 -display none -serial none -monitor none "
    "-semihosting-config enable=on,target=native -kernel ";

// The actions the harness printed, one line of 4 hex words per observation.
std::vector<Bits> run_harness(const fs::path& elf, const fs::path& dir) {
  int status = 0;
  const std::string output = run(qemu + "'" + elf.string() + "'", dir / "qemu.txt", status);
  INFO(output.substr(0, 2000));
  REQUIRE(status == 0);
  std::vector<Bits> actions;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    Bits bits{};
    if (std::sscanf(line.c_str(), "%8" SCNx32 " %8" SCNx32 " %8" SCNx32 " %8" SCNx32, &bits[0],
                    &bits[1], &bits[2], &bits[3]) == NASRL_ACT_DIM)
      actions.push_back(bits);
  }
  return actions;
}

struct Count {
  long mean = 0, min = 0, max = 0;
};

// Executed instructions per call of nasrl_policy_step, the policy's own function included when
// the compiler kept it (the firmware's -fno-inline-functions-called-once): QEMU's exec trace
// filtered to their addresses, one call per entry at nasrl_policy_step's first address.
Count count_instructions(const fs::path& elf, const fs::path& dir) {
  int status = 0;
  const std::string symbols =
      run("arm-none-eabi-nm -S '" + elf.string() + "'", dir / "nm.txt", status);
  REQUIRE(status == 0);
  unsigned long entry = 0;
  std::string filter;
  std::istringstream lines(symbols);
  for (std::string line; std::getline(lines, line);) {
    unsigned long address = 0, size = 0;
    char type = 0;
    char name[64] = {};
    if (std::sscanf(line.c_str(), "%lx %lx %c %63s", &address, &size, &type, name) != 4) continue;
    const std::string function = name;
    if (function != "nasrl_policy_step" && function != "quad_policy_act") continue;
    address &= ~1ul;  // a Thumb function's symbol may carry the mode bit
    if (function == "nasrl_policy_step") entry = address;
    char range[64];
    std::snprintf(range, sizeof range, "%s0x%lx+0x%lx", filter.empty() ? "" : ",", address, size);
    filter += range;
  }
  REQUIRE(entry != 0);
  const fs::path trace = dir / "trace.txt";
  run(qemu + "'" + elf.string() + "' -singlestep -d exec,nochain -dfilter " + filter + " -D '" +
          trace.string() + "'",
      dir / "qemu_trace.txt", status);
  REQUIRE(status == 0);
  char first[32];
  std::snprintf(first, sizeof first, "/%08lx/", entry);
  std::vector<long> calls;
  std::ifstream in(trace);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Trace ", 0) != 0) continue;
    if (line.find(first) != std::string::npos) calls.push_back(0);
    if (!calls.empty()) ++calls.back();
  }
  REQUIRE(calls.size() == counted_calls);
  Count count{0, *std::min_element(calls.begin(), calls.end()),
              *std::max_element(calls.begin(), calls.end())};
  for (const long c : calls) count.mean += c;
  count.mean /= static_cast<long>(calls.size());
  return count;
}

}  // namespace

TEST_CASE("On the STM32F405 (QEMU), the exported policy computes the host's actions", "[qemu]") {
  const fs::path dir = nasrl_test::scratch_dir("qemu_m4");
  const cf::App app(dir, NASRL_MAIN_JOB_POLICY, "quad_policy");
  const std::vector<Observation> observations = record_flight(app);
  REQUIRE(observations.size() >= 1000);
  std::vector<Bits> host;
  for (const Observation& o : observations) {
    float act[NASRL_ACT_DIM];
    app.policy(o.data(), act);
    host.push_back({bits_of(act[0]), bits_of(act[1]), bits_of(act[2]), bits_of(act[3])});
  }

  const fs::path all = write_observations(observations, observations.size(), dir / "flight.c");
  const fs::path first = write_observations(observations, counted_calls, dir / "flight_first.c");
  const std::string exact_flags = arm_flags("-ffp-contract=off");
  const std::string firmware_flags = arm_flags("");  // gnu11 contracts: fused multiply-adds
  build_harness(exact_flags, all, dir / "exact.elf", dir);
  build_harness(firmware_flags, all, dir / "firmware.elf", dir);
  build_harness(firmware_flags, first, dir / "firmware_count.elf", dir);
  build_harness(exact_flags, first, dir / "exact_count.elf", dir);

  const std::vector<Bits> exact = run_harness(dir / "exact.elf", dir);
  REQUIRE(exact.size() == host.size());
  std::size_t differing = 0;
  for (std::size_t n = 0; n < host.size(); ++n) differing += exact[n] == host[n] ? 0 : 1;
  CHECK(differing == 0);

  const std::vector<Bits> fused = run_harness(dir / "firmware.elf", dir);
  REQUIRE(fused.size() == host.size());
  std::int64_t worst_ulp = 0;
  double worst_abs = 0.0;
  std::size_t fused_differing = 0;
  for (std::size_t n = 0; n < host.size(); ++n) {
    fused_differing += fused[n] == host[n] ? 0 : 1;
    for (int i = 0; i < NASRL_ACT_DIM; ++i) {
      float a = 0.0f, b = 0.0f;
      std::memcpy(&a, &fused[n][i], sizeof a);
      std::memcpy(&b, &host[n][i], sizeof b);
      worst_ulp = std::max(worst_ulp, ulp_distance(fused[n][i], host[n][i]));
      worst_abs = std::max(worst_abs, std::abs(static_cast<double>(a) - b));
    }
  }
  const Count firmware = count_instructions(dir / "firmware_count.elf", dir);
  const Count plain = count_instructions(dir / "exact_count.elf", dir);
  // Near a zero action the ULP is tiny: the bound is in ULPs of 1, the actions' scale.
  const double ulps_of_one = worst_abs / FLT_EPSILON;
  WARN("on " << host.size() << " observations recorded in flight: without FP contraction "
             << differing << " differ from the host's actions; with the firmware's flags "
             << fused_differing << " differ, by at most " << worst_abs << " (" << ulps_of_one
             << " ULPs of 1, " << worst_ulp << " ULPs of the action). Instructions per call ("
             << counted_calls << " calls): " << firmware.mean << " (" << firmware.min << ".."
             << firmware.max << ") with the firmware's flags, " << plain.mean << " (" << plain.min
             << ".." << plain.max << ") without contraction");
  CHECK(ulps_of_one <= 8.0);
  CHECK(firmware.max <= 5000);
  fs::remove_all(dir);
}
