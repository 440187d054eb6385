#!/usr/bin/env python3
"""Seed 000's Table I on the walker from hyperppo_walker runs (scripts/walker_table).

Reads <base>/<mode>_s<seed>/results.json for every run found and prints, per std mode, the
per-seed rows and their mean ± std: the picks (max, 80 % by min-max), Table I for the 80 % pick
(GHN estimate; PPO from scratch at the search's steps, its equal-steps peer; fine-tuned; PPO
from scratch at f and at search + f steps; all on the same episodes), PPO 64-64 from scratch (--baseline-hidden) and the export rule's answer.
  scripts/walker_table.py out/walker_table > out/walker_table/table.md
"""

import json
import statistics
import sys
from pathlib import Path


def mean_std(values):
    if not values:
        return "—"
    if len(values) == 1:
        return f"{values[0]:.1f}"
    return f"{statistics.mean(values):.1f} ± {statistics.stdev(values):.1f}"


def cell(row):
    return f"{row['mean_return']:.1f} ({100 * row['fall']:.0f} %)"


def main(base):
    runs = {}
    for path in sorted(Path(base).glob("*_s*/results.json")):
        mode, seed = path.parent.name.rsplit("_s", 1)
        runs.setdefault(mode, {})[int(seed)] = json.loads(path.read_text())
    if not runs:
        sys.exit(f"walker_table.py: no */results.json under {base}")
    first = next(iter(next(iter(runs.values())).values()))
    table_steps = first.get("table_1", {})
    print("# HyperPPO on the walker: seed 000's Table I\n")
    print(f"Search: {first['env_steps']} env steps, every architecture of the space "
          f"({first['architectures_evaluated']}) on {first['eval_episodes']} episodes, the best "
          "of each size class on 20 then 100 fresh episodes. Cells: mean return over 100 "
          "episodes (falls). Table I rows are judged on the same 100 episodes; fine-tuning "
          f"{table_steps.get('finetune_steps', '—')} steps, PPO from scratch at the fine-tuning "
          f"steps and at the search's + fine-tuning's "
          f"({table_steps.get('search_steps', 0) + table_steps.get('finetune_steps', 0)}).\n")
    columns = [
        ("max pick (GHN)", lambda r: f"{r['max']['arch']}: {cell(r['max'])}"),
        ("80 % pick (GHN)", lambda r: f"{r['min_max']['80']['arch']} ({r['min_max']['80']['params']} p): "
                                      f"{cell(r['min_max']['80'])}"),
        ("Table I: estimate", lambda r: cell(r["table_1"]["ghn_estimate"]) if "table_1" in r else "—"),
        ("PPO scratch, search steps", lambda r: cell(r["table_1"]["ppo_scratch_search_steps"])
         if "ppo_scratch_search_steps" in r.get("table_1", {}) else "—"),
        ("fine-tuned", lambda r: cell(r["table_1"]["ghn_finetuned"])
         if "ghn_finetuned" in r.get("table_1", {}) else "—"),
        ("PPO scratch, f steps", lambda r: cell(r["table_1"]["ppo_scratch_finetune_steps"])
         if "ppo_scratch_finetune_steps" in r.get("table_1", {}) else "—"),
        ("PPO scratch, search + f", lambda r: cell(r["table_1"]["ppo_scratch_all_steps"])
         if "table_1" in r else "—"),
        ("PPO 64-64 scratch", lambda r: cell(r["baseline"]) if "baseline" in r else "—"),
        ("export", lambda r: f"{r['export']['arch']} ({r['export']['params']} p, "
                             f"{r['export']['source']}): {cell(r['export'])}"),
    ]
    numbers = {
        "80 % pick (GHN)": lambda r: r["min_max"]["80"]["mean_return"],
        "max pick (GHN)": lambda r: r["max"]["mean_return"],
        "Table I: estimate": lambda r: r["table_1"]["ghn_estimate"]["mean_return"],
        "PPO scratch, search steps": lambda r: r["table_1"]["ppo_scratch_search_steps"]["mean_return"],
        "fine-tuned": lambda r: r["table_1"]["ghn_finetuned"]["mean_return"],
        "PPO scratch, f steps": lambda r: r["table_1"]["ppo_scratch_finetune_steps"]["mean_return"],
        "PPO scratch, search + f": lambda r: r["table_1"]["ppo_scratch_all_steps"]["mean_return"],
        "PPO 64-64 scratch": lambda r: r["baseline"]["mean_return"],
    }
    for mode, seeds in sorted(runs.items()):
        print(f"## {mode.upper()}\n")
        print("| seed | " + " | ".join(name for name, _ in columns) + " |")
        print("|---|" + "---|" * len(columns))
        for seed, r in sorted(seeds.items()):
            print(f"| {seed} | " + " | ".join(f(r) for _, f in columns) + " |")
        means = []
        for name, _ in columns:
            values = []
            for r in seeds.values():
                try:
                    values.append(numbers[name](r))
                except KeyError:
                    pass
            means.append(mean_std(values) if name in numbers else "")
        print(f"| mean ± std ({len(seeds)}) | " + " | ".join(means) + " |")
        for label, peer in (("search steps", "ppo_scratch_search_steps"),
                            ("search + f steps", "ppo_scratch_all_steps")):
            ratios = [r["table_1"]["ghn_estimate"]["mean_return"] / r["table_1"][peer]["mean_return"]
                      for r in seeds.values() if peer in r.get("table_1", {})]
            if ratios:
                print(f"\nGHN estimate / PPO from scratch ({label}), per seed: "
                      + ", ".join(f"{x:.2f}" for x in ratios))
        print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/walker_table")
