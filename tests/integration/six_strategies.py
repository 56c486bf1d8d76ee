#!/usr/bin/env python3
"""The paper's Table I offline: `vireskill train` with all six strategies and
--offline on two built-in tasks. Checks the table has the six columns and the
legend names each column's planner and reflector (perception, not the
oracle), that evaluation made no model call and — except VoxPoser, which
writes a line's programs when it first reaches it — no planner call, that no
VoxPoser trial failed with a cache_miss, that voxposer made one plan per task,
and that the oracle is labelled when asked for.

    six_strategies.py VIRESKILL_BINARY WORK_DIR
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path

STRATEGIES = ["voxposer", "retry", "reflexion", "reflect", "vireskill", "vireskill-no-transfer"]


def fail(why: str) -> None:
    print("FAIL:", why, file=sys.stderr)
    sys.exit(1)


def train(binary: str, out: Path, *extra: str) -> str:
    cmd = [binary, "train", "--offline", "--strategy", ",".join(STRATEGIES), "--tasks",
           "rlbench/push_button,object/red_block_in_basket", "--rounds", "1", "--iterations", "3", "--trials", "1",
           "--jobs", "2", "--out", str(out), *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    if run.returncode != 0:
        fail(f"{' '.join(cmd)} exited {run.returncode}: {run.stderr[-2000:]}")
    return run.stdout


def main() -> None:
    binary, work = sys.argv[1], Path(sys.argv[2])
    shutil.rmtree(work, ignore_errors=True)
    text = train(binary, work / "perception")
    header = next((l for l in text.splitlines() if l.strip().startswith("voxposer")), "")
    if header.split() != STRATEGIES:
        fail(f"table header {header.split()} is not the six strategies:\n{text}")
    for name in STRATEGIES:
        if f"  {name}: offline planner" not in text:
            fail(f"no legend line for {name}:\n{text}")
    if "perception reflector" not in text or "oracle" in text:
        fail(f"the offline reflector should be perception, not the oracle:\n{text}")
    report = json.loads((work / "perception" / "report.json").read_text())
    runs = {r["strategy"]: r for r in report["runs"]}
    if sorted(runs) != sorted(STRATEGIES):
        fail(f"report runs {sorted(runs)}")
    for name, r in runs.items():
        if r["model_calls"]["evaluation"] != 0:
            fail(f"{name}: evaluation made {r['model_calls']['evaluation']} model calls")
        if name != "voxposer" and r["planner_calls"]["evaluation"] != 0:
            fail(f"{name}: evaluation must replay, but made {r['planner_calls']['evaluation']} planner calls")
        written = sum(s.get("planner_calls", 0) for s in r["evaluation"])
        if written > r["planner_calls"]["evaluation"]:
            fail(f"{name}: {written} programs written in evaluation, {r['planner_calls']['evaluation']} planner calls")
        if r["planner_calls"]["training"] <= 0:
            fail(f"{name}: no planner call counted in training")
        if not r["label"]:
            fail(f"{name}: no label")
    kinds = [k for s in runs["voxposer"]["evaluation"] for k in s["failure_kinds"]]
    if "cache_miss" in kinds:
        fail(f"voxposer: evaluation trials failed with cache_miss (it writes programs as it reaches lines): {kinds}")
    plans = [x for x in runs["voxposer"]["training"]]
    if len(plans) != 2 or any(x["iteration"] != 1 for x in plans):
        fail(f"voxposer should run one iteration (its one plan) per task: {[(x['task'], x['iteration']) for x in plans]}")
    if report["last_iteration_table"]["labels"] != [runs[s]["label"] for s in STRATEGIES]:
        fail("the table's labels do not match the runs'")
    oracle = train(binary, work / "oracle", "--reflector", "oracle")
    if "oracle (privileged state)" not in oracle:
        fail(f"--reflector oracle is not labelled:\n{oracle}")
    print(text)


if __name__ == "__main__":
    main()
