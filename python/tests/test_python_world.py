"""A world written in Python under the C++ executor, trainer and evaluator;
Python models, embedders, planners, reflectors and stores plugged in."""
import pickle
import threading

import numpy as np
import pytest

import vireskill
from worlds import TASK, SeeingTableWorld, TableWorld

PLAN = vireskill.Plan(["move to 12cm on top of the red block", "grasp the red block at 75% of its height",
                       "move up by 12cm at 66% speed",
                       "move the red block onto the plate, 2cm above its top, 4cm to the front of its center at 46% speed",
                       "open gripper", "back to default pose"])


def test_offline_plan_then_execute_in_a_python_world():
    world = TableWorld()
    planner = vireskill.OfflinePlanner()
    ctx = vireskill.PlanContext()
    ctx.object_names = ["red block", "plate"]
    ctx.seed = 1
    plan = planner.plan(TASK, ctx)
    assert plan == PLAN  # the offline planner's plan for this seed (as tests/capi's)
    rollout = vireskill.VoxelExecutor().run(vireskill.Skill(TASK.id, plan), TASK, world, seed=3, code_generator=planner)
    assert rollout.success and world.resets == 1
    assert len(rollout.steps) == len(plan) and rollout.frames  # the world's frames came back
    assert rollout.frames[0].rgb.shape == (8, 8, 3)
    assert rollout.model_calls == 0
    again = pickle.loads(pickle.dumps(rollout))
    assert again == rollout and len(again.frames) == len(rollout.frames)
    # Replay with no code generator: the programs are missing, so the step fails (never a model call).
    replay = vireskill.VoxelExecutor().run(vireskill.Skill(TASK.id, plan), TASK, world)
    assert not replay.success and replay.steps[0].error[0] == "cache_miss"


class WorldOnFire(Exception):
    pass


def test_a_python_exception_in_the_world_comes_back_as_itself():
    world = TableWorld(fail_reset_with=WorldOnFire("the simulator crashed"))
    with pytest.raises(WorldOnFire, match="the simulator crashed") as e:
        vireskill.VoxelExecutor().run(vireskill.Skill(TASK.id, PLAN), TASK, world)
    # The traceback reaches into the Python reset() that raised it.
    assert any(frame.name == "reset" for frame in e.traceback)


def test_an_environment_missing_a_method_is_a_clear_error():
    class Half(vireskill.Environment):
        def reset(self, task, seed):
            return vireskill.SceneInfo([], vireskill.Aabb([0, 0, 0], [1, 1, 1]))

    with pytest.raises(vireskill.UserError, match="must implement"):
        vireskill.VoxelExecutor().run(vireskill.Skill(TASK.id, PLAN), TASK, Half(), code_generator=vireskill.OfflinePlanner())


def test_train_and_evaluate_on_python_worlds_from_two_threads(tmp_path):
    events = []
    threads = set()

    def on_iteration(strategy, record):
        events.append((strategy, record.task, record.iteration, record.success))
        threads.add(threading.get_ident())

    report = vireskill.train([TASK, vireskill.Task("py/block_on_plate_2", TASK.description, group="object")],
                             TableWorld, out=str(tmp_path / "run"), strategies=["vireskill", "voxposer"], rounds=1,
                             iterations=2, trials=1, jobs=2, on_iteration=on_iteration)
    assert [r.strategy for r in report.runs] == ["vireskill", "voxposer"]
    # vireskill: 2 tasks x 2 iterations; voxposer: its one plan per task (one iteration each)
    assert len(events) == 2 * 2 + 2
    assert len(report.run("voxposer").records) == 2
    records = report.run("vireskill").records
    assert all(r.success for r in records) and records[0].action == "stored"
    assert "object" in report.table() and '"vireskill.report/1"' in report.to_json()
    assert (tmp_path / "run" / "report.html").exists()
    # A second call resumes from the journals: nothing runs again.
    events.clear()
    vireskill.train([TASK, vireskill.Task("py/block_on_plate_2", TASK.description, group="object")], TableWorld,
                    out=str(tmp_path / "run"), strategies=["vireskill", "voxposer"], rounds=1, iterations=2, trials=1,
                    on_iteration=on_iteration)
    result = vireskill.evaluate([TASK], TableWorld, store=str(tmp_path / "run" / "vireskill.db"), snapshots=2, trials=2)
    assert result.complete and result.learning_curve() == [1.0, 1.0]
    assert all(s.model_calls == 0 for s in result.scores)
    store = vireskill.SqliteSkillStore(str(tmp_path / "run" / "vireskill.db"), read_only=True)
    assert sorted(store.tasks()) == ["py/block_on_plate", "py/block_on_plate_2"]
    assert store.history(TASK.id)[0].version == 1


