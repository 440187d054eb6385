#!/usr/bin/env bash
# RLtools' own PPO Pendulum program (peer_rltools_ppo_pendulum) and nasrl's
# BM_PpoPendulumRltoolsConfig with RLtools' ReLU critic (critic:1), seeds 1..SEEDS, in one run:
# one process per program and seed, alternating, the order flipped every seed so that neither
# program always runs first; both with OPENBLAS_NUM_THREADS=1. Then one table: training seconds,
# env steps/s and final return per program (mean ± std over the seeds), and the ratio of rates.
#
# Usage: benchmarks/peers/rltools_side_by_side.sh [SEEDS]   (default 10; bench_ppo registers
# seeds 1-10). BUILD_DIR names the build folder (default: build/ in the repository).
# For a measurement, an idle machine and one core: taskset -c 2 benchmarks/peers/...
set -euo pipefail

die() {
  echo "$0: $*" >&2
  exit 1
}
seeds=${1:-10}
[[ $seeds =~ ^[1-9][0-9]*$ ]] || die "usage: $0 [SEEDS]"
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${BUILD_DIR:-$root/build}
rltools=$build/benchmarks/peer_rltools_ppo_pendulum
nasrl=$build/benchmarks/bench_ppo
[[ -x $rltools ]] || die "no $rltools (configure with -DNASRL_BUILD_PEER_RLTOOLS=ON, build it)"
[[ -x $nasrl ]] || die "no $nasrl"

# ldd lists libopenblas even for a program that calls none of it (Debian links without
# --as-needed), so the GEMM import is what shows that rltools_patch.cmake's include order took.
openblas=$(ldd "$rltools" | awk '/libopenblas/ {print $1, $2, $3}')
[[ -n $openblas ]] || die "$rltools does not link OpenBLAS"
nm -D --undefined-only "$rltools" | grep -qw cblas_sgemm ||
  die "$rltools imports no cblas_sgemm: RLtools' generic kernels, not OpenBLAS's"

listed=$("$nasrl" --benchmark_list_tests \
  --benchmark_filter='^BM_PpoPendulumRltoolsConfig/critic:1/')
for ((seed = 1; seed <= seeds; seed++)); do
  grep -q "/seed:$seed/" <<<"$listed" ||
    die "bench_ppo registers no BM_PpoPendulumRltoolsConfig/critic:1/seed:$seed"
done

export OPENBLAS_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Each program's output goes to a log, shown only when it fails.
quietly() {
  local log=$1
  shift
  "$@" >"$log" 2>&1 || {
    cat "$log" >&2
    die "failed: $*"
  }
}
run_rltools() {
  quietly "$work/rltools_$1.log" "$rltools" "$1"
  grep '^RESULT program=rltools ' "$work/rltools_$1.log" >"$work/rltools_$1.result" ||
    die "$rltools printed no RESULT line for seed $1"
}
run_nasrl() {
  # The trailing / keeps seed:1 from also matching seed:10.
  quietly "$work/nasrl_$1.log" "$nasrl" \
    --benchmark_filter="^BM_PpoPendulumRltoolsConfig/critic:1/seed:$1/" \
    --benchmark_out="$work/nasrl_$1.json" --benchmark_out_format=json
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for ((seed = 1; seed <= seeds; seed++)); do
  echo "seed $seed of $seeds" >&2
  if ((seed % 2)); then
    run_rltools "$seed"
    run_nasrl "$seed"
  else
    run_nasrl "$seed"
    run_rltools "$seed"
  fi
done

echo "RLtools PPO Pendulum side by side, seeds 1-$seeds, $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "cpu: $(lscpu | sed -n 's/^Model name: *//p'); nasrl $(git -C "$root" rev-parse --short HEAD)"
echo "load average before: $load_before, after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "peer_rltools_ppo_pendulum: $openblas, imports cblas_sgemm"
python3 - "$work" "$seeds" <<'PY'
import json, statistics, sys

work, seeds = sys.argv[1], int(sys.argv[2])
rows = {"RLtools": [], "nasrl": []}
for seed in range(1, seeds + 1):
    with open(f"{work}/rltools_{seed}.result") as f:
        fields = dict(kv.split("=") for kv in f.read().split()[1:])
    rows["RLtools"].append((float(fields["train_s"]), float(fields["env_steps_per_s"]),
                            float(fields["final_return"])))
    with open(f"{work}/nasrl_{seed}.json") as f:
        (run,) = json.load(f)["benchmarks"]
    if run.get("error_occurred"):
        sys.exit(f"bench_ppo seed {seed}: {run['error_message']}")
    assert run["time_unit"] == "ms"
    rows["nasrl"].append((run["real_time"] / 1e3, run["env_steps/s"], run["deterministic_return"]))

def spread(values, digits):
    std = f"{statistics.stdev(values):.{digits}f}" if len(values) > 1 else "-"
    return f"{statistics.mean(values):.{digits}f} ± {std}"

print()
print("| program | training s | env steps/s | final return | return median |")
print("|---|---:|---:|---:|---:|")
for name, runs in rows.items():
    train, rate, ret = zip(*runs)
    print(f"| {name} | {spread(train, 3)} | {spread(rate, 0)} | {spread(ret, 1)} | "
          f"{statistics.median(ret):.1f} |")
mean_rate = {name: statistics.mean(r[1] for r in runs) for name, runs in rows.items()}
ratio = mean_rate["nasrl"] / mean_rate["RLtools"]
print(f"\nenv steps/s, nasrl / RLtools (means, same run): {ratio:.2f}x")
print("final return: RLtools' own evaluation (1000 episodes), nasrl 100 deterministic episodes")
for name, runs in rows.items():
    print(f"{name} per seed (s, return): " + ", ".join(f"{t:.3f} {r:.1f}" for t, _, r in runs))
PY
