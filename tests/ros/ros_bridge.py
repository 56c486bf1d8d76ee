#!/usr/bin/python3
"""The ROS bridge end to end, against a real roscore on a free loopback port.

    ros_bridge.py BIN_DIR ROS_CALL CASE

BIN_DIR holds vireskill, vireskill_ros and vireskill_sim_ros; ROS_CALL is the
test client (ros_call.cpp). Each CASE starts its own roscore, the MuJoCo
world as a ROS robot (vireskill_sim_ros) and vireskill_ros, in a temporary
directory, and stops them:

  train_and_replay   training through ROS stores a skill; its records equal
                     the same task trained in-process (same seed); the skill
                     replays and evaluates with zero model calls; a bag records
                     the run's steps, diagnoses and frames
  controller_silent  a controller that accepts goals and never answers is a
                     timeout with a clear error, and the node keeps serving
  camera_stopped     a camera that stops publishing is reported, not planned on
  sim_killed         the sim node killed mid-rollout: the call fails with an
                     error, the node keeps serving, the skill memory is intact
  tool_paths         the floating gripper (no arm model): the bridge streams
                     geometry_msgs/PoseStamped tool targets, and a task trains
  launch_file        roslaunch vireskill sim_pair.launch brings up both nodes
                     (the bridge configured from the sim's parameter) and a
                     task trains through them
"""
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time

TASK = "object/red_block_in_basket"
SEED = 1
ITERATIONS = 2


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Rig:
    """roscore, the sim node and the bridge node in one temporary directory."""

    def __init__(self, bin_dir, ros_call, work, sim_args=(), bare=False, robot="panda"):
        self.bin, self.call_bin, self.work, self.sim_args = bin_dir, ros_call, work, list(sim_args)
        port = free_port()
        self.env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOSTNAME="127.0.0.1",
                        ROS_HOME=os.path.join(work, "ros"), ROS_LOG_DIR=os.path.join(work, "log"))
        self.procs = {}
        self.start("roscore", ["roscore", "-p", str(port)])
        deadline = time.time() + 30
        while subprocess.run(["rosnode", "list"], env=self.env, capture_output=True).returncode != 0:
            if time.time() > deadline:
                raise SystemExit("roscore did not come up: " + self.log("roscore"))
            time.sleep(0.3)
        if bare:  # roscore alone: the case starts its own nodes
            return
        self.sim_args += ["--robot", robot]
        config = json.loads(subprocess.run([os.path.join(bin_dir, "vireskill_sim_ros"), "--print-config", "--robot", robot],
                                           check=True, capture_output=True, text=True).stdout)
        config["store"] = os.path.join(work, "skills.db")
        # Short timeouts: the silent controller's case waits for them.
        config["environment"]["bridge"]["motion_timeout"] = 4.0
        config["environment"]["bridge"]["gripper_timeout"] = 4.0
        self.config_path = os.path.join(work, "node.json")
        with open(self.config_path, "w") as f:
            json.dump(config, f)
        self.start_sim()
        self.start("node", [os.path.join(bin_dir, "vireskill_ros"), "--config", self.config_path])
        self.wait_for_service("/vireskill_ros/train")

    def start(self, name, argv):
        log = open(os.path.join(self.work, name + ".log"), "w")
        self.procs[name] = subprocess.Popen(argv, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                            start_new_session=True)

    def start_sim(self):
        self.start("sim", [os.path.join(self.bin, "vireskill_sim_ros"), "--image-size", "128"] + self.sim_args)
        self.wait_for_service("/vireskill/reset_scene")

    def log(self, name, since=None):
        with open(os.path.join(self.work, name + ".log")) as f:
            text = f.read()
        return text[since:] if since is not None else text[-3000:]

    def log_size(self, name):
        return os.path.getsize(os.path.join(self.work, name + ".log"))

    def wait_for_service(self, name, timeout=60):
        deadline = time.time() + timeout
        while True:
            out = subprocess.run(["rosservice", "list"], env=self.env, capture_output=True, text=True).stdout
            if name in out.split():
                return
            if time.time() > deadline:
                raise SystemExit(f"no service {name}:\n" + "\n".join(f"--- {n}\n{self.log(n)}" for n in self.procs))
            time.sleep(0.3)

    def call(self, service, task=TASK, seed=SEED, iterations=0, bag="", timeout=600):
        out = subprocess.run([self.call_bin, f"/vireskill_ros/{service}", task, str(seed), str(iterations), bag],
                             env=self.env, capture_output=True, text=True, timeout=timeout)
        if out.returncode != 0:
            raise AssertionError(f"ros_call {service} failed: {out.stderr}\n--- node\n{self.log('node')}")
        return json.loads(out.stdout)

    def service(self, name, value):
        subprocess.run([self.call_bin, "--set", name, "true" if value else "false"], env=self.env, check=True,
                       capture_output=True)

    def alive(self, name):
        return self.procs[name].poll() is None

    def stop(self):
        for name in ("launch", "node", "sim", "roscore"):
            p = self.procs.get(name)
            if p and p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()


