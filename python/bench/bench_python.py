"""Measures the Python bindings' overhead; run by scripts/bench_python. Medians of repeated runs."""
import statistics
import time
import timeit

import numpy as np

import vireskill
import vireskill.testing
from vireskill._core import _bench

REPEATS = 7


def median(f):
    return statistics.median(f() for _ in range(REPEATS))


class Trivial(vireskill.Environment):
    def success(self):
        return True


class Forwarding(vireskill.Environment):
    """A Python world that is the C++ FakeEnvironment underneath: every call goes through the trampolines."""

    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    def reset(self, task, seed): return self.inner.reset(task, seed)
    def object_names(self): return self.inner.object_names()
    def workspace(self): return self.inner.workspace()
    def detect(self, name): return self.inner.detect(name)
    def scene_points(self): return self.inner.scene_points()
    def end_effector(self): return self.inner.end_effector()
    def follow(self, trajectory, step_index): return self.inner.follow(trajectory, step_index)
    def frames(self): return self.inner.frames()
    def frame_count(self): return self.inner.frame_count()
    def success(self): return self.inner.success()
    def state(self): return self.inner.state()


def fake_world():
    objects = [("red block", vireskill.Aabb([0.10, 0.10, 0.0], [0.14, 0.14, 0.04])),
               ("plate", vireskill.Aabb([-0.20, -0.20, 0.0], [-0.05, -0.05, 0.01]))]
    return vireskill.testing.FakeEnvironment(objects, fixtures=["plate"], goal=["on", "red block", "plate"])


def main():
    rows = []
    # 1. one callback
    env = Trivial()
    n = 200_000
    from_cpp = median(lambda: _bench.success_calls(env, n))
    from_python = median(lambda: timeit.timeit(env.success, number=n) / n)
    rows.append(("Environment callback, C++ -> Python", f"{from_cpp * 1e6:.2f} us", f"{from_python * 1e6:.2f} us (the method alone)",
                 f"{(from_cpp - from_python) * 1e6:.2f} us", "<= 5 us"))

    # 2. a rollout
    task = vireskill.Task("bench/block_on_plate", "put the red block on the plate", group="object")
    planner = vireskill.OfflinePlanner()
    ctx = vireskill.PlanContext()
    ctx.object_names = ["red block", "plate"]
    ctx.seed = 1
    plan = planner.plan(task, ctx)
    executor = vireskill.VoxelExecutor()
    skill = vireskill.Skill(task.id, plan)
    first = executor.run(skill, task, fake_world(), seed=1, code_generator=planner)
    assert first.success, first
    cpp_world, py_world = fake_world(), Forwarding(fake_world())

    def rollout(world):
        t0 = time.perf_counter()
        r = executor.run(skill, task, world, seed=1, code_generator=planner)
        assert r.success
        return time.perf_counter() - t0

    for _ in range(2):  # warm both
        rollout(cpp_world)
        rollout(py_world)
    cpp_t = median(lambda: rollout(cpp_world))
    py_t = median(lambda: rollout(py_world))
    rows.append(("pick-and-place rollout, FakeEnvironment", f"{cpp_t * 1e3:.1f} ms (C++ world)", f"{py_t * 1e3:.1f} ms (Python world)",
                 f"{(py_t / cpp_t - 1) * 100:+.1f} %", "<= +10 %"))

    # 3. a 100^3 map
    nvox = 100
    affordance = np.zeros((nvox, nvox, nvox))
    affordance[10, 90, 10] = 1.0
    avoidance = np.zeros((nvox, nvox, nvox))
    avoidance[50:62, 50:62, 50:62] = 1.0
    opt = vireskill.ValueMapOptimiser()
    start = [89, 9, 89]
    opt.optimise(affordance, start, avoidance)
    py_opt = median(lambda: timeit.timeit(lambda: opt.optimise(affordance, start, avoidance), number=5) / 5)
    cpp_opt = median(lambda: _bench.optimise_calls(affordance, avoidance, start, 5))
    rows.append(("optimise 100^3 (voxposer mode)", f"{cpp_opt * 1e3:.2f} ms (C++)", f"{py_opt * 1e3:.2f} ms (Python)",
                 f"{(py_opt / cpp_opt - 1) * 100:+.1f} %", "no copy (~0 %)"))

    print("| case | C++ | Python | binding overhead | target |")
    print("|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
