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


def test_robot_model_panda_and_urdf():
    """The built-in Panda and a URDF arm from Python: FK, IK round trip, Jacobian, errors."""
    import os

    panda = vireskill.RobotModel.panda()
    assert panda.dof == 7 and panda.joint_names[0] == "joint1"
    assert panda.upper_limits[3] == pytest.approx(-0.0698)
    target = panda.forward(panda.home)
    q = panda.inverse(target, seed=np.full(7, 0.1))
    assert panda.forward(q).position == pytest.approx(target.position, abs=1e-3)
    assert panda.jacobian(q).shape == (6, 7)
    assert panda.self_collision(panda.home) is None
    far = vireskill.Pose([2.0, 0.0, 0.5])
    with pytest.raises(vireskill.PlanningError, match="unreachable"):
        panda.inverse(far, restarts=1)
    with pytest.raises(vireskill.InvalidArgumentError, match="7 joints"):
        panda.forward(np.zeros(3))

    data = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "robots", "panda_arm.urdf")
    arm = vireskill.RobotModel.from_urdf(data, "panda_link0", "panda_hand", tool=vireskill.Pose([0, 0, 0.1034]))
    assert arm.forward(panda.home).position == pytest.approx(target.position, abs=1e-9)
    assert any("mesh" in n for n in arm.notes)
    with pytest.raises(vireskill.NotFoundError, match="nowhere"):
        vireskill.RobotModel.from_urdf(data, "panda_link0", "nowhere")
    with pytest.raises(vireskill.DataError, match="does not parse"):
        vireskill.RobotModel.from_urdf_string("<robot name='x'><link name='a'>", "a", "a")


def test_arm_planner_goes_around_a_post():
    """Joint trajectories for a host's arm from Python: around a post, and a Cartesian lift."""
    import math

    panda = vireskill.RobotModel.panda()
    world = vireskill.CollisionWorld(vireskill.Aabb([-1.5, -1.5, -0.5], [1.5, 1.5, 1.5]))
    a, r = 0.75, 0.46
    world.add_box("post", vireskill.Aabb([r * math.cos(a) - 0.05, r * math.sin(a) - 0.05, -0.05],
                                         [r * math.cos(a) + 0.05, r * math.sin(a) + 0.05, 0.30]))
    planner = vireskill.ArmPlanner(panda, world)
    goal = panda.home.copy()
    goal[0] = 1.5
    assert "post" in planner.collision((panda.home + goal) / 2)
    joints, tool = planner.plan(panda.home, goal)
    assert len(joints) >= 3 and len(tool) == len(joints)
    assert np.allclose(joints[-1], goal)
    lift = planner.tool_pose(panda.home)
    lift.position = lift.position + np.array([0.0, 0.0, 0.1])
    joints, tool = planner.cartesian(panda.home, lift)
    assert np.allclose(tool[-1].position, lift.position, atol=2e-3)
    bad = panda.home.copy()
    bad[0] = 0.75
    with pytest.raises(vireskill.InvalidArgumentError, match="post"):
        planner.plan(panda.home, bad)
