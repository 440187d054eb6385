#!/usr/bin/env python3
"""The flagship's tables (scripts/flagship) from its judgements.

    flagship_table.py out/flagship/seed_42                 # one seed: every budget
    flagship_table.py out/flagship/seed_4{2,3,4}           # seeds: mean ± std at each budget
    flagship_table.py --curve out/flagship/seed_4{2,3,4}   # one row per budget (the curve)

Rows: the scripted HoverController, the best architecture (max pick), the 80 % pick (min-max),
and the named one-hidden-layer architectures, each as the GHN estimated it (no fine-tuning);
per scenario the mean distance to the goal over the last 5 s [m] and the crash share, on the
judgement's 100 fresh episodes (the same episodes for every row of a budget and scenario).
"""
import json
import statistics
import sys
from pathlib import Path

SCENARIOS = ["static_goal", "dynamic_goal", "lissajous", "bezier"]


def rows_of(results):
    rows = {"scripted HoverController": results["scripted"], "best (max)": results["max"],
            "80 % (min-max)": results["min_max"]["80"]}
    for arch, row in sorted(results.get("judged_archs", {}).items(), key=lambda kv: kv[1]["params"]):
        rows[f"GHN estimate {arch}"] = row
    return rows


def judgements(seed_folder):
    """{budget_millions: {scenario: results}} of one seed."""
    found = {}
    for folder in sorted((Path(seed_folder) / "judge").glob("*M")):
        for scenario in SCENARIOS:
            path = folder / scenario / "results.json"
            if path.exists():
                found.setdefault(int(folder.name[:-1]), {})[scenario] = json.loads(path.read_text())
    return found


def cell(values, digits):
    """'mean' for one value, 'mean ± std' for more."""
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def table(per_seed, budget):
    """Markdown table at `budget` over the seeds that have it."""
    seeds = [s for s in per_seed if budget in s[1] and len(s[1][budget]) == len(SCENARIOS)]
    if not seeds:
        return ""
    names = list(rows_of(seeds[0][1][budget][SCENARIOS[0]]))
    head = "| row | architecture (params), per scenario | " + " | ".join(f"{s} dist [m] | {s} crash %" for s in SCENARIOS) + " |"
    lines = [head, "|" + "---|" * (2 + 2 * len(SCENARIOS))]
    for name in names:
        picked = []  # the architecture each scenario's pick is, in scenario order
        cells = []
        for scenario in SCENARIOS:
            dist, crash = [], []
            for _, judged in seeds:
                row = rows_of(judged[budget][scenario]).get(name)
                if row is None:
                    continue
                label = f"{row['arch']} ({row['params']})"
                if label not in picked:
                    picked.append(label)
                dist.append(row["distance_last_5s"])
                crash.append(100 * row["crash"])
            cells += [cell(dist, 3) if dist else "-", cell(crash, 0) if crash else "-"]
        lines.append(f"| {name} | {' / '.join(picked)} | " + " | ".join(cells) + " |")
    episodes = seeds[0][1][budget][SCENARIOS[0]]["scripted"]["episodes"]
    label = f"seed {seeds[0][0]}, one draw" if len(seeds) == 1 else \
        f"{len(seeds)} seeds ({', '.join(str(s[0]) for s in seeds)}), mean ± std"
    return f"### {budget} M env steps — {label}, {episodes} episodes per scenario\n\n" + "\n".join(lines) + "\n"


CURVE_COLUMNS = [("best (max)", s) for s in SCENARIOS] + [
    ("GHN estimate 16", "static_goal"), ("GHN estimate 16", "bezier"), ("80 % (min-max)", "static_goal")]


def curve(per_seed, budgets):
    """Markdown table: per budget, the curve's rows in each scenario ('dist m, crash %')."""
    head = "| budget | " + " | ".join(f"{name}, {scenario}" for name, scenario in CURVE_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (1 + len(CURVE_COLUMNS))]
    for budget in budgets:
        seeds = [s for s in per_seed if budget in s[1] and len(s[1][budget]) == len(SCENARIOS)]
        cells = []
        for name, scenario in CURVE_COLUMNS:
            rows = [rows_of(judged[budget][scenario])[name] for _, judged in seeds]
            cells.append(f"{cell([r['distance_last_5s'] for r in rows], 3)} m, "
                         f"{cell([100 * r['crash'] for r in rows], 0)} %")
        lines.append(f"| {budget} M ({len(seeds)} seeds) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(folders, curve_only=False):
    per_seed = []
    modes = set()
    for folder in folders:
        results = json.loads((Path(folder) / "results.json").read_text()) \
            if (Path(folder) / "results.json").exists() else {}
        per_seed.append((results.get("seed", Path(folder).name), judgements(folder)))
        modes.add(results.get("std_mode", "csd").upper())
    budgets = sorted({b for _, judged in per_seed for b in judged})
    if curve_only:
        print(curve(per_seed, budgets))
        return
    mode = "/".join(sorted(modes)) or "CSD"
    print(f"# The flagship: HyperPPO-{mode} on the scenario mix, the GHN's estimates without "
          "fine-tuning\n")
    for budget in budgets:
        print(table(per_seed, budget))


if __name__ == "__main__":
    args = sys.argv[1:]
    curve_only = bool(args) and args[0] == "--curve"
    if curve_only:
        args = args[1:]
    if not args:
        sys.exit(__doc__)
    main(args, curve_only)
