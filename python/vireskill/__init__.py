"""vireskill: LLM-based robot manipulation planning that learns over the robot's lifetime.

The C++ library for Python (pybind11). Plug in your own world by subclassing
:class:`Environment`, your own model by subclassing :class:`LanguageModel`,
and run the lifelong loop::

    import vireskill

    tasks = vireskill.sim.task_suite()[:2]
    report = vireskill.train(tasks, lambda: vireskill.sim.MujocoEnvironment(rendering=False),
                             out="runs/demo", strategies=["vireskill", "voxposer"],
                             rounds=1, iterations=2, trials=1, executor="mujoco")
    print(report.table())

Value types (Task, Plan, Skill, Rollout, Diagnosis, ...) have ``to_json()``,
``from_json()``, equality and pickling. Frames and voxel maps are numpy
arrays. Failures raise :class:`vireskill.Error` subclasses (vireskill.errors).
"""

from __future__ import annotations

from typing import Callable, Iterable, Optional, Sequence, Union

from . import errors
from ._core import (  # noqa: F401 - the public API
    Aabb,
    ChatMessage,
    ChatRequest,
    Completion,
    Diagnosis,
    Embedder,
    EndEffectorState,
    Environment,
    EvaluationResult,
    Executor,
    ExecutorConfig,
    FollowReport,
    Frame,
    Image,
    IterationRecord,
    LanguageModel,
    LexicalEmbedder,
    LlmPlanner,
    LmpContext,
    ModelConfig,
    ModelUsage,
    ObjectObservation,
    OfflinePlanner,
    OpenAiClient,
    OpenAiEmbedder,
    OpenAiEndpoint,
    OptimiserConfig,
    Plan,
    PlanContext,
    Planner,
    PointCloud,
    Pose,
    Provenance,
    Reflector,
    ReplayModel,
    Report,
    RetrievalHit,
    Retriever,
    Rollout,
    SceneInfo,
    SceneState,
    Skill,
    SkillStore,
    SkillVersion,
    SnapshotScore,
    SqliteSkillStore,
    StepRecord,
    StrategyRun,
    Task,
    Trajectory,
    ValueMapOptimiser,
    VoxelExecutor,
    VoxelPath,
    Waypoint,
    __version__,
    error_code_names,
)
from . import sim, testing  # noqa: E402,F401 - vireskill.sim, vireskill.testing
from .errors import (  # noqa: F401 - Error and its families at the top level
    BusyError,
    CancelledError,
    DataError,
    EnvironmentError,
    Error,
    InternalError,
    InvalidArgumentError,
    IOError,
    ModelError,
    NotFoundError,
    PlanningError,
    UnsupportedError,
    UserError,
)

EnvironmentFactory = Callable[[], Environment]


def _executor_config(executor: Union[str, ExecutorConfig, None]) -> ExecutorConfig:
    if executor is None:
        return ExecutorConfig()
    if isinstance(executor, str):
        return ExecutorConfig(preset=executor)
    return executor


def train(
    tasks: Iterable[Task],
    make_environment: EnvironmentFactory,
    *,
    out: str,
    strategies: Sequence[str] = ("vireskill",),
    rounds: int = 2,
    iterations: int = 5,
    trials: int = 5,
    jobs: int = 1,
    seed: int = 0,
    fresh: bool = False,
    wait: bool = False,
    model: Optional[LanguageModel] = None,
    models: Optional[ModelConfig] = None,
    executor: Union[str, ExecutorConfig, None] = None,
    on_iteration: Optional[Callable[[str, IterationRecord], None]] = None,
    on_snapshot: Optional[Callable[[str, str, int, int, int], None]] = None,
    title: str = "vireskill study",
) -> Report:
    """Trains and evaluates each strategy (Algorithms 1 and 2), as ``vireskill train``.

    ``make_environment`` is called once per worker (``jobs``) and must return a
    :class:`Environment` (your subclass, ``sim.MujocoEnvironment``, ...). With
    neither ``model`` (your LanguageModel) nor ``models`` (the built-in
    OpenAI-compatible endpoint) the planner and reflectors are the offline ones.
    ``executor`` is ``"default"``, ``"mujoco"`` (the MuJoCo world's table and
    gripper) or an :class:`ExecutorConfig`. Writes ``<out>/<strategy>.db``,
    resumable journals and ``report.json`` / ``report.html``; a rerun resumes.
    Callbacks run on worker threads (one at a time).
    """
    return _core_train(
        list(tasks), make_environment, list(strategies), str(out), rounds, iterations, trials, jobs, seed, fresh,
        wait, model, models, _executor_config(executor), on_iteration, on_snapshot, title)


def evaluate(
    tasks: Iterable[Task],
    make_environment: EnvironmentFactory,
    *,
    store: str,
    snapshots: int,
    trials: int = 5,
    jobs: int = 1,
    seed: int = 0,
    journal: str = "",
    executor: Union[str, ExecutorConfig, None] = None,
) -> EvaluationResult:
    """Scores the skills of one store at each snapshot 1..K over N trials (Algorithm 2); replays only."""
    return _core_evaluate(list(tasks), make_environment, str(store), snapshots, trials, jobs, seed, journal,
                          _executor_config(executor))


from ._core import _evaluate as _core_evaluate  # noqa: E402
from ._core import _train as _core_train  # noqa: E402
