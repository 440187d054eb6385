#!/usr/bin/env bash
# A small study of two seeds (darts_quadrotor, darts_pendulum): random search trains exactly the
# supernet search's env steps (search / candidate steps candidates), the spread cells are the same
# for both seeds and summarised, a finished method is skipped when the study is started again,
# cells of another --spread-draw-seed are refused, --summarize alone reports the runs' own
# settings, a killed random search resumes, and a damaged result file is named.
#   test_darts_study.sh DARTS_PROGRAM WORK_DIR
set -euo pipefail
program=$1
work=$2
rm -rf "$work"
args=(--methods darts random cells --seeds 1 2 --search-steps 4096 --candidate-steps 1024
      --retrain-steps 1024 --spread-cells 2 --num-envs 4 --rollout-steps 256 --minibatches 2
      --epochs 1 --eval-episodes 2 --env-threads 1 --progress false --out "$work")
"$program" "${args[@]}" > "$work.first.log" 2>&1
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
for seed in 1 2; do
  dir=$work/seed_$seed
  [[ $(json "$dir/random.json" "d['candidates']") == 4 ]] || { echo "seed $seed: not 4 candidates"; exit 1; }
  search=$(json "$dir/darts.json" "d['search']['env_steps']")
  random=$(json "$dir/random.json" "d['search']['env_steps']")
  [[ $search == 4096 && $random == 4096 ]] ||
    { echo "seed $seed: supernet search $search and random search $random env steps, expected 4096"; exit 1; }
  [[ -f $dir/cells/cell_0.json && -f $dir/cells/cell_1.json ]] || { echo "seed $seed: cells missing"; exit 1; }
done
cmp <(json "$work/seed_1/cells/cell_1.json" "d['retrain']['arch']") \
    <(json "$work/seed_2/cells/cell_1.json" "d['retrain']['arch']")
grep -q "Spread over the 2 cells trained with all 2 seeds" "$work/table.md" ||
  { echo "table.md has no spread line"; exit 1; }
"$program" "${args[@]}" > "$work.second.log" 2>&1
for method in darts random cells; do
  grep -q "$method of seed 2 is done, skipped" "$work.second.log" ||
    { echo "$method of seed 2 was run again"; exit 1; }
done
if "$program" "${args[@]}" --spread-draw-seed 1 > "$work.third.log" 2>&1 ||
   ! grep -q "drawn with --spread-draw-seed 0, expected 1" "$work.third.log"; then
  echo "cells of another draw were mixed into the study"; exit 1
fi
"$program" --summarize --out "$work" > /dev/null 2>&1  # without the study's flags
grep -q "2 evaluation episodes per policy" "$work/table.md" ||
  { echo "--summarize did not take the runs' evaluation episodes"; exit 1; }
# Random search killed (SIGKILL) after its first candidate and started again: the same candidates,
# each once, and the same retrained cell as in one go.
killed=$work.killed
rm -rf "$killed" "$killed.log"
kill_args=(--methods random --seeds 1 --search-steps 4096 --candidate-steps 1024
           --retrain-steps 1024 --num-envs 4 --rollout-steps 256 --minibatches 2 --epochs 1
           --eval-episodes 2 --env-threads 1 --progress false --out "$killed")
"$program" "${kill_args[@]}" > "$killed.log" 2>&1 &
pid=$!
candidates=$killed/seed_1/random_candidates.csv
while kill -0 "$pid" 2> /dev/null && [[ $(cat "$candidates" 2> /dev/null | wc -l) -lt 2 ]]; do
  sleep 0.01
done
kill -KILL "$pid" 2> /dev/null || true
wait "$pid" || true
"$program" "${kill_args[@]}" >> "$killed.log" 2>&1
cmp <(cut -d, -f1-4 "$work/seed_1/random_candidates.csv") <(cut -d, -f1-4 "$candidates") ||
  { echo "the resumed random search has other candidates"; exit 1; }
cmp <(json "$work/seed_1/random.json" "d['retrain']['eval_return']") \
    <(json "$killed/seed_1/random.json" "d['retrain']['eval_return']")
# A damaged result file stops the study with its name, instead of an anonymous parse error.
printf '{"search": ' > "$work/seed_2/darts.json"
if "$program" "${args[@]}" > "$work.fourth.log" 2>&1 ||
   ! grep -q "seed_2/darts.json' is not valid JSON" "$work.fourth.log"; then
  echo "a damaged result file was not named"; exit 1
fi
echo "the study spends equal env steps and skips what is done"
