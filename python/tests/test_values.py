"""Value types: JSON round trips, equality, pickling, repr; errors; frames as numpy views."""
import pickle

import numpy as np
import pytest

import vireskill


def test_task_plan_skill_round_trip_and_pickle():
    task = vireskill.Task("t/cup", "put the cup on the tray", suite="s", group="object", metadata={"k": "v"})
    plan = vireskill.Plan(["grasp the cup", "move the cup above the tray", "open gripper"])
    skill = vireskill.Skill("t/cup", plan, task_description=task.description)
    skill.code = {("composer", "grasp the cup"): "movable = parse_query_obj('gripper')"}
    for value, cls in [(task, vireskill.Task), (plan, vireskill.Plan), (skill, vireskill.Skill)]:
        assert cls.from_json(value.to_json()) == value
        assert pickle.loads(pickle.dumps(value)) == value
        assert repr(value).startswith(cls.__name__ + "(")
    assert skill.code[("composer", "grasp the cup")].startswith("movable")
    assert len(skill.content_hash) > 8
    changed = vireskill.Skill.from_json(skill.to_json())
    changed.plan = vireskill.Plan(["grasp the cup"])
    assert changed != skill and changed.content_hash != skill.content_hash


def test_bad_json_raises_the_data_family_with_the_path():
    with pytest.raises(vireskill.DataError) as e:
        vireskill.Skill.from_json('{"task_id": "a", "plan": [1]}')
    assert e.value.code == "parse_error"
    assert "plan" in e.value.message
    with pytest.raises(ValueError):  # an unknown LMP kind in code keys
        vireskill.Skill("a", vireskill.Plan()).code = {("composr", "x"): "y"}


def test_every_error_code_has_a_family():
    for code in vireskill.error_code_names():
        with pytest.raises(vireskill.Error) as e:
            vireskill._core._raise_error(code, "boom")
        assert e.value.code == code and e.value.message == "boom"
        assert type(e.value) is not vireskill.Error, code  # a family, not the base
        assert pickle.loads(pickle.dumps(e.value)).code == code
    with pytest.raises(vireskill.ModelError):
        vireskill._core._raise_error("rate_limited", "429")
    with pytest.raises(vireskill.PlanningError):
        vireskill._core._raise_error("no_path", "blocked")


def test_frames_are_numpy_views_without_a_copy():
    rgb = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    f = vireskill.Frame(rgb, step_index=2, timestamp=0.5)
    assert (f.width, f.height) == (5, 4)
    a, b = f.rgb, f.rgb
    assert a.shape == (4, 5, 3) and a.dtype == np.uint8
    assert np.shares_memory(a, b)  # both views of the frame's own pixels
    assert np.array_equal(a, rgb)
    a[0, 0, 0] = 99
    assert f.rgb[0, 0, 0] == 99
    g = pickle.loads(pickle.dumps(f))
    assert np.array_equal(g.rgb, f.rgb) and g.step_index == 2
    with pytest.raises(ValueError, match=r"\(height, width, 3\)"):
        vireskill.Frame(np.zeros((4, 5), np.uint8))
    with pytest.raises(TypeError, match="uint8"):
        vireskill.Frame(np.zeros((4, 5, 3), np.float32))


def test_views_keep_their_owner_alive():
    import gc

    view = vireskill.Frame(np.full((3, 3, 3), 7, np.uint8)).rgb  # the Frame is only referenced by the view
    gc.collect()
    assert view.base is not None and int(view.sum()) == 7 * 27
    cloud = vireskill.PointCloud(np.arange(12, dtype=np.float64).reshape(4, 3))
    points = cloud.points
    assert np.shares_memory(points, cloud.points) and points[3, 2] == 11.0
    del cloud
    gc.collect()
    assert points[3, 2] == 11.0


def test_geometry_and_observations():
    p = vireskill.Pose([0.1, 0.2, 0.3], [0, 1, 0, 0])
    assert np.allclose(p.position, [0.1, 0.2, 0.3]) and np.allclose(p.orientation, [0, 1, 0, 0])
    assert pickle.loads(pickle.dumps(p)) == p
    box = vireskill.Aabb([0, 0, 0], [1, 2, 3])
    assert np.allclose(box.center, [0.5, 1, 1.5]) and box.contains([0.5, 0.5, 0.5])
    cloud = vireskill.PointCloud(np.zeros((7, 3)))
    assert len(cloud) == 7 and cloud.points.shape == (7, 3)
    with pytest.raises(ValueError):
        vireskill.PointCloud(np.zeros((7, 2)))
    d = vireskill.Diagnosis()
    d.kind, d.cause, d.step_index, d.explanation = "logic_error", "goal_unmet", 1, "the cup is beside the tray"
    assert vireskill.Diagnosis.from_json(d.to_json()) == d
    with pytest.raises(ValueError):
        d.cause = "bad luck"
