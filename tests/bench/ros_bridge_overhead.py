#!/usr/bin/python3
"""What the ROS bridge adds per plan step over the in-process run.

    ros_bridge_overhead.py BUILD_DIR [TRIALS]

Trains one built-in task through ROS (roscore, vireskill_sim_ros and
vireskill_ros on loopback, as the ros-labelled tests start them), then
replays the stored skill TRIALS times (default 10) through ROS and
in-process on the MuJoCo world (replay_in_process, same skill, same seeds),
and prints a table: seconds per rollout and per step, both ways, and the
difference per step. The ROS figure is the node's own timing of each
rollout (the service round trip is not part of a step).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "ros"))
import ros_bridge  # noqa: E402


def main():
    build = sys.argv[1]
    trials = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    bin_dir = os.path.join(build, "bin")
    call = os.path.join(build, "tests", "ros", "vireskill_ros_call")
    replay = os.path.join(build, "tests", "ros", "vireskill_replay_in_process")
    with tempfile.TemporaryDirectory(prefix="vireskill-ros-bench-") as work:
        rig = ros_bridge.Rig(bin_dir, call, work, sim_args=["--timing"])
        try:
            trained = rig.call("train", iterations=2)
            if not any(r["success"] for r in trained["result"]["records"]):
                raise SystemExit("training stored no skill: " + json.dumps(trained))
            seeds = list(range(100, 100 + trials))
            ros_runs = []
            start = rig.log_size("sim")
            for s in seeds:  # one call per seed: the same seeds as in-process
                r = rig.call("replay", seed=s)
                ros_runs += r["result"]["rollouts"]
            # What the sim node spent rendering its cameras after each change
            # (a real camera's frames cost the robot's computer nothing).
            snapshots = [float(line.split()[-2]) for line in rig.log("sim", since=start).splitlines()
                         if line.startswith("sim_ros timing: snapshot")]
        finally:
            rig.stop()
        out = subprocess.run([replay, os.path.join(work, "skills.db"), ros_bridge.TASK] + [str(s) for s in seeds],
                             check=True, capture_output=True, text=True).stdout
        local_runs = [json.loads(line) for line in out.splitlines()]

    def per_step(runs):
        return [r["seconds"] / max(1, r["steps"]) for r in runs]

    print(f"{'seed':>6} {'steps':>5} {'in-process s':>12} {'ROS s':>8}")
    for a, b in zip(local_runs, ros_runs):
        print(f"{a['seed']:6d} {a['steps']:5d} {a['seconds']:12.3f} {b['seconds']:8.3f}" +
              ("" if a["success"] == b["success"] else f"   success differs: in-process {a['success']}, ROS {b['success']}"))
    rows = [("in-process", local_runs), ("through ROS", ros_runs)]
    print(f"{'':12} {'rollouts':>8} {'successes':>9} {'s/rollout':>10} {'ms/step':>8}")
    for name, runs in rows:
        print(f"{name:12} {len(runs):8d} {sum(r['success'] for r in runs):9d} "
              f"{statistics.median(r['seconds'] for r in runs):10.3f} {1000 * statistics.median(per_step(runs)):8.1f}")
    diff = [1000 * (a - b) for a, b in zip(per_step(ros_runs), per_step(local_runs))]
    print(f"bridge overhead per step (median of {len(diff)} paired rollouts): {statistics.median(diff):.1f} ms")
    steps = sum(r["steps"] for r in ros_runs)
    # In-process the world renders too (its recorded frames and detect()'s
    # views), so this is context, not a part to subtract.
    print(f"the sim node rendered its two RGB-D + mask cameras {len(snapshots)} times "
          f"({len(snapshots) / max(1, steps):.1f} per step, median {statistics.median(snapshots) if snapshots else 0:.1f} ms each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
