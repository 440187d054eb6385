#!/usr/bin/env bash
# A darts_walker study stopped by SIGTERM during the supernet search, or killed (SIGKILL) a moment
# after its first checkpoint, and started again ends with the α curves, cell and results of the
# same study done in one go (wall-clock and CPU seconds aside).
#   test_resume.sh DARTS_WALKER WORK_DIR
set -euo pipefail
program=$1
work=$2
rm -rf "$work"
args=(--methods darts --seeds 1 --search-steps 16384 --retrain-steps 8192 --num-envs 2
      --rollout-steps 256 --minibatches 4 --epochs 2 --eval-episodes 2 --checkpoint-every 1)
"$program" "${args[@]}" --out "$work/straight" 2> "$work.straight.log"

stop_after_first_checkpoint() {  # signal, output folder
  "$program" "${args[@]}" --out "$2" 2> "$2.first.log" &
  local pid=$!
  while kill -0 "$pid" 2> /dev/null && [[ ! -f $2/seed_1/darts_search_train.ckpt ]]; do
    sleep 0.02
  done
  [[ $1 == KILL ]] && sleep 0.1
  kill "-$1" "$pid" 2> /dev/null || true
  wait "$pid" || true
}
stop_after_first_checkpoint TERM "$work/stopped"
grep -q "stopped by signal" "$work/stopped.first.log" ||
  { echo "the first sitting was not stopped"; exit 1; }
grep -q '"retrain"' "$work/stopped/seed_1/darts.json" 2> /dev/null &&
  { echo "the stopped study wrote the retraining's results"; exit 1; }
"$program" "${args[@]}" --out "$work/stopped" 2> "$work/stopped.second.log"
grep "resumed from" "$work/stopped.second.log"
stop_after_first_checkpoint KILL "$work/killed"
"$program" "${args[@]}" --out "$work/killed" 2> "$work/killed.second.log"

straight=$work/straight/seed_1
for other in "$work/stopped/seed_1" "$work/killed/seed_1"; do
  cmp "$straight/alpha_weights.csv" "$other/alpha_weights.csv"
  cmp "$straight/cell.txt" "$other/cell.txt"
  diff <(grep -vE '"(cpu_)?seconds"' "$straight/darts.json") <(grep -vE '"(cpu_)?seconds"' "$other/darts.json")
  for log in darts_search_train darts_retrain_train; do
    # The same iterations, once each (the timing columns differ between sittings).
    diff <(cut -d, -f1,2,4 "$straight/$log.csv") <(cut -d, -f1,2,4 "$other/$log.csv")
    diff <(cut -d, -f1 "$straight/${log}_time.csv") <(cut -d, -f1 "$other/${log}_time.csv")
  done
done
echo "resumed study equals the uninterrupted one"
