"""Models, endpoints, the replay model and the reflectors, with no network (loopback only)."""
import socket

import numpy as np
import pytest

import vireskill
import vireskill.testing
from worlds import TASK


def closed_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    return port


def test_model_config_and_a_dead_endpoint():
    config = vireskill.ModelConfig.from_json(f'{{"base_url": "http://127.0.0.1:{closed_port()}/v1", "max_retries": 0}}')
    assert config.max_retries == 0 and "127.0.0.1" in config.describe()
    with pytest.raises(vireskill.InvalidArgumentError):
        vireskill.ModelConfig.from_json('{"max_retries": "many"}')
    endpoint = vireskill.OpenAiEndpoint(config)
    client = vireskill.OpenAiClient(endpoint)
    request = vireskill.ChatRequest()
    request.messages = [vireskill.ChatMessage("user", "hello")]
    with pytest.raises(vireskill.ModelError) as e:
        client.complete(request)
    assert e.value.code == "model_unavailable"
    embedder = vireskill.OpenAiEmbedder(endpoint)
    with pytest.raises(vireskill.ModelError):
        embedder.embed(["a cup"])
    empty = vireskill.ChatRequest()
    with pytest.raises(vireskill.InvalidArgumentError):  # validated before any call
        client.complete(empty)


def test_record_then_replay_with_no_model(tmp_path):
    with pytest.raises(vireskill.Error):
        vireskill.ReplayModel(str(tmp_path / "missing.jsonl"))
    path = str(tmp_path / "calls.jsonl")
    live = vireskill.testing.ScriptedModel().otherwise('composer("open gripper")\n# done\n')
    log = vireskill.CallLog(path)
    recorded = vireskill.LlmPlanner(vireskill.RecordingModel(live, log))
    ctx = vireskill.PlanContext()
    ctx.object_names = ["red block"]
    plan = recorded.plan(TASK, ctx)
    assert len(log) == 1 and '"phase":"plan"' in log.lines[0].replace(" ", "")
    del log, recorded
    replayed = vireskill.LlmPlanner(vireskill.ReplayModel(path)).plan(TASK, ctx)
    assert replayed == plan  # the same answer, from the file


def test_scripted_model_and_the_model_based_reflectors():
    model = vireskill.testing.ScriptedModel().otherwise('{"reflection": "slipped", "kind": "execution_failure"}')
    request = vireskill.ChatRequest()
    request.messages = [vireskill.ChatMessage("user", "why?")]
    assert model.complete(request).text.startswith("{")
    last = vireskill.LastFrameReflector(model)
    rollout = vireskill.Rollout()
    rollout.add_frame(vireskill.Frame(np.zeros((4, 4, 3), np.uint8)))
    skill = vireskill.Skill(TASK.id, vireskill.Plan(["grasp the red block", "open gripper"]))
    d = last.diagnose(TASK, skill, rollout)
    assert d.explanation == "slipped" and d.kind == "execution_failure"
    assert any(m.images for m in model.requests[-1].messages)  # the last frame was shown
    for cls in (vireskill.VideoReflector, vireskill.SceneSummaryReflector):
        assert cls(model).name()
    with pytest.raises(vireskill.InvalidArgumentError):  # a successful rollout has nothing to diagnose
        ok = vireskill.Rollout()
        ok.success = True
        vireskill.StateReflector().diagnose(TASK, skill, ok)


def test_a_python_model_failing_reaches_the_caller_as_itself():
    class Down(vireskill.LanguageModel):
        def name(self):
            return "down"

        def do_complete(self, request):
            raise ConnectionError("the lab's GPU server is down")

    request = vireskill.ChatRequest()
    request.messages = [vireskill.ChatMessage("user", "hello")]
    with pytest.raises(ConnectionError, match="GPU server"):
        Down().complete(request)
    planner = vireskill.LlmPlanner(Down())
    ctx = vireskill.PlanContext()
    ctx.object_names = ["red block"]
    with pytest.raises(ConnectionError):
        planner.plan(TASK, ctx)


def test_scene_state_values():
    s = vireskill.SceneState()
    s.add_object("cup", vireskill.Pose([0.1, 0, 0]), vireskill.Aabb([0, 0, 0], [0.1, 0.1, 0.1]))
    s.held = "cup"
    again = vireskill.SceneState.from_json(s.to_json())
    assert again == s and again.objects[0][0] == "cup"
    import pickle
    assert pickle.loads(pickle.dumps(s)) == s
    with pytest.raises(vireskill.DataError):
        vireskill.SceneState.from_json("[1, 2]")