def test_reflection_and_repair_from_a_python_world_with_depth_and_masks(tmp_path):
    """A Python world whose frames carry depth, instance masks and the camera:
    the perception reflector sees the block bounce off the plate, the repair
    lowers the release, and ViReSkill beats Retry on the same seeds."""
    rates = {"vireskill": 0.0, "retry": 0.0}
    repaired = 0
    for seed in range(1, 7):
        report = vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / f"s{seed}"),
                                 strategies=["vireskill", "retry"], rounds=1, iterations=2, trials=2, seed=seed)
        for run in report.runs:
            rates[run.strategy] += run.evaluation.learning_curve()[-1] / 6
            assert run.failures_not_diagnosed == 0
        repaired += any(r.action == "replanned" and r.diagnosis.cause == "placed_off_target"
                        for r in report.run("vireskill").records)
    assert repaired >= 1
    assert rates["vireskill"] > rates["retry"], rates


class CountingPlanner(vireskill.Planner):
    """A lab's planner: here the offline planner, counted; it writes no programs itself."""

    def __init__(self):
        super().__init__()
        self.inner, self.calls = vireskill.OfflinePlanner(), {"plan": 0, "replan": 0}

    def name(self):
        return "lab-planner"

    def do_plan(self, task, context):
        self.calls["plan"] += 1
        return self.inner.plan(task, context)

    def do_replan(self, task, failed_plan, diagnosis, context):
        self.calls["replan"] += 1
        return self.inner.replan(task, failed_plan, diagnosis, context)


class CountingReflector(vireskill.Reflector):
    """A lab's reflector: the perception reflector, counted."""

    def __init__(self, needs=vireskill.Sensors(frames=True, perception=True)):
        super().__init__()
        self.inner, self.calls, self.wanted = vireskill.PerceptionReflector(), 0, needs

    def name(self):
        return "lab-reflector"

    def needs(self):
        return self.wanted

    def do_diagnose(self, task, skill, rollout):
        self.calls += 1
        return self.inner.diagnose(task, skill, rollout)


class CountingStore(vireskill.SkillStore):
    """A lab's store: the in-memory one behind a Python class, counted."""

    def __init__(self):
        super().__init__()
        self.inner, self.puts = vireskill.testing.InMemorySkillStore(), 0

    def do_put(self, skill, iteration):
        self.puts += 1
        return self.inner.put(skill, iteration)

    def do_get(self, task_id, as_of):
        return self.inner.get(task_id, as_of)

    def do_snapshot(self, as_of):
        return self.inner.snapshot(as_of)

    def do_history(self, task_id):
        return self.inner.history(task_id)

    def do_record_trial(self, task_id, version, success, key):
        self.inner.record_trial(task_id, version, success, key)

    def do_tasks(self):
        return self.inner.tasks()


def test_a_python_hosts_own_planner_reflector_and_store(tmp_path):
    """train() with the host's planner, reflector and store: each is used, the
    labels name them, and ViReSkill repairs through the host's reflector."""
    planner, reflector, stores = CountingPlanner(), CountingReflector(), {}

    def make_store(strategy):
        stores[strategy] = CountingStore()
        return stores[strategy]

    rates = {"vireskill": 0.0, "retry": 0.0}
    for seed in range(1, 7):
        report = vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / f"own{seed}"),
                                 strategies=["vireskill", "retry"], rounds=1, iterations=2, trials=2, seed=seed,
                                 planner=planner, reflector=reflector, store=make_store)
        assert report.run("vireskill").label.startswith("host planner lab-planner + host reflector lab-reflector")
        for run in report.runs:
            rates[run.strategy] += run.evaluation.learning_curve()[-1] / 6
        assert sorted(stores) == ["retry", "vireskill"]
        assert not (tmp_path / f"own{seed}" / "vireskill.db").exists()  # the skills live in the host's store
    assert planner.calls["plan"] > 0 and planner.calls["replan"] > 0 and reflector.calls > 0
    assert sum(s.puts for s in stores.values()) > 0
    assert rates["vireskill"] > rates["retry"], rates

    # A reflector needing state this world lacks: refused before training.
    with pytest.raises(vireskill.UnsupportedError, match="state"):
        vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / "needs"), strategies=["vireskill"],
                        rounds=1, iterations=1, trials=1, reflector=CountingReflector(vireskill.Sensors(state=True)))
    # Wrong kinds of argument: named before anything runs.
    with pytest.raises(TypeError, match="train\\(planner=...\\) must be a vireskill.Planner"):
        vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / "bad"), planner=object())
    with pytest.raises(TypeError, match="train\\(store=...\\)"):
        vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / "bad"), store=3)
    with pytest.raises(vireskill.UserError, match="expected a vireskill.SkillStore"):
        vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / "bad2"), strategies=["retry"], rounds=1,
                        iterations=1, trials=1, store=lambda strategy: "not a store")


