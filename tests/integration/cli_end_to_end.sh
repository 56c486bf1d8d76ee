#!/usr/bin/env bash
# The `vireskill` command end to end on a tiny MuJoCo suite (one task from a
# task directory, 1 round x 2 iterations, 1 trial): train + eval + report,
# skills list/show/export/import, tasks list/show, and the clear errors.
#   cli_end_to_end.sh VIRESKILL_BINARY TASK_JSON WORK_DIR
set -euo pipefail
bin="$1"; task_json="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work/tasks"
cp "$task_json" "$work/tasks/"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"

"$bin" --help | grep -q "train" || fail "--help lists no train"
"$bin" train --help | grep -q -- "--strategy" || fail "train --help"
"$bin" tasks list --tasks-dir "$work/tasks" | grep -q "rlbench/push_button" || fail "tasks list"
"$bin" tasks show rlbench/push_button --tasks-dir "$work/tasks" | grep -q '"push the red button"' || fail "tasks show"

"$bin" train --tasks-dir "$work/tasks" --strategy voxposer,vireskill --rounds 1 --iterations 2 --trials 1 \
  --jobs 1 --image 64 --out "$work/run" > "$work/train.txt"
grep -q "overall" "$work/train.txt" || fail "no results table: $(cat "$work/train.txt")"
# The seeded run's values (seed 0, 64 px): voxposer keeps its failing first
# plan; vireskill repairs it after one failure and its stored skill succeeds.
grep -Eq "^rlbench +0\.00 +1\.00$" "$work/train.txt" || fail "unexpected rlbench row: $(grep -A3 'Success rate' "$work/train.txt")"
grep -Eq "^overall +0\.00 +1\.00$" "$work/train.txt" || fail "unexpected overall row"
grep -Eq "vireskill +training .* 1 replans, 0 model calls" "$work/train.txt" || fail "vireskill should replan once"
grep -Eq "voxposer +training .* 0 replans" "$work/train.txt" || fail "voxposer never replans"
for f in report.html report.json voxposer.db vireskill.db vireskill.journal.jsonl; do
  [ -s "$work/run/$f" ] || fail "missing $f"
done
grep -q "<svg" "$work/run/report.html" || fail "no chart in the report"

# Resuming a finished run re-runs nothing and gives the same table.
"$bin" train --tasks-dir "$work/tasks" --strategy voxposer,vireskill --rounds 1 --iterations 2 --trials 1 \
  --jobs 1 --image 64 --out "$work/run" > "$work/resume.txt" 2>/dev/null
diff <(grep -A4 "Success rate" "$work/train.txt") <(grep -A4 "Success rate" "$work/resume.txt") || fail "resume changed the results"

"$bin" skills --db "$work/run/vireskill.db" list | grep -q "rlbench/push_button" || fail "skills list"
"$bin" skills --db "$work/run/vireskill.db" show rlbench/push_button | grep -q '"composer"' || fail "skills show has no code"
"$bin" skills --db "$work/run/vireskill.db" export "$work/skills.jsonl" 2>/dev/null
[ -s "$work/skills.jsonl" ] || fail "empty export"
"$bin" skills --db "$work/copy.db" import "$work/skills.jsonl" | grep -q "imported" || fail "import"
"$bin" skills --db "$work/copy.db" list | grep -q "rlbench/push_button" || fail "imported skill not listed"
"$bin" eval --db "$work/run/vireskill.db" --tasks-dir "$work/tasks" --rounds 1 --iterations 2 --trials 1 --image 64 \
  2>/dev/null | grep -q "mean success rate by snapshot" || fail "eval"

