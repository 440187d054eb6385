"""The README's quick tour in Python: HyperPPO over a small search space on Pendulum, every
architecture evaluated, the 80 % pick exported as a C header.

    eval "$(scripts/python | tail -1)"      # builds nasrl, prints the PYTHONPATH line
    python3 python/examples/hyperppo_pendulum.py [--steps 300000] [--out pendulum_policy.h]
"""

import argparse

import nasrl


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300_000, help="training env steps")
    parser.add_argument("--out", default="pendulum_policy.h", help="the exported C header")
    args = parser.parse_args()

    space = nasrl.SearchSpace.mlp([4, 8, 16, 32], max_depth=2)  # 4 + 16 architectures
    # The reference defaults (docs/design.md §5), then a small Pendulum setup.
    config = nasrl.PpoConfig(num_envs=32, meta_batch=8, epochs=8, learning_rate=1e-3, gamma=0.95)
    run = nasrl.HyperPpo(space, config, env="pendulum", seed=42, env_seed=1)

    def report(stats):
        if stats["iteration"] % 50 == 0:
            print(f"return {stats['mean_episode_return']:.1f}")

    run.train(args.steps, report)

    table = nasrl.eval.evaluate_all(run, episodes=3, num_envs=64, env_seed=2)
    picks = nasrl.eval.select_thresholds(table, [90, 80])
    pick = picks.at(80)
    print(f"max {picks.max.arch} ({picks.max.mean_return:.1f}), 80 % {pick.arch} with "
          f"{pick.params} parameters ({pick.mean_return:.1f})")
    policy = run.ghn.estimate(pick.arch)
    report = nasrl.deploy.export_c_header(policy, run.obs_norm, args.out, "pendulum_policy")
    print(f"{args.out}: {report['flash_bytes']} bytes of flash, {report['stack_bytes']} of stack")


if __name__ == "__main__":
    main()
