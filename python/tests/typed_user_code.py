"""User code that mypy checks against the package's stubs (python:mypy)."""
import numpy as np

import vireskill
import vireskill.sim


class Box(vireskill.Environment):
    def reset(self, task: vireskill.Task, seed: int) -> vireskill.SceneInfo:
        return vireskill.SceneInfo(["box"], self.workspace())

    def workspace(self) -> vireskill.Aabb:
        return vireskill.Aabb(np.zeros(3), np.ones(3))


def plan_for(task: vireskill.Task) -> list:
    planner: vireskill.Planner = vireskill.OfflinePlanner()
    return planner.plan(task, vireskill.PlanContext()).steps


def path_length(affordance: np.ndarray) -> int:
    path = vireskill.ValueMapOptimiser().optimise(affordance, np.array([1, 1, 1]))
    return len(path.path)


def first_error(report: vireskill.Report) -> str:
    for record in report.run("vireskill").records:
        if record.error is not None:
            return record.error[0]
    return ""


try:
    vireskill.Task.from_json("{}")
except vireskill.DataError as e:
    print(e.code)


# What the docs show must type-check as written (issue 33).
class Sparse(Box):
    def detect(self, name: str) -> "vireskill.ObjectObservation | None":
        return None  # not seen: the executor treats the object as absent

    def sensors(self) -> "vireskill.Sensors | None":
        return vireskill.Sensors(frames=True, perception=True)


unit = vireskill.Aabb([0, 0, 0], [1, 1, 1])  # points as lists
inside: bool = unit.contains([0.5, 0.5, 0.5])


def depth_at(frame: vireskill.Frame) -> int:
    depth = frame.depth_mm
    return 0 if depth is None else int(depth[0, 0])


def frame_count(rollout: vireskill.Rollout) -> int:
    frames: "list[vireskill.Frame]" = rollout.frames
    return len(frames)


def first_waypoint(trajectory: vireskill.Trajectory) -> vireskill.Waypoint:
    return trajectory.waypoints[0]


suite: "list[vireskill.Task]" = vireskill.sim.tasks()
version: str = vireskill.__version__
vireskill.set_log_level("INFO")
