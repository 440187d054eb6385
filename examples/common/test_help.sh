#!/usr/bin/env bash
# test_help.sh PROGRAM HEADING...: PROGRAM --help fits a 100-column terminal and lists its flags
# under exactly these headings, in this order (common/help_format.hpp).
set -euo pipefail
export LC_ALL=C.UTF-8  # ${#line} counts characters (δ, α), not bytes
program=$1
shift
cd "$(dirname "$program")"  # a short usage line: "Usage: ./PROGRAM ..."
help=$("./$(basename "$program")" --help)
status=0
while IFS= read -r line; do
  if ((${#line} > 100)); then
    echo "line of ${#line} columns, expected at most 100: $line"
    status=1
  fi
done <<<"$help"
headings=$(sed -n '/^Usage:/,$ s/^\([^ ].*\):$/\1/p' <<<"$help")
expected=$(printf '%s\n' "$@")
if [[ "$headings" != "$expected" ]]; then
  printf 'headings:\n%s\nexpected:\n%s\n' "$headings" "$expected"
  status=1
fi
((status == 0)) && echo "$(basename "$program") --help fits 100 columns under its $# headings"
exit $status