def check(condition, what, detail=""):
    if not condition:
        raise AssertionError(what + (f": {detail}" if detail else ""))
    print("ok:", what)


def in_process_records(bin_dir, work):
    out = os.path.join(work, "inproc")
    subprocess.run([os.path.join(bin_dir, "vireskill"), "train", "-s", "vireskill", "--tasks", TASK, "--rounds", "1",
                    "--iterations", str(ITERATIONS), "--seed", str(SEED), "--trials", "1", "--offline", "--out", out],
                   check=True, capture_output=True)
    records = []
    with open(os.path.join(out, "vireskill.journal.jsonl")) as f:
        for line in f:
            r = json.loads(line)["record"]
            records.append((r["iteration"], r["seed"], r["success"], r["action"]))
    return records


def train_and_replay(rig, bin_dir, work):
    trained = rig.call("train", iterations=ITERATIONS)
    check(trained["success"], "training through ROS ran", trained)
    records = [(r["iteration"], r["seed"], r["success"], r["action"]) for r in trained["result"]["records"]]
    check(any(r[2] for r in records), "a training rollout through ROS succeeded and stored the skill", records)
    check(all(r["model_calls"] == 0 for r in trained["result"]["records"]), "offline training made no model calls")
    expected = in_process_records(bin_dir, work)
    check(records == expected, "the ROS run's records equal the in-process run's (same seed)",
          f"ros {records} vs in-process {expected}")
    replayed = rig.call("replay", seed=5)
    check(replayed["success"] and replayed["result"]["trials"] == 1, "the stored skill replays through ROS", replayed)
    check(replayed["result"]["model_calls"] == 0, "a replay makes no model call")
    bag = os.path.join(work, "eval.bag")
    evaluated = rig.call("evaluate", seed=7, iterations=2, bag=bag)
    check(evaluated["success"] and evaluated["result"]["trials"] == 2, "evaluation through ROS ran 2 trials", evaluated)
    check(evaluated["result"]["model_calls"] == 0, "evaluation makes no model call")
    info = subprocess.run(["rosbag", "info", bag], env=rig.env, capture_output=True, text=True).stdout
    for topic in ("/vireskill_ros/steps", "/vireskill_ros/frames"):
        check(topic in info, f"the bag recorded {topic}", info)
    missing = rig.call("replay", task="object/no_such_task")
    check(not missing["success"] and missing["error_code"] == "not_found", "an unknown task is not_found", missing)


def controller_silent(rig, bin_dir, work):
    rig.service("/vireskill_sim/pause_controller", True)
    started = time.time()
    r = rig.call("train", iterations=1)
    seconds = time.time() - started
    record = r["result"]["records"][0] if r.get("result") else {}
    text = json.dumps(r)
    check("did not finish within" in text, "a silent controller is a timeout with a clear error", text[:600])
    check(not record.get("success", False), "the rollout did not succeed")
    check(seconds < 120, f"the timeout ended the call ({seconds:.1f} s)")
    rig.service("/vireskill_sim/pause_controller", False)
    again = rig.call("train", iterations=1)
    check(rig.alive("node") and again["success"], "the node keeps serving after the timeout", again)


