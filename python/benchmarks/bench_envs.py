"""The Python layer's overhead, measured against the C++ benchmarks in the same run.

    python3 python/benchmarks/bench_envs.py [--bench-env build/benchmarks/bench_env] [--rounds 3]

Alternates, per round, the C++ benchmark (bench_env, Google Benchmark) and the same loop from
Python:
  * VecEnv quadrotor, 64 envs, 2 threads, uniform random actions drawn each step (NumPy in Python,
    core::Rng in C++): env steps per second, Python / C++ (goal >= 0.9);
  * one env's step: Pendulum (the action's sign flipped each step) and Quadrotor (random actions),
    microseconds per step, Python minus C++ (goal <= 2 us).
Figures go to benchmarks/README ("python"), with the CPU and date.
"""

import argparse
import json
import pathlib
import subprocess
import time

import numpy as np

import nasrl

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cpp_rate(bench_env, name, min_time):
    done = subprocess.run(
        [bench_env, f"--benchmark_filter=^{name}$", "--benchmark_format=json",
         f"--benchmark_min_time={min_time}"],
        capture_output=True, text=True, check=True)
    (row,) = json.loads(done.stdout)["benchmarks"]
    return row["steps_per_s"]


def python_vec_rate(seconds):
    envs = nasrl.envs.VecEnv("quadrotor", 64, seed=1, threads=2)
    envs.reset()
    rng = np.random.default_rng(5)
    step, steps, start = envs.step, 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            step(rng.uniform(-1.0, 1.0, (64, 4)))
        steps += 100
    return steps * 64 / (time.perf_counter() - start)


def python_pendulum_rate(seconds):
    env = nasrl.envs.Pendulum()
    env.reset(seed=1)
    actions = [np.array([0.3]), np.array([-0.3])]
    step, steps, start = env.step, 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for k in range(1000):
            if step(actions[k & 1])[3]:
                env.reset()
        steps += 1000
    return steps / (time.perf_counter() - start)


def python_quadrotor_rate(seconds):
    env = nasrl.envs.Quadrotor()
    env.reset(seed=0)
    actions = list(np.random.default_rng(4).uniform(-1.0, 1.0, (1000, 4)))
    step, steps, start = env.step, 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for action in actions:
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                env.reset()
        steps += len(actions)
    return steps / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench-env", default=str(ROOT / "build" / "benchmarks" / "bench_env"))
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=2.0, help="per measurement")
    args = parser.parse_args()
    cases = [
        ("VecEnv quadrotor 64 envs", "BM_QuadrotorVecEnvRandom/threads:2/real_time", python_vec_rate),
        ("Pendulum step", "BM_PendulumStep", python_pendulum_rate),
        ("Quadrotor step", "BM_QuadrotorStepRandom/randomize:0", python_quadrotor_rate),
    ]
    for label, name, measure in cases:
        for round_ in range(args.rounds):
            cpp = cpp_rate(args.bench_env, name, args.seconds)
            python = measure(args.seconds)
            overhead_us = 1e6 / python - 1e6 / cpp
            print(f"{label:26s} round {round_ + 1}: C++ {cpp:12.0f} steps/s, Python {python:12.0f}"
                  f" steps/s, ratio {python / cpp:.3f}, {overhead_us:+.2f} us per call")


if __name__ == "__main__":
    main()
