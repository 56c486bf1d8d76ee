#!/usr/bin/python3
"""A host in Python that uses only ctypes and libvireskill_c.so — no bindings:
a tabletop world written in Python behind vsk_environment_vtable, the offline
planner and the executor on it, then a training run (vsk_train) whose workers
each get a Python world from a factory callback.

    ctypes_host.py LIBVIRESKILL_C WORK_DIR      prints "N passed, M failed"
"""
import ctypes as C
import json
import sys

lib = C.CDLL(sys.argv[1])
work = sys.argv[2]

RESET = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_char_p, C.c_uint64, C.POINTER(C.c_char_p))
DETECT = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_char_p, C.POINTER(C.c_char_p))
END_EFFECTOR = C.CFUNCTYPE(C.c_int, C.c_void_p, C.POINTER(C.c_char_p))
FOLLOW = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_char_p, C.c_int32, C.POINTER(C.c_char_p))
SUCCESS = C.CFUNCTYPE(C.c_int, C.c_void_p, C.POINTER(C.c_int))
OPTIONAL = C.c_void_p  # callbacks this host leaves NULL
LAST_ERROR = C.CFUNCTYPE(C.c_char_p, C.c_void_p)
DESTROY = C.CFUNCTYPE(None, C.c_void_p)


class Vtable(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("user_data", C.c_void_p), ("reset", RESET), ("detect", DETECT),
                ("end_effector", END_EFFECTOR), ("follow", FOLLOW), ("success", SUCCESS),
                ("scene_points", OPTIONAL), ("frame_count", OPTIONAL), ("frame", OPTIONAL), ("state", OPTIONAL),
                ("last_error", LAST_ERROR), ("destroy", DESTROY), ("sensors", C.c_uint32), ("arm_reading", OPTIONAL)]


FACTORY = C.CFUNCTYPE(C.c_int, C.c_void_p, C.POINTER(C.c_void_p))
PROGRESS = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p)


class RunOptions(C.Structure):
    # The layout of the first release, without the later `model` member: an
    # older host's shorter struct keeps working (vsk_run_options only grows).
    _fields_ = [("struct_size", C.c_uint32), ("make_environment", FACTORY), ("environment_user_data", C.c_void_p),
                ("progress", PROGRESS), ("progress_user_data", C.c_void_p), ("cancel", C.c_void_p)]


lib.vsk_last_error_message.restype = C.c_char_p
lib.vsk_version_string.restype = C.c_char_p
lib.vsk_free.argtypes = [C.c_void_p]
for name in ["vsk_environment_create", "vsk_planner_create_offline", "vsk_executor_create", "vsk_planner_plan",
             "vsk_executor_run", "vsk_train"]:
    getattr(lib, name).restype = C.c_int
lib.vsk_environment_create.argtypes = [C.POINTER(C.c_void_p), C.POINTER(Vtable)]
lib.vsk_environment_destroy.argtypes = [C.c_void_p]
lib.vsk_planner_create_offline.argtypes = [C.POINTER(C.c_void_p)]
lib.vsk_planner_destroy.argtypes = [C.c_void_p]
lib.vsk_planner_plan.argtypes = [C.POINTER(C.c_void_p), C.c_void_p, C.c_char_p, C.c_char_p, C.c_uint64]
lib.vsk_executor_create.argtypes = [C.POINTER(C.c_void_p), C.c_char_p]
lib.vsk_executor_destroy.argtypes = [C.c_void_p]
lib.vsk_executor_run.argtypes = [C.POINTER(C.c_void_p), C.c_void_p, C.c_char_p, C.c_char_p, C.c_void_p, C.c_uint64,
                                 C.c_void_p, C.c_void_p]
lib.vsk_train.argtypes = [C.POINTER(C.c_void_p), C.c_char_p, C.POINTER(RunOptions)]


def take_string(pointer):
    """A string the library allocated: copy it, then vsk_free it."""
    if not pointer.value:
        return None
    text = C.string_at(pointer.value).decode()
    lib.vsk_free(pointer)
    return text