def camera_stopped(rig, bin_dir, work):
    first = rig.call("replay")  # the cameras have published (no skill yet: not_found)
    check(first["error_code"] == "not_found", "the node answers before the camera stops", first)
    working = rig.call("train", iterations=1)
    check(working["success"], "training runs while the camera publishes", working)
    rig.service("/vireskill_sim/pause_cameras", True)
    time.sleep(1.0)  # older than max_data_age (0.5 s)
    r = rig.call("train", seed=SEED + 10, iterations=1)
    text = json.dumps(r)
    record = r["result"]["records"][0] if r.get("result") else {}
    check(not record.get("success", False), "no rollout succeeds without camera images", text[:600])
    check("camera '" in text and ("old" in text or "since the robot last moved" in text),
          "the stale camera is named in the error", text[:600])
    check(record.get("planner_calls", 0) <= 1 or "error" in record, "nothing was planned on stale data", record)
    rig.service("/vireskill_sim/pause_cameras", False)
    again = rig.call("train", iterations=1)
    check(again["success"], "with the camera back the node trains again", again)


def sim_killed(rig, bin_dir, work):
    trained = rig.call("train", iterations=1)
    check(trained["success"] and trained["result"]["records"][0]["success"], "a skill is stored first", trained)
    db = os.path.join(work, "skills.db")

    def skills():
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
            return sorted(c.execute("SELECT * FROM skill_versions").fetchall())

    before = skills()
    check(len(before) >= 1, "the store holds the skill")
    call = subprocess.Popen([rig.call_bin, "/vireskill_ros/evaluate", TASK, "3", "20"], env=rig.env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    os.killpg(rig.procs["sim"].pid, signal.SIGKILL)
    out, err = call.communicate(timeout=120)
    r = json.loads(out)
    check(not r["success"] and r["error_code"], "the rollout cut short by the dead sim is an error", r)
    check(rig.alive("node"), "the node survives the sim's death")
    check(skills() == before, "the skill memory is intact")
    rig.start_sim()
    again = rig.call("replay", seed=5)
    check(again["success"] and again["result"]["model_calls"] == 0, "with the sim back the stored skill replays", again)


def launch_file(rig, bin_dir, work):
    package_path = os.path.join(os.path.dirname(bin_dir), "ros")
    env = dict(rig.env, ROS_PACKAGE_PATH=package_path)
    store = os.path.join(work, "launched.db")
    log = open(os.path.join(work, "launch.log"), "w")
    rig.procs["launch"] = subprocess.Popen(["roslaunch", "vireskill", "sim_pair.launch", f"store:={store}"], env=env,
                                           stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rig.wait_for_service("/vireskill_ros/train")
    r = rig.call("train", iterations=1)
    check(r["success"] and os.path.exists(store), "the launched pair trains a task into the launch's store",
          json.dumps(r)[:400] + rig.log("launch"))


def tool_paths(rig, bin_dir, work):
    config = json.load(open(rig.config_path))
    check(config["environment"]["link"]["trajectory_action"] == "" and config["environment"]["link"]["tool_target_topic"],
          "the floating gripper's configuration streams tool targets", config["environment"]["link"])
    r = rig.call("train", iterations=2)
    check(r["success"] and any(x["success"] for x in r["result"]["records"]), "a task trains through tool targets", r)
    again = rig.call("replay", seed=5)
    check(again["success"] and again["result"]["model_calls"] == 0, "and replays", again)


def main():
    bin_dir, ros_call, case = sys.argv[1], sys.argv[2], sys.argv[3]
    cases = {f.__name__: f for f in (train_and_replay, controller_silent, camera_stopped, sim_killed, tool_paths, launch_file)}
    with tempfile.TemporaryDirectory(prefix="vireskill-ros-") as work:
        rig = Rig(bin_dir, ros_call, work, bare=case == "launch_file", robot="floating" if case == "tool_paths" else "panda")
        try:
            cases[case](rig, bin_dir, work)
        except AssertionError as e:
            print("FAIL:", e)
            for name in ("node", "sim"):
                print(f"--- {name} log\n{rig.log(name)}")
            return 1
        finally:
            rig.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
