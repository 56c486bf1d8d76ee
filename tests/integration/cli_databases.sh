#!/usr/bin/env bash
# What the `vireskill` command does to databases it is not asked to change
# (issue 34): nothing. In both SQLite journal modes (WAL, rollback/DELETE):
#   * `skills export` onto the database it reads (by name, symlink, hard
#     link) and `skills copy` of a memory onto itself are refused, the
#     database byte for byte unchanged;
#   * a damaged, newer or foreign database is refused by a command that
#     writes, byte for byte unchanged (no journal-mode switch first);
#   * `eval` and `report` write nothing (no trial counters, no embedding
#     rows), and a 0-byte database is not_found like a missing one.
# With VIRESKILL_TEST_POSTGRES (ctest's postgres fixture): the same for a
# PostgreSQL memory (export from it works; copy onto itself is refused).
#   cli_databases.sh VIRESKILL_BINARY TASK_JSON WORK_DIR
set -euo pipefail
bin="$1"; task_json="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work/tasks"
cp "$task_json" "$work/tasks/"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"
# The database and its WAL, as bytes: a write by any connection shows in one of them.
state() { for f in "$1" "$1-wal"; do if [ -e "$f" ] && [ -s "$f" ]; then sha256sum <"$f"; else echo "$f: none"; fi; done; }
task=rlbench/push_button
# The floating gripper: this is about the databases, and at 32 px the arm's
# first plan fails (its perception wants 128 px or more), storing no skill.
run=(--tasks-dir "$work/tasks" --rounds 1 --iterations 1 --trials 1 --jobs 1 --image 32 --robot floating)

"$bin" train --strategy vireskill "${run[@]}" --out "$work/run" >/dev/null 2>&1 || fail "train"
[ -s "$work/run/vireskill.db" ] || fail "no database"

for mode in wal delete; do
  d="$work/$mode"; mkdir -p "$d"
  db="$d/skills.db"
  cp "$work/run/vireskill.db" "$db"
  sqlite3 "$db" "PRAGMA journal_mode=$mode;" >/dev/null
  [ "$(sqlite3 "$db" 'PRAGMA journal_mode;')" = "$mode" ] || fail "$mode: journal mode not set"
  before="$(state "$db")"

  # 1. Export onto the database being read: by name, symlink, hard link, other spelling.
  ln -s "$db" "$d/link.db"
  ln "$db" "$d/hard.db"
  for target in "$db" "$d/link.db" "$d/hard.db" "$d/../$mode/./skills.db"; do
    expect_error "refusing to write '$target'" "$bin" skills --db "$db" export "$target"
    expect_error "skill database '$db'" "$bin" skills --db "$db" export "$target"
    [ "$(state "$db")" = "$before" ] || fail "$mode: export to $target changed the database"
  done
  expect_error "refusing to write '$db'" "$bin" skills --db "$d/link.db" export "$db"
  [ "$(state "$db")" = "$before" ] || fail "$mode: export through the link changed the database"
  "$bin" skills --db "$db" export "$d/out.jsonl" 2>/dev/null || fail "$mode: a plain export failed"
  [ -s "$d/out.jsonl" ] || fail "$mode: empty export"
  # Copying a memory onto itself (its trials would be counted twice).
  expect_error "refusing to write" "$bin" skills copy "$db" "sqlite:$d/link.db"
  [ "$(state "$db")" = "$before" ] || fail "$mode: copy onto itself changed the database"
  "$bin" skills --db "$db" list | grep -q "$task" || fail "$mode: the database lost its skills"

  # 3. Reads write nothing: eval and report on a writable database.
  embeddings="$(sqlite3 "$db" 'SELECT count(*) FROM embeddings')"
  trials="$(sqlite3 "$db" 'SELECT sum(trials) FROM skill_versions')"
  "$bin" eval --db "$db" "${run[@]}" >/dev/null 2>"$d/eval.txt" || fail "$mode: eval: $(cat "$d/eval.txt")"
  "$bin" report --db "a=$db" "${run[@]}" --out "$d/report" >/dev/null 2>"$d/report.txt" ||
    fail "$mode: report: $(cat "$d/report.txt")"
  [ "$(sqlite3 "$db" 'SELECT count(*) FROM embeddings')" = "$embeddings" ] || fail "$mode: a read added embedding rows"
  [ "$(sqlite3 "$db" 'SELECT sum(trials) FROM skill_versions')" = "$trials" ] || fail "$mode: a read moved trial counters"
  [ "$(state "$db")" = "$before" ] || fail "$mode: eval or report changed the database"

  # 2. A damaged / newer / foreign file refused by a command that writes, unchanged.
  for kind in damaged newer foreign; do
    bad="$d/$kind.db"
    cp "$db" "$bad"
    case $kind in
      damaged) python3 - "$bad" <<'PY'
