"""vireskill.sim: the MuJoCo world from Python, frames as numpy arrays."""
import numpy as np
import pytest

import vireskill
import vireskill.sim

pytestmark = pytest.mark.skipif(not vireskill.sim.available, reason="built without MuJoCo")


def test_suite_and_a_rollout_with_frames():
    tasks = {t.id: t for t in vireskill.sim.task_suite()}
    assert len(tasks) == 18
    task = tasks["object/red_block_in_basket"]
    world = vireskill.sim.MujocoEnvironment(image_width=64, image_height=64, frame_rate_hz=5.0)
    ctx = vireskill.PlanContext()
    ctx.object_names = world.reset(task, 1).object_names
    plan = vireskill.OfflinePlanner().plan(task, ctx)
    rollout = vireskill.VoxelExecutor(vireskill.ExecutorConfig("mujoco")).run(
        vireskill.Skill(task.id, plan), task, world, seed=1, code_generator=vireskill.OfflinePlanner())
    assert 1 <= len(rollout.steps) <= len(plan)
    assert rollout.frames and rollout.frames[0].rgb.shape == (64, 64, 3)
    assert rollout.frames[-1].rgb.std() > 0  # a rendered image, not a blank buffer
    assert world.detect("red block").name == "red block"
    with pytest.raises(vireskill.NotFoundError):
        world.detect("unicorn")


def test_bad_options_are_typed():
    with pytest.raises(vireskill.Error):
        vireskill.sim.task_suite("/nonexistent/tasks")


def test_depth_and_segmentation_as_views():
    task = {t.id: t for t in vireskill.sim.tasks()}["object/red_block_in_basket"]
    world = vireskill.sim.MujocoEnvironment(image_width=64, image_height=48)
    names = world.reset(task, 1).object_names
    view = world.render("front")
    assert view.color.rgb.shape == (48, 64, 3)
    depth, item = view.depth, view.item
    assert depth.shape == (48, 64) and depth.dtype == np.float32 and item.shape == (48, 64)
    assert np.shares_memory(depth, view.depth)
    finite = depth[np.isfinite(depth)]
    assert finite.size and 0.1 < finite.min() < 5.0
    seen = {names[i] for i in np.unique(item) if i >= 0}
    assert "red block" in seen
    del view
    assert np.isfinite(depth).any()  # the view keeps the render alive
    with pytest.raises(vireskill.NotFoundError):
        world.render("no such camera")


def test_frames_carry_perception_and_the_perception_reflector_reads_them():
    import pickle
    tasks = {t.id: t for t in vireskill.sim.task_suite()}
    task = tasks["object/red_block_in_basket"]
    world = vireskill.sim.MujocoEnvironment(image_width=96, image_height=96, frame_rate_hz=2.0)
    ctx = vireskill.PlanContext()
    ctx.object_names = world.reset(task, 1).object_names
    # A plan that lifts the block and never lets go: it fails without an error.
    plan = vireskill.Plan(["move to 10cm on top of the red block", "grasp the red block at 75% of its height",
                           "move up by 10cm"])
    rollout = vireskill.VoxelExecutor(vireskill.ExecutorConfig("mujoco")).run(
        vireskill.Skill(task.id, plan), task, world, seed=1, code_generator=vireskill.OfflinePlanner())
    assert not rollout.success
    frame = rollout.frames[-1]
    assert frame.has_perception
    assert frame.depth_mm.shape == (96, 96) and frame.depth_mm.dtype == np.uint16
    assert frame.segments.shape == (96, 96) and "red block" in frame.segment_labels
    assert frame.camera.fovy_degrees > 0
    back = pickle.loads(pickle.dumps(frame))
    assert back.has_perception and back.segment_labels == frame.segment_labels
    assert np.array_equal(back.depth_mm, frame.depth_mm)
    assert rollout.steps[-1].end_effector.gripper_opening > 0  # the block is between the fingers
    d = vireskill.PerceptionReflector().diagnose(task, vireskill.Skill(task.id, plan), rollout)
    assert d.kind == "logic_error"  # every chunk did its part; the plan never puts the block in the basket
    assert "basket" in d.explanation
    with pytest.raises(ValueError):
        vireskill.PerceptionReflector(mode="sideways")


