#!/usr/bin/env bash
# A sparse_walker run stopped by SIGTERM after its first checkpoint, or killed (SIGKILL) a moment
# later, and started again ends with the results and curves of the same run done in one go.
#   test_resume.sh SPARSE_WALKER WORK_DIR
set -euo pipefail
program=$1
work=$2
rm -rf "$work"
args=(--archs tree2 --seeds 1 --steps 32768 --num-envs 2 --rollout-steps 256 --minibatches 4
      --epochs 2 --eval-episodes 2 --checkpoint-every 1)
"$program" "${args[@]}" --out "$work/straight" 2> "$work.straight.log"

"$program" "${args[@]}" --out "$work/stopped" 2> "$work.first.log" &
pid=$!
run=$work/stopped/tree2/seed1
while kill -0 "$pid" 2> /dev/null && [[ ! -f $run/checkpoint.ckpt ]]; do sleep 0.02; done
kill -TERM "$pid" 2> /dev/null || true
wait "$pid"
grep -q "stopped by signal" "$work.first.log" || { echo "the first sitting was not stopped"; exit 1; }
[[ ! -f $run/results.json ]] || { echo "the stopped run wrote results"; exit 1; }
"$program" "${args[@]}" --out "$work/stopped" 2> "$work.second.log"
grep "resumed at" "$work.second.log"

"$program" "${args[@]}" --out "$work/killed" 2> "$work.killed.log" &
pid=$!
killed=$work/killed/tree2/seed1
while kill -0 "$pid" 2> /dev/null && [[ ! -f $killed/checkpoint.ckpt ]]; do sleep 0.02; done
sleep 0.1
kill -KILL "$pid" 2> /dev/null || true
wait "$pid" || true
"$program" "${args[@]}" --out "$work/killed" 2> "$work.killed_second.log"

straight=$work/straight/tree2/seed1
for other in "$run" "$killed"; do
  cmp "$straight/results.json" "$other/results.json"
  cmp "$straight/sparsity.csv" "$other/sparsity.csv"
  # train.csv: the same iterations, once each (its timing columns differ between sittings).
  diff <(cut -d, -f1,2,4 "$straight/train.csv") <(cut -d, -f1,2,4 "$other/train.csv")
done
echo "resumed run equals the uninterrupted one"
