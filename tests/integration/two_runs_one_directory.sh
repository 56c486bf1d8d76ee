#!/usr/bin/env bash
# Two `vireskill train` runs on one output directory: the second is refused
# with a message naming the first one's pid; with --wait it waits and then
# finishes (resuming nothing it would duplicate); the report is whole.
#   two_runs_one_directory.sh VIRESKILL_BINARY TASK_JSON WORK_DIR
set -euo pipefail
bin="$1"; task_json="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work/tasks"
cp "$task_json" "$work/tasks/"
fail() { echo "FAIL: $*" >&2; exit 1; }
args=(train --tasks-dir "$work/tasks" --strategy vireskill --rounds 1 --iterations 3 --trials 2 --jobs 1 --image 64
      --out "$work/run")

"$bin" "${args[@]}" >"$work/first.txt" 2>&1 &
first=$!
for _ in $(seq 1 200); do  # until the first run holds the lock
  grep -q "pid $first" "$work/run/.vireskill.lock" 2>/dev/null && break
  sleep 0.05
done
grep -q "pid $first" "$work/run/.vireskill.lock" || fail "the first run never took the lock"

rc=0
out="$("$bin" "${args[@]}" 2>&1)" || rc=$?
[ "$rc" -ne 0 ] || fail "a second run on the same directory was not refused"
grep -q "busy: the directory '$work/run' is in use by another run (pid $first" <<<"$out" || fail "unexpected refusal: $out"

"$bin" "${args[@]}" --wait >"$work/waited.txt" 2>&1 &
waiter=$!
wait "$first" || fail "the first run failed: $(cat "$work/first.txt")"
wait "$waiter" || fail "the waiting run failed: $(cat "$work/waited.txt")"
grep -q "waiting for the lock" "$work/waited.txt" || fail "the waiting run did not say it waited"

# The waiting run resumed a finished journal: nothing ran twice.
lines=$(wc -l < "$work/run/vireskill.journal.jsonl")
[ "$lines" -eq 3 ] || fail "the journal has $lines lines, expected 3 (one per iteration)"
/usr/bin/python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['runs'][0]['training_complete']" \
  "$work/run/report.json" || fail "report.json is not a whole report"
ls -a "$work/run" | grep -q '\.tmp$' && fail "a temporary report file was left behind"
echo "two runs on one directory: ok"