class PyWorld:
    """The same tabletop as tests/capi/c_world.h, in Python."""

    def __init__(self):
        self.boxes = {"red block": [[0.10, 0.10, 0.0], [0.14, 0.14, 0.04], True],
                      "plate": [[-0.20, -0.20, 0.0], [-0.05, -0.05, 0.01], False]}
        self.ee, self.gripper, self.held = [0.0, 0.0, 0.3], 1.0, None
        self.keep = b""  # the last JSON handed out: valid until the next callback
        self.error = b""
        self.calls = 0
        self.vtable = Vtable(C.sizeof(Vtable), None, RESET(self.reset), DETECT(self.detect),
                             END_EFFECTOR(self.end_effector), FOLLOW(self.follow), SUCCESS(self.success),
                             None, None, None, None, LAST_ERROR(self.last_error), DESTROY(self.destroy))

    def hand_out(self, value, out):
        self.keep = json.dumps(value).encode()
        out[0] = self.keep
        return 0

    def reset(self, _ud, task_json, seed, out):
        self.calls += 1
        self.boxes = {"red block": [[0.10, 0.10, 0.0], [0.14, 0.14, 0.04], True],
                      "plate": [[-0.20, -0.20, 0.0], [-0.05, -0.05, 0.01], False]}
        self.ee, self.gripper, self.held = [0.0, 0.0, 0.3], 1.0, None
        json.loads(task_json)  # the task crosses as JSON
        return self.hand_out({"object_names": list(self.boxes),
                              "workspace": {"min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 0.6]}}, out)

    def detect(self, _ud, name, out):
        name = name.decode()
        if name not in self.boxes:
            self.error = f"no object named '{name}'".encode()
            return 3
        lo, hi, _ = self.boxes[name]
        points = [[lo[0] + a / 2 * (hi[0] - lo[0]), lo[1] + b / 2 * (hi[1] - lo[1]), lo[2] + c / 2 * (hi[2] - lo[2])]
                  for a in range(3) for b in range(3) for c in range(3)]
        return self.hand_out({"name": name, "position": [(l + h) / 2 for l, h in zip(lo, hi)],
                              "aabb": {"min": lo, "max": hi}, "points": points}, out)

    def end_effector(self, _ud, out):
        return self.hand_out({"pose": {"position": self.ee, "orientation": [1, 0, 0, 0]},
                              "gripper_opening": self.gripper, "holding": self.held}, out)

    def follow(self, _ud, trajectory_json, _step, out):
        trajectory = json.loads(trajectory_json)
        for w in trajectory["waypoints"]:
            pos = w["pose"]["position"]
            if self.held:
                box = self.boxes[self.held]
                for a in range(3):
                    box[0][a] += pos[a] - self.ee[a]
                    box[1][a] += pos[a] - self.ee[a]
            self.ee = list(pos)
            close = w["gripper"] < 0.5
            if close and self.held is None and self.gripper >= 0.5:
                lo, hi, _ = self.boxes["red block"]
                if all(lo[a] - 0.03 <= self.ee[a] <= hi[a] + 0.03 for a in range(3)):
                    self.held = "red block"
            elif not close and self.held:
                self.drop(self.held)
                self.held = None
            self.gripper = 0.0 if close else 1.0
        return self.hand_out({"outcomes": ["reached"] * len(trajectory["waypoints"]), "completed": True}, out)

    def drop(self, name):
        lo, hi, _ = self.boxes[name]
        cx, cy, support = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0
        for other, (olo, ohi, _) in self.boxes.items():
            if other != name and olo[0] <= cx <= ohi[0] and olo[1] <= cy <= ohi[1] and ohi[2] <= lo[2] + 1e-9:
                support = max(support, ohi[2])
        height = hi[2] - lo[2]
        lo[2], hi[2] = support, support + height

    def success(self, _ud, out):
        lo, hi, _ = self.boxes["red block"]
        plo, phi, _ = self.boxes["plate"]
        cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
        out[0] = int(self.held is None and plo[0] <= cx <= phi[0] and plo[1] <= cy <= phi[1]
                     and abs(lo[2] - phi[2]) < 0.005)
        return 0

    def last_error(self, _ud):
        return self.error

    def destroy(self, _ud):
        pass


passed = failed = 0


def check(condition, what):
    global passed, failed
    if condition:
        passed += 1
    else:
        failed += 1
        print(f"FAIL: {what}; last error: {lib.vsk_last_error_message().decode()}", file=sys.stderr)


TASK = json.dumps({"id": "py/block_on_plate", "description": "put the red block on the plate", "suite": "py",
                   "group": "object"})

check(lib.vsk_version_number() > 0, "version")

# The executor on a Python world, with the offline planner writing the programs.
world = PyWorld()
env, planner, executor = C.c_void_p(), C.c_void_p(), C.c_void_p()
check(lib.vsk_environment_create(C.byref(env), C.byref(world.vtable)) == 0, "environment")
check(lib.vsk_planner_create_offline(C.byref(planner)) == 0, "planner")
check(lib.vsk_executor_create(C.byref(executor), None) == 0, "executor")
out = C.c_void_p()
check(lib.vsk_planner_plan(C.byref(out), planner, TASK.encode(), b'["red block", "plate"]', 1) == 0, "plan")
plan = json.loads(take_string(out))
skill = {"task_id": "py/block_on_plate", "plan": plan["steps"], "code": []}
check(lib.vsk_executor_run(C.byref(out), executor, json.dumps(skill).encode(), TASK.encode(), env, 3, planner,
                           None) == 0, "run")
rollout = json.loads(take_string(out))
check(rollout["success"] is True, f"the rollout succeeds: {[s.get('error') for s in rollout['steps']]}")
check(world.calls == 1, "the world was reset once")

# A callback error from Python reaches the caller as VSK_EUSER with the message.
bad_skill = {"task_id": "py/block_on_plate", "plan": ["grasp the green sphere", "open gripper"], "code": []}
rc = lib.vsk_executor_run(C.byref(out), executor, json.dumps(bad_skill).encode(), TASK.encode(), env, 3, planner, None)
text = take_string(out) if rc == 0 else None
check(rc == 0 and text is not None and "green sphere" in text, "an unknown object is a failed rollout naming it")
lib.vsk_environment_destroy(env)

# Training: one Python world per worker from the factory.
worlds = []


def make_environment(_ud, out_env):
    w = PyWorld()
    worlds.append(w)  # keep the world (and its callbacks) alive for the run
    return lib.vsk_environment_create(C.cast(out_env, C.POINTER(C.c_void_p)), C.byref(w.vtable))


events = []
factory = FACTORY(make_environment)
progress = PROGRESS(lambda _ud, event: events.append(json.loads(event)))
options = RunOptions(C.sizeof(RunOptions), factory, None, progress, None, None)
config = {"strategies": ["vireskill", "retry"], "tasks": [json.loads(TASK)], "out": f"{work}/run", "rounds": 1,
          "iterations": 2, "trials": 2, "seed": 5, "fresh": True}
rc = lib.vsk_train(C.byref(out), json.dumps(config).encode(), C.byref(options))
check(rc == 0, "train")
report = json.loads(take_string(out)) if rc == 0 else {"runs": []}
check([r["strategy"] for r in report["runs"]] == ["vireskill", "retry"], "both strategies ran")
check(all(r["training_complete"] for r in report["runs"]), "training completed")
check(len([e for e in events if e["phase"] == "train"]) == 4, f"training progress events: {len(events)}")
check(report["runs"] and report["runs"][0]["learning_curve"][-1] == 1.0, "the learned skill succeeds in evaluation")

lib.vsk_executor_destroy(executor)
lib.vsk_planner_destroy(planner)
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