def test_a_callback_returning_the_wrong_type_names_the_expected_one():
    class Sloppy(vireskill.Planner):
        def name(self):
            return "sloppy"

        def do_plan(self, task, context):
            return {"steps": ["grasp"]}

        def do_replan(self, task, failed_plan, diagnosis, context):
            return None

    with pytest.raises(vireskill.UserError, match="Planner.do_plan: returned dict, expected vireskill.Plan"):
        Sloppy().plan(TASK)


def test_a_reflector_the_world_cannot_serve_is_refused_before_training(tmp_path):
    rollouts = []

    class Counting(SeeingTableWorld):
        def follow(self, trajectory, step_index):
            rollouts.append(step_index)
            return super().follow(trajectory, step_index)

    with pytest.raises(vireskill.UnsupportedError, match="depth, instance masks and the camera"):
        vireskill.train([TASK], lambda: Counting(depth=False), out=str(tmp_path / "rgb"), strategies=["vireskill"],
                        rounds=1, iterations=2, trials=1)
    assert rollouts == []  # refused before the first rollout
    with pytest.raises(ValueError, match="reflector"):
        vireskill.train([TASK], SeeingTableWorld, out=str(tmp_path / "bad"), reflector="sideways")


def test_train_errors_are_typed(tmp_path):
    with pytest.raises(vireskill.InvalidArgumentError, match="bogus"):
        vireskill.train([TASK], TableWorld, out=str(tmp_path / "x"), strategies=["bogus"])

    def not_a_world():
        return 42

    with pytest.raises(vireskill.UserError, match="must return a vireskill.Environment"):
        vireskill.train([TASK], not_a_world, out=str(tmp_path / "y"), rounds=1, iterations=1, trials=1)


class ScriptedPlanner(vireskill.LanguageModel):
    """A Python model answering the planner's prompt with a fixed plan."""

    def __init__(self):
        super().__init__()
        self.requests = []

    def name(self):
        return "py-scripted"

    def do_complete(self, request):
        self.requests.append(request.phase)
        assert "put the red block on the plate" in request.messages[-1].content
        return "composer(\"grasp the red block\")\ncomposer(\"open gripper\")\n# done\n"


def test_a_python_language_model_drives_the_llm_planner():
    model = ScriptedPlanner()
    planner = vireskill.LlmPlanner(model)
    del model  # the planner keeps the Python model alive
    ctx = vireskill.PlanContext()
    ctx.object_names = ["red block", "plate"]
    assert planner.plan(TASK, ctx).steps == ["grasp the red block", "open gripper"]
    scripted = vireskill.testing.ScriptedModel().otherwise("composer(\"open gripper\")\n# done\n")
    assert vireskill.LlmPlanner(scripted).plan(TASK, ctx).steps == ["open gripper"]
    assert scripted.requests[0].phase == "plan"


class Letters(vireskill.Embedder):
    def name(self):
        return "py-letters"

    def dimension(self):
        return 26

    def do_embed(self, texts):
        out = np.zeros((len(texts), 26), np.float32)
        for i, t in enumerate(texts):
            for c in t:
                if "a" <= c <= "z":
                    out[i, ord(c) - 97] += 1
        return out