import os, sys
path = sys.argv[1]
size = os.path.getsize(path)
with open(path, "r+b") as f:  # garbage over every other page's head: the header still reads
    for page in range(1, size // 4096, 2):
        f.seek(page * 4096); f.write(bytes((0xA5 ^ i) for i in range(64)))
PY
        want="corrupt_data";;
      newer) sqlite3 "$bad" "PRAGMA user_version=99;"; want="newer";;
      foreign) sqlite3 "$bad" "PRAGMA application_id=1094861636;"; want="another application";;
    esac
    sum="$(sha256sum <"$bad")"
    expect_error "$want" "$bin" skills --db "$bad" import "$d/out.jsonl"
    [ "$(sha256sum <"$bad")" = "$sum" ] || fail "$mode: the $kind file was changed before it was refused"
    [ ! -e "$bad-journal" ] || fail "$mode: the $kind file got a journal"
    expect_error "$want" "$bin" eval --db "$bad" "${run[@]}"
    [ "$(sha256sum <"$bad")" = "$sum" ] || fail "$mode: eval changed the $kind file"
  done
done

# 4. A damaged row: export fails and leaves the old export file as it was;
#    --partial writes the readable records, lists the damaged one, exits 3.
db="$work/rows.db"
cp "$work/delete/skills.db" "$db"
"$bin" skills --db "$db" show "$task" | sed 's#"task_id": *"[^"]*"#"task_id":"other/task"#' >"$work/other.json"
grep -q '"other/task"' "$work/other.json" || fail "could not make a second task's skill"
tr -d '\n' <"$work/other.json" >"$work/other.jsonl"; echo >>"$work/other.jsonl"
"$bin" skills --db "$db" import "$work/other.jsonl" >/dev/null || fail "import of a second task"
sqlite3 "$db" "UPDATE skill_versions SET plan_json = '[oops' WHERE task_id = '$task';"
echo "the previous export" >"$work/rows.jsonl"
expect_error "corrupt_data.*$task" "$bin" skills --db "$db" export "$work/rows.jsonl"
[ "$(cat "$work/rows.jsonl")" = "the previous export" ] || fail "a failed export changed the file it was to replace"
[ ! -e "$work/rows.jsonl.partial" ] || fail "a failed export left its temporary file"
rc=0; out="$("$bin" skills --db "$db" export --partial "$work/rows.jsonl" 2>&1)" || rc=$?
[ "$rc" = 3 ] || fail "export --partial with a damaged row: exit $rc, want 3: $out"
grep -q "$task" <<<"$out" || fail "export --partial does not name the damaged task: $out"
[ "$(tail -n 1 <<<"$out")" = "completed with 1 errors: 1 records could not be read" ] || fail "last line: $out"
[ "$(wc -l <"$work/rows.jsonl")" = 1 ] && grep -q '"other/task"' "$work/rows.jsonl" ||
  fail "export --partial did not write the readable record"

# 3. A 0-byte file is not_found for the commands that read, and stays 0 bytes.
: >"$work/empty.db"
expect_error "not_found" "$bin" eval --db "$work/empty.db" "${run[@]}"
expect_error "not_found" "$bin" report --db "a=$work/empty.db" "${run[@]}" --out "$work/report_empty"
expect_error "not_found" "$bin" skills --db "$work/empty.db" list
expect_error "not_found" "$bin" skills --db "$work/empty.db" export "$work/e.jsonl"
expect_error "not_found" "$bin" skills copy "$work/empty.db" "$work/copy.db"
[ ! -s "$work/empty.db" ] || fail "a read wrote into the 0-byte file"

# PostgreSQL locators (with the test server).
if [ -n "${VIRESKILL_TEST_POSTGRES:-}" ]; then
  schema="cli_db_$$"
  pg="$VIRESKILL_TEST_POSTGRES&schema=$schema"
  "$bin" skills copy "$work/wal/skills.db" "$pg" >/dev/null || fail "copy into PostgreSQL"
  "$bin" skills --store "$pg" export "$work/pg.jsonl" 2>/dev/null || fail "export from PostgreSQL"
  [ "$(wc -l <"$work/pg.jsonl")" = "$(wc -l <"$work/wal/out.jsonl")" ] || fail "PostgreSQL export lost records"
  counts="$("$bin" skills --store "$pg" list)"
  expect_error "is the memory FROM names" "$bin" skills copy "$pg" "$pg"
  [ "$("$bin" skills --store "$pg" list)" = "$counts" ] || fail "copy onto itself changed the PostgreSQL memory"
  "$bin" eval --store "$pg" "${run[@]}" >/dev/null 2>&1 || fail "eval from PostgreSQL"
  [ "$("$bin" skills --store "$pg" list)" = "$counts" ] || fail "eval changed the PostgreSQL memory's counters"
fi
echo "cli databases: ok"
