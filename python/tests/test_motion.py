"""Motion from Python: a collision world, a planned detour, timing, the safety envelope."""
import numpy as np
import pytest

import vireskill

WORKSPACE = vireskill.Aabb([-0.5, -0.5, 0.0], [0.5, 0.5, 0.8])
DOWN = [0, 1, 0, 0]


def waypoints(*points):
    return vireskill.Trajectory([vireskill.Waypoint(vireskill.Pose(p, DOWN)) for p in points])


def test_detour_timing_and_envelope():
    world = vireskill.CollisionWorld(WORKSPACE, table_height=0.0)
    world.add_box("wall", vireskill.Aabb([-0.1, -0.3, 0.0], [0.1, 0.3, 0.45]))
    assert "wall" in world and world.first_collision(vireskill.Pose([0, 0, 0.2], DOWN)) == "wall"
    planner = vireskill.MotionPlanner(world, time_budget=2.0, seed=3)
    envelope = vireskill.SafetyEnvelope(WORKSPACE, max_step_distance=0.5, world=world)
    del world  # the planner and the envelope keep it alive
    straight = waypoints([-0.3, 0, 0.2], [0.3, 0, 0.2])
    path = planner.plan(straight)
    assert len(path) > 2  # a detour over the wall
    assert envelope.first_violation(path).rule == "time"  # untimed
    timed = vireskill.time_parametrise(path)
    assert timed.waypoints[-1].time_from_start > 0
    assert envelope.first_violation(timed) is None
    hit = envelope.first_violation(vireskill.time_parametrise(straight))
    assert hit.rule == "collision" and "wall" in hit.detail
    with pytest.raises(vireskill.PlanningError) as e:
        envelope.validate(vireskill.time_parametrise(straight))
    assert e.value.code == "envelope_violation"
    with pytest.raises(vireskill.PlanningError) as e:
        planner.plan(waypoints([-0.3, 0, 0.2], [2.0, 0, 0.2]))
    assert e.value.code == "out_of_workspace"
    with pytest.raises(vireskill.InvalidArgumentError):
        vireskill.MotionPlanner(vireskill.CollisionWorld(WORKSPACE), planner="Dijkstra")