LIBERO = __import__("pathlib").Path(__file__).resolve().parents[2] / "tests" / "data" / "libero_bddl"


def test_libero_task_files_from_python():
    tasks = vireskill.sim.task_suite(libero=str(LIBERO))
    assert len(tasks) == 40
    assert {t.group for t in tasks} == {"libero_object", "libero_spatial", "libero_goal", "libero_10"}
    task = next(t for t in tasks if t.id == "libero_goal/turn_on_the_stove")
    assert task.metadata["libero_source"] == "libero_goal/turn_on_the_stove.bddl"
    world = vireskill.sim.MujocoEnvironment(rendering=False, frame_rate_hz=0.0, libero_directory=str(LIBERO))
    names = world.reset(task, 0).object_names
    assert "flat stove" in names and "stove knob" in names
    assert not world.success()
    with pytest.raises(vireskill.Error):
        vireskill.sim.task_suite(libero=str(LIBERO / "no_such_suite"))
    # A world that was not given LIBERO's directory says so, and how to give it.
    plain = vireskill.sim.MujocoEnvironment(rendering=False, frame_rate_hz=0.0)
    with pytest.raises(vireskill.NotFoundError, match="libero_directory"):
        plain.reset(task, 0)


def test_the_arm_reading_and_an_executor_that_checks_the_arm():
    task = {t.id: t for t in vireskill.sim.tasks()}["object/red_block_in_basket"]
    arm_world = vireskill.sim.MujocoEnvironment(image_width=48, image_height=48, frame_rate_hz=0.0, robot="panda")
    ctx = vireskill.PlanContext()
    ctx.object_names = arm_world.reset(task, 1).object_names
    reading = arm_world.arm_reading()
    assert isinstance(reading, vireskill.ArmReading) and len(reading.joints) == 7
    assert reading.base.position[0] < -0.5  # behind the table's near edge
    config = vireskill.ExecutorConfig("mujoco-panda")
    assert config.arm is not None and config.arm.dof == 7
    assert config.remember_hidden_parts is True  # detect() keeps what the hand hides of an unmoved object
    config.remember_hidden_parts = False
    assert config.remember_hidden_parts is False
    config.remember_hidden_parts = True
    plan = vireskill.OfflinePlanner().plan(task, ctx)
    executor = vireskill.VoxelExecutor(config)
    rollout = executor.run(vireskill.Skill(task.id, plan), task, arm_world, seed=1,
                           code_generator=vireskill.OfflinePlanner())
    assert rollout.steps
    # The floating gripper has no arm: an executor with the arm's model refuses it, saying why.
    floating = vireskill.sim.MujocoEnvironment(image_width=48, image_height=48, frame_rate_hz=0.0, robot="floating")
    assert floating.arm_reading() is None
    with pytest.raises(vireskill.InvalidArgumentError, match="arm_reading"):
        executor.run(vireskill.Skill(task.id, plan), task, floating, seed=1, code_generator=vireskill.OfflinePlanner())

    # A host's world that reports another number of joints than the model has.
    class ThreeJoints(vireskill.Environment):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def reset(self, task, seed):
            return self.inner.reset(task, seed)

        def object_names(self):
            return self.inner.object_names()

        def workspace(self):
            return self.inner.workspace()

        def detect(self, name):
            return self.inner.detect(name)

        def end_effector(self):
            return self.inner.end_effector()

        def follow(self, trajectory, step_index):
            return self.inner.follow(trajectory, step_index)

        def success(self):
            return self.inner.success()

        def arm_reading(self):
            return vireskill.ArmReading([0.0, 0.1, 0.2], vireskill.Pose())

    with pytest.raises(vireskill.InvalidArgumentError, match="reports 3 joints"):
        executor.run(vireskill.Skill(task.id, plan), task, ThreeJoints(arm_world), seed=1,
                     code_generator=vireskill.OfflinePlanner())