def test_retrieval_with_a_python_embedder_and_store(tmp_path):
    store = vireskill.SqliteSkillStore(str(tmp_path / "m.db"))
    store.put(vireskill.Skill("t/drawer", vireskill.Plan(["grasp the handle"]), "open the top drawer"), 1)
    store.put(vireskill.Skill("t/cup", vireskill.Plan(["grasp the cup"]), "put the cup on the tray"), 1)
    embedder = Letters()
    assert embedder.embed(["ab", "zz"]).shape == (2, 26)
    hits = vireskill.Retriever(store, embedder).retrieve("open the bottom drawer", k=1)
    assert [h.skill.task_id for h in hits] == ["t/drawer"] and hits[0].rule == "task_similarity"
    hits = vireskill.Retriever(store, vireskill.LexicalEmbedder()).retrieve("put the cup onto the tray", k=1)
    assert hits[0].skill.task_id == "t/cup"
    exported = store.export_jsonl(str(tmp_path / "m.jsonl"))
    assert (exported.records, exported.tasks, exported.problems) == (2, 2, [])
    # A bad line: all or nothing by default; partial imports the rest and says which line.
    lines = (tmp_path / "m.jsonl").read_text().splitlines()
    (tmp_path / "bad.jsonl").write_text(lines[0] + "\n{\"schema\": \"vireskill.skill_record/1\"\n" + lines[1] + "\n")
    fresh = vireskill.SqliteSkillStore(str(tmp_path / "fresh.db"))
    with pytest.raises(vireskill.DataError, match="line 2"):
        fresh.import_jsonl(str(tmp_path / "bad.jsonl"))
    assert fresh.tasks() == []
    imported = fresh.import_jsonl(str(tmp_path / "bad.jsonl"), partial=True)
    assert imported.records == 2 and [line for line, _ in imported.problems] == [2]
    assert "ImportReport(records=2" in repr(imported)
    copy = vireskill.testing.InMemorySkillStore()
    with pytest.raises(vireskill.NotFoundError):
        vireskill.SqliteSkillStore(str(tmp_path / "missing.db"), create_if_missing=False)
    assert copy.tasks() == []


class DictStore(vireskill.SkillStore):
    """A store written in Python (the skill store contract, simplified)."""

    def __init__(self):
        super().__init__()
        self.versions = {}

    def do_put(self, skill, iteration):
        raise RuntimeError("read-only store")

    def do_get(self, task_id, as_of):
        return None

    def do_snapshot(self, as_of):
        return []

    def do_history(self, task_id):
        return []

    def do_record_trial(self, task_id, version, success, key):
        pass

    def do_tasks(self):
        return []


def test_a_python_store_and_reflector():
    store = DictStore()
    assert store.tasks() == [] and store.get("a") is None
    with pytest.raises(RuntimeError, match="read-only store"):
        store.put(vireskill.Skill("a", vireskill.Plan(["x"])), 1)

    class Blame(vireskill.Reflector):
        def name(self):
            return "blame"

        def do_diagnose(self, task, skill, rollout):
            d = vireskill.Diagnosis()
            d.step_index, d.explanation = 0, f"{len(rollout.frames)} frames of {task.id}"
            return d

    failed = vireskill.Rollout()
    failed.add_frame(vireskill.Frame(np.zeros((2, 2, 3), np.uint8)))
    d = Blame().diagnose(TASK, vireskill.Skill(TASK.id, PLAN), failed)
    assert d.explanation == "1 frames of py/block_on_plate"


class SlowWorld(TableWorld):
    """Every follow() takes a while, so a run can be stopped in the middle."""

    def follow(self, trajectory, step_index):
        import time

        time.sleep(0.05)
        return super().follow(trajectory, step_index)


def test_cancel_from_another_thread(tmp_path):
    import time

    cancel = vireskill.Cancel()
    timer = threading.Timer(0.5, cancel.cancel)
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(vireskill.CancelledError):
        vireskill.train([TASK], SlowWorld, out=str(tmp_path / "c"), rounds=1, iterations=40, trials=1, cancel=cancel)
    assert time.monotonic() - t0 < 5.0
    assert cancel.cancelled


def test_keyboard_interrupt_stops_a_run_within_a_second(tmp_path):
    import _thread
    import time

    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        vireskill.train([TASK], SlowWorld, out=str(tmp_path / "k"), rounds=1, iterations=40, trials=1)
    assert time.monotonic() - t0 < 0.5 + 1.0
    # The interrupted study resumes from its journal.
    report = vireskill.train([TASK], TableWorld, out=str(tmp_path / "k"), rounds=1, iterations=2, trials=1, fresh=True)
    assert report.run("vireskill").records


def test_progress_bar(tmp_path, capsys):
    vireskill.train([TASK], TableWorld, out=str(tmp_path / "p"), rounds=1, iterations=2, trials=1, progress=True)
    err = capsys.readouterr().err
    assert "[" in err and "4/4" in err and "\r" in err