expect_error "unknown strategy 'bogus'" "$bin" train --tasks-dir "$work/tasks" --strategy bogus --out "$work/x"
expect_error "crystal-ball not in {perception,oracle,auto}" "$bin" train --tasks-dir "$work/tasks" --reflector crystal-ball --out "$work/x"
expect_error "unknown task 'nope'" "$bin" train --tasks-dir "$work/tasks" --tasks nope --out "$work/x"
expect_error "no skill database" "$bin" skills --db "$work/none.db" list
expect_error "cannot create the directory '/proc/no/such'" "$bin" train --tasks-dir "$work/tasks" --out /proc/no/such
expect_error "unknown task group" "$bin" train --tasks-dir "$work/tasks" --group nonsense --out "$work/x"
expect_error "The following argument was not expected\|not expected\|INI" "$bin" train --no-such-option
# A configured but dead endpoint (loopback port 9): every iteration is an
# "error" naming model_unavailable, the run still finishes and reports, and
# exits 3 (it ran, but iterations could not) with the count as the last line.
rc=0
out="$(OPENAI_BASE_URL=http://127.0.0.1:9/v1 "$bin" train --tasks-dir "$work/tasks" --strategy reflexion --rounds 1 \
  --iterations 1 --trials 1 --image 64 --out "$work/dead" 2>&1)" || rc=$?
[ "$rc" -eq 3 ] || fail "dead endpoint run: exit $rc, expected 3: $out"
tail -n 1 <<<"$out" | grep -q "^completed with 1 errors: 1 iterations could not run" || fail "no error count last: $out"
grep -q "model_unavailable" <<<"$out" || fail "no model_unavailable in: $out"
[ -s "$work/dead/report.html" ] || fail "no report for the dead-endpoint run"
# Every bad input is named at the first command that reads it.
expect_error "unknown command 'frobnicate' (commands: demo, train" "$bin" frobnicate
expect_error "'abc' is not a whole number" "$bin" train --tasks-dir "$work/tasks" --iterations abc --out "$work/x"
expect_error "'nan' is not a finite number" "$bin" train --tasks-dir "$work/tasks" --frame-rate nan --out "$work/x"
expect_error "'0' is not in 1..100" "$bin" train --tasks-dir "$work/tasks" --rounds 0 --out "$work/x"
expect_error "'-3' is not a whole number\|'-3' is not in" "$bin" train --tasks-dir "$work/tasks" --seed -3 --out "$work/x"
mkdir -p "$work/bad_tasks"
python3 - "$task_json" "$work/bad_tasks" <<'PY'
import json, sys
task = json.load(open(sys.argv[1]))
region = next(iter(task["regions"]))
task["regions"][region]["ranges"] = [[-1e308, -1e308, 1e308, 1e308]]
json.dump(task, open(sys.argv[2] + "/huge_region.json", "w"))
PY
expect_error "ranges\[0\]\[0\]: must lie in \[-2, 2\] metres" "$bin" tasks list --tasks-dir "$work/bad_tasks"
# A stored row with corrupted bytes: the error quotes them escaped, never raw.
cp "$work/run/vireskill.db" "$work/corrupt.db"
sqlite3 "$work/corrupt.db" "UPDATE skill_versions SET plan_json = CAST(X'7B22FF1B5B33316D' AS TEXT)"
out="$("$bin" skills --db "$work/corrupt.db" show rlbench/push_button 2>&1)" && fail "a corrupt row was shown"
grep -q "corrupt_data" <<<"$out" || fail "no corrupt_data in: $out"
if LC_ALL=C grep -q "$(printf '\033')" <<<"$out"; then fail "raw escape bytes reached the terminal: $out"; fi
# A database the user may not write is still listed and evaluated (evaluation only reads: docs/cli.md).
cp "$work/run/vireskill.db" "$work/readonly.db"
chmod a-w "$work/readonly.db"
as_reader=()
if [ "$(id -u)" -eq 0 ]; then as_reader=(runuser -u nobody --); chmod -R a+rX "$work"; fi  # root may write anything
"${as_reader[@]}" "$bin" skills --db "$work/readonly.db" list | grep -q "rlbench/push_button" || fail "read-only list"
"${as_reader[@]}" "$bin" eval --db "$work/readonly.db" --tasks-dir "$work/tasks" --rounds 1 --iterations 2 --trials 1 \
  --image 64 2>"$work/ro_eval.txt" | grep -q "mean success rate" || fail "read-only eval: $(cat "$work/ro_eval.txt")"
echo "cli end to end: ok"
