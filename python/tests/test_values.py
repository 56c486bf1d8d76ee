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


def test_frame_pickles_with_and_without_depth_and_refuses_odd_depth_bytes():
    # Without perception the depth buffer is empty (no memcpy from a null
    # pointer: UBSan's "null pointer passed as argument" under scripts/test asan).
    plain = vireskill.Frame(np.full((2, 3, 3), 5, np.uint8), step_index=1)
    state = plain.__getstate__()
    assert state[5] == b"" and not plain.has_perception
    g = pickle.loads(pickle.dumps(plain))
    assert g.depth_mm is None and np.array_equal(g.rgb, plain.rgb) and not g.has_perception

    f = vireskill.Frame(np.zeros((2, 3, 3), np.uint8))
    depth = np.arange(6, dtype=np.uint16).reshape(2, 3) * 1000
    f.set_perception(depth, np.ones((2, 3), np.uint8), ["cup"], vireskill.FrameCamera(np.zeros(3), np.eye(3)))
    g = pickle.loads(pickle.dumps(f))
    assert g.has_perception and np.array_equal(g.depth_mm, depth) and g.segment_labels == ["cup"]

    # An odd-sized depth buffer is refused, never cut to a whole pixel count.
    state = list(f.__getstate__())
    for extra in (b"\x01", b"\x01\x02\x03"):
        bad = tuple(state[:5] + [state[5] + extra] + state[6:])
        h = vireskill.Frame.__new__(vireskill.Frame)
        with pytest.raises(ValueError, match=r"depth buffer has %d bytes, not a whole number of uint16" % (12 + len(extra))):
            h.__setstate__(bad)
    # A whole number of pixels that is not the frame's is refused too.
    bad = tuple(state[:5] + [state[5] + b"\x00\x00"] + state[6:])
    with pytest.raises(ValueError, match="do not match"):
        vireskill.Frame.__new__(vireskill.Frame).__setstate__(bad)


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


def test_the_package_version_is_cmakes():
    # pyproject.toml's version is what pip reports; __version__ is the
    # library's (CMake's project VERSION): a release bumps both or neither.
    import os
    import re
    import tomllib
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "..", "pyproject.toml"), "rb") as f:
        declared = tomllib.load(f)["project"]["version"]
    with open(os.path.join(here, "..", "..", "CMakeLists.txt"), encoding="utf-8") as f:
        cmake = re.search(r"project\(vireskill VERSION ([0-9.]+)", f.read()).group(1)
    assert declared == cmake == vireskill.__version__
