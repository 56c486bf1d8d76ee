#!/usr/bin/env bash
# The `vireskill` command on LIBERO's BDDL files: tasks import writes the 40
# task documents (with libero_source) that tasks list and train then read;
# --libero lists and shows the same tasks; tasks show --png writes a scene;
# a bad BDDL file is a file:line:column error.
#   cli_libero.sh VIRESKILL_BINARY LIBERO_DIR WORK_DIR
set -euo pipefail
bin="$1"; libero="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$bin" tasks import --out "$work/imported" "$libero" > "$work/import.txt"
grep -q "imported 40 tasks" "$work/import.txt" || fail "tasks import"
[ "$(find "$work/imported" -name '*.json' | wc -l)" -eq 40 ] || fail "not 40 task files"
for g in libero_object libero_spatial libero_goal libero_10; do
  [ "$(ls "$work/imported/$g" | wc -l)" -eq 10 ] || fail "group $g has not 10 tasks"
done
grep -q '"libero_source": "libero_goal/put_the_bowl_on_the_plate.bddl"' "$work/imported/libero_goal/put_the_bowl_on_the_plate.json" \
  || fail "no libero_source"
# The imported files and the BDDL directory list the same tasks.
diff <("$bin" tasks list --tasks-dir "$work/imported") <("$bin" tasks list --libero "$libero") || fail "lists differ"
"$bin" tasks list --libero "$libero" --group libero_object | grep -c "^libero_object/" | grep -qx 10 || fail "--group libero_object"
"$bin" tasks show libero_goal/turn_on_the_stove --libero "$libero" --png "$work/stove.png" --image 64 > "$work/show.json"
grep -q '"semantics": "libero"' "$work/show.json" || fail "tasks show"
[ -s "$work/stove.png" ] || fail "no PNG"

# One training iteration of one LIBERO task from the imported JSON: the loop runs on it.
"$bin" train --tasks-dir "$work/imported" --tasks libero_goal/turn_on_the_stove --strategy vireskill --rounds 1 \
  --iterations 1 --trials 1 --jobs 1 --image 64 --offline --out "$work/run" > "$work/train.txt"
grep -q "libero_goal" "$work/train.txt" || fail "no libero_goal row: $(cat "$work/train.txt")"

# A malformed file: file:line:column, nothing written.
mkdir -p "$work/bad"
printf '(define (problem LIBERO_Tabletop_Manipulation)\n  (:domain robosuite)\n  (:objects plate_1 - flying_saucer)\n' > "$work/bad/x.bddl"
out="$("$bin" tasks import --out "$work/bad_out" "$work/bad/x.bddl" 2>&1)" && fail "a bad file imported"
grep -q "x.bddl:" <<<"$out" || fail "no file:line in: $out"
[ ! -e "$work/bad_out" ] || fail "a bad import wrote files"
echo "cli_libero: ok"
