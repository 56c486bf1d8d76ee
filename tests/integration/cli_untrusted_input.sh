#!/usr/bin/env bash
# Untrusted text is printed escaped, and input that cannot mean anything is
# refused (issue 34): task ids and instructions with control characters in
# `tasks list`, progress lines and results; an empty instruction, unknown and
# duplicate keys in task files; `--store ""`;
# a strategy or report name given twice.
#   cli_untrusted_input.sh VIRESKILL_BINARY TASK_JSON WORK_DIR
set -euo pipefail
bin="$1"; task_json="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work/tasks" "$work/empty_instruction"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"
raw_bytes() {  # raw_bytes FILE: does it hold ESC, NUL or another C0 control byte (other than \n, \t)?
  LC_ALL=C grep -qaP '[\x00-\x08\x0b-\x1f\x7f]' "$1"
}
python3 - "$task_json" "$work" <<'PY'
import json, sys
task = json.load(open(sys.argv[1]))
hostile = dict(task)
hostile["id"] = "rlbench/evil\u001b[2J\u0000cut"
hostile["language"] = "push the button\u001b[31m red \u0007 bell\u0000 hidden"
json.dump(hostile, open(sys.argv[2] + "/tasks/evil.json", "w"))
empty = dict(task)
empty["language"] = "  "
json.dump(empty, open(sys.argv[2] + "/empty_instruction/empty.json", "w"))
import os
os.makedirs(sys.argv[2] + "/misspelt"); os.makedirs(sys.argv[2] + "/twice")
misspelt = json.loads(json.dumps(task))
section = "objects" if task.get("objects") else "fixtures"
misspelt[section][0]["weight"] = 0.2
json.dump(misspelt, open(sys.argv[2] + "/misspelt/misspelt.json", "w"))
text = json.dumps(task)
open(sys.argv[2] + "/twice/twice.json", "w").write(text.replace('"id":', '"group": "again", "id":', 1) if '"group"' in text else text.replace('"id":', '"id": "x/twice", "id":', 1))
PY

# tasks list: escaped, whole (a NUL no longer cuts the line).
"$bin" tasks list --tasks-dir "$work/tasks" >"$work/list.txt"
raw_bytes "$work/list.txt" && fail "tasks list printed raw control bytes: $(od -c "$work/list.txt" | head)"
grep -qF 'rlbench/evil\x1b[2J\x00cut' "$work/list.txt" || fail "the id is not shown escaped: $(cat "$work/list.txt")"
grep -qF 'push the button\x1b[31m red \x07 bell\x00 hidden' "$work/list.txt" || fail "the instruction is not shown escaped"

# Progress lines (standard error, not a terminal) and the results.
# (The planner cannot read that instruction: the run ends with exit status 3,
# "completed with 1 errors", as any run whose iterations could not run.)
rc=0
"$bin" train --tasks-dir "$work/tasks" --strategy voxposer --rounds 1 --iterations 1 --trials 1 --jobs 1 --image 32 \
  --out "$work/run" >"$work/train.txt" 2>"$work/progress.txt" || rc=$?
[ "$rc" -eq 3 ] || fail "train: exit $rc, expected 3: $(cat "$work/progress.txt")"
tail -n 1 "$work/train.txt" | grep -q "^completed with 1 errors" || fail "no error count last: $(cat "$work/train.txt")"
grep -q "train voxposer 1/1" "$work/progress.txt" || fail "no progress line: $(cat "$work/progress.txt")"
raw_bytes "$work/progress.txt" && fail "progress lines hold raw control bytes: $(od -c "$work/progress.txt" | head -20)"
grep -qF 'rlbench/evil\x1b[2J\x00cut' "$work/progress.txt" || fail "progress does not name the task escaped"
"$bin" eval --db "$work/run/voxposer.db" --tasks-dir "$work/tasks" --rounds 1 --iterations 1 --trials 1 --image 32 \
  >"$work/eval.txt" 2>"$work/eval_progress.txt" || fail "eval: $(cat "$work/eval_progress.txt")"
raw_bytes "$work/eval.txt" && fail "eval printed raw control bytes"
raw_bytes "$work/eval_progress.txt" && fail "eval progress holds raw control bytes"

# Input that cannot mean anything.
expect_error_text '$.language: must not be empty' "$bin" tasks list --tasks-dir "$work/empty_instruction"
expect_error_text '[0].weight: unknown key (known here: name, kind, colour, size, mass, friction' "$bin" tasks list --tasks-dir "$work/misspelt"
expect_error_text ': duplicate key' "$bin" tasks list --tasks-dir "$work/twice"
expect_error_text "--store: must not be empty" "$bin" train --tasks-dir "$work/tasks" --store "" --out "$work/x"
expect_error_text "--store: must not be empty" "$bin" eval --store "" --tasks-dir "$work/tasks"
expect_error_text "--db: must not be empty" "$bin" skills --db "" list
expect_error_text "'voxposer' is given twice" "$bin" train --tasks-dir "$work/tasks" --strategy voxposer,voxposer --out "$work/x"
expect_error_text "'a' is given twice" "$bin" report --db "a=$work/run/voxposer.db" --db "a=$work/run/voxposer.db" \
  --tasks-dir "$work/tasks" --out "$work/x"
[ ! -e "$work/x/voxposer.db" ] || fail "a refused train made a database"
echo "cli untrusted input: ok"
