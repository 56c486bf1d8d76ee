#!/usr/bin/python3
"""Kill-and-resume: `vireskill train` killed with SIGKILL at seeded random
moments and resumed each time must end exactly where an uninterrupted run
with the same seed ends — the same skill versions (hashes, iterations,
provenance), the same trial counters, and the same report.json field by
field (timings aside).

    kill_and_resume.py VIRESKILL TASKS_DIR WORK_DIR [--chains 6] [--kills 5] [--min-kills 20] [--seed 1]

Each chain is one output directory: the run is killed `--kills` times and
resumed after each kill, then runs to the end and is compared. A kill moment
is a seeded random unit of work still to come (a training iteration or an
evaluated snapshot, counted by the journals' lines) plus a random delay into
it, so kills land in every phase whatever the machine's speed. 6 chains x 5 kills by default; at least --min-kills (20) must land.
Exit 0 when every chain matches; otherwise the first difference is printed.
"""
import argparse
import json
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time


def train_command(cli, tasks_dir, out):
    return [cli, "train", "--tasks-dir", tasks_dir, "--out", out, "--strategy", "vireskill,retry",
            "--rounds", "2", "--iterations", "3", "--trials", "2", "--jobs", "1", "--seed", "7",
            "--image", "64", "--frame-rate", "1"]


def run_to_end(cmd):
    started = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"run failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-3000:]}")
    return time.monotonic() - started


def journal_lines(out, strategies):
    """Units of work finished so far: lines of every training and evaluation journal."""
    n = 0
    for s in strategies:
        for name in (f"{s}.journal.jsonl", f"{s}.eval.jsonl"):
            try:
                with open(os.path.join(out, name), "rb") as f:
                    n += f.read().count(b"\n")
            except FileNotFoundError:
                pass
    return n


def run_and_kill_at(cmd, out, strategies, target, delay):
    """Starts the run; once `target` units are journaled, waits `delay` seconds
    and SIGKILLs it (a random moment inside the next unit of work). True if
    the kill landed, False if the run ended first."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while p.poll() is None and journal_lines(out, strategies) < target:
        time.sleep(0.002)
    if p.poll() is not None:
        return False
    try:
        p.wait(timeout=delay)
        return False
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGKILL)
        p.wait()
        return True


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def database_state(path):
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    versions = db.execute(
        "SELECT task_id, version, content_hash, provenance_json, trials, successes FROM skill_versions "
        "ORDER BY task_id, version").fetchall()
    puts = db.execute(
        "SELECT v.task_id, v.version, p.iteration FROM puts p JOIN skill_versions v ON v.id = p.version_id "
        "GROUP BY v.task_id, v.version, p.iteration ORDER BY v.task_id, p.iteration").fetchall()
    trials = db.execute(
        "SELECT v.task_id, v.version, t.trial_key, t.success FROM trials t JOIN skill_versions v "
        "ON v.id = t.version_id ORDER BY 1, 2, 3").fetchall()
    db.close()
    return {"versions": versions, "iterations": puts, "trials": trials}


def state(out, strategies):
    with open(os.path.join(out, "report.json")) as f:
        report = without_timings(json.load(f))
    return {"report": report, **{s: database_state(os.path.join(out, s + ".db")) for s in strategies}}


def first_difference(a, b, path="$"):
    if type(a) is not type(b):
        return f"{path}: {a!r} != {b!r}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}.{k}: only in {'resumed' if k in b else 'reference'}"
            d = first_difference(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, (list, tuple)):
        if len(a) != len(b):
            return f"{path}: {len(a)} items != {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path}: {a!r} (reference) != {b!r} (resumed)"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cli")
    ap.add_argument("tasks_dir")
    ap.add_argument("work")
    ap.add_argument("--chains", type=int, default=6)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--min-kills", type=int, default=20, help="fail unless at least this many kills landed")
    a = ap.parse_args()
    strategies = ["vireskill", "retry"]
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)

    reference = os.path.join(a.work, "reference")
    duration = run_to_end(train_command(a.cli, a.tasks_dir, reference))
    expected = state(reference, strategies)

    units = journal_lines(reference, strategies)  # the whole study's units of work
    per_unit = duration / max(units, 1)
    print(f"reference run: {duration:.1f} s, {units} journaled units")
    rng = random.Random(a.seed)
    kills = 0
    chain = -1
    # At least --chains directories, and more until --min-kills kills have
    # landed (a kill whose run finished first does not count), at most 4x.
    while chain + 1 < a.chains or (kills < a.min_kills and chain + 1 < 4 * a.chains):
        chain += 1
        out = os.path.join(a.work, f"chain{chain}")
        cmd = train_command(a.cli, a.tasks_dir, out)
        moments = []
        for _ in range(a.kills):
            done = journal_lines(out, strategies)
            if done >= units:
                break
            # A random unit still to come, and a random moment inside it: the
            # kills land in every phase (planning, execution, storing, evaluation).
            target = rng.randint(done, units - 1)
            delay = rng.uniform(0.0, 1.5 * per_unit)
            if run_and_kill_at(cmd, out, strategies, target, delay):
                kills += 1
                moments.append(f"unit {target}+{delay:.2f}s")
        run_to_end(cmd)  # the final resume
        got = state(out, strategies)
        diff = first_difference(expected, got)
        print(f"chain {chain}: killed at {', '.join(moments) or 'no moment'} -> "
              f"{'identical' if diff is None else 'DIFFERS'}")
        if diff:
            print(f"first difference: {diff}")
            return 1
    print(f"{kills} kills, {chain + 1} resumed runs: all identical to the uninterrupted run")
    if kills < a.min_kills:
        print(f"only {kills} kills landed before the runs finished: the test proves too little")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
