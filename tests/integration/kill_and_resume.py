#!/usr/bin/python3
"""Kill-and-resume: `vireskill train` killed with SIGKILL at seeded random
moments and resumed each time must end exactly where an uninterrupted run
with the same seed ends — the same skill versions (hashes, iterations,
provenance), the same trial counters, and the same report.json field by
field (timings aside).

    kill_and_resume.py VIRESKILL TASKS_DIR WORK_DIR [--chains 5] [--kills 5] [--seed 1]

Each chain is one output directory: the run is killed `--kills` times, each
time at a moment drawn uniformly from what is left of the uninterrupted run's
duration (so kills land in training and in evaluation alike), and resumed
after each kill; then it runs to the end and is compared. chains x kills = 25 by default.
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


def run_and_kill(cmd, after):
    """Starts the run and SIGKILLs it `after` seconds later (if still running)."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        p.wait(timeout=after)
        return False  # finished before the kill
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
    ap.add_argument("--chains", type=int, default=5)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    strategies = ["vireskill", "retry"]
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)

    reference = os.path.join(a.work, "reference")
    duration = run_to_end(train_command(a.cli, a.tasks_dir, reference))
    expected = state(reference, strategies)
    started = time.monotonic()
    subprocess.run([a.cli, "--version"], stdout=subprocess.DEVNULL, check=True)
    startup = time.monotonic() - started
    print(f"reference run: {duration:.1f} s")

    rng = random.Random(a.seed)
    kills = 0
    for chain in range(a.chains):
        out = os.path.join(a.work, f"chain{chain}")
        cmd = train_command(a.cli, a.tasks_dir, out)
        moments = []
        done = 0.0  # roughly how much of the run the killed attempts got through
        for _ in range(a.kills):
            # Uniform over what is left of the run, so kills spread over
            # training and evaluation instead of bunching at the start.
            left = max(duration - done, 0.3 * duration / a.kills)
            at = rng.uniform(0.02, 0.8) * left
            if run_and_kill(cmd, at):
                kills += 1
                moments.append(f"{at:.2f}")
                done += max(0.0, at - startup)
        run_to_end(cmd)  # the final resume
        got = state(out, strategies)
        diff = first_difference(expected, got)
        print(f"chain {chain}: killed at {', '.join(moments) or 'no moment (finished first)'} s -> "
              f"{'identical' if diff is None else 'DIFFERS'}")
        if diff:
            print(f"first difference: {diff}")
            return 1
    print(f"{kills} kills, {a.chains} resumed runs: all identical to the uninterrupted run")
    if kills < min(20, a.chains * a.kills):
        print(f"only {kills} kills landed before the runs finished: the test proves too little")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
