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
