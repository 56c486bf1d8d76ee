"""vireskill: LLM-based robot manipulation planning that learns over the robot's lifetime.

The C++ library for Python (pybind11). Plug in your own world by subclassing
:class:`Environment`, your own model by subclassing :class:`LanguageModel`,
and run the lifelong loop::

    import vireskill

    tasks = vireskill.sim.task_suite()[:2]
    world = lambda: vireskill.sim.MujocoEnvironment(image_width=64, image_height=64, frame_rate_hz=2.0)
    report = vireskill.train(tasks, world,  # rendered frames: what the perception reflector reads
                             out="runs/demo", strategies=["vireskill", "voxposer"],
                             rounds=1, iterations=2, trials=1, executor="mujoco")
    print(report.table())

Value types (Task, Plan, Skill, Rollout, Diagnosis, ...) have ``to_json()``,
``from_json()``, equality and pickling. Frames and voxel maps are numpy
arrays. Failures raise :class:`vireskill.Error` subclasses (vireskill.errors).
"""

from __future__ import annotations

import atexit as _atexit
import logging as _logging
import os as _os
from typing import Callable, Iterable, Optional, Sequence, Union

# An installed package carries the MuJoCo task suite (setup.py); a build-tree
# package finds it in the source tree, where the library looks by itself.
_packaged_tasks = _os.path.join(_os.path.dirname(__file__), "data", "tasks")
if _os.path.isdir(_packaged_tasks) and not _os.environ.get("VIRESKILL_TASKS_DIR"):
    _os.environ["VIRESKILL_TASKS_DIR"] = _packaged_tasks
# ...and LIBERO's object assets (the scenes of LIBERO's task files).
_packaged_libero = _os.path.join(_os.path.dirname(__file__), "data", "libero_assets")
if _os.path.isdir(_packaged_libero) and not _os.environ.get("VIRESKILL_LIBERO_ASSETS"):
    _os.environ["VIRESKILL_LIBERO_ASSETS"] = _packaged_libero

from . import errors
from ._core import (  # noqa: F401 - the public API
    Aabb,
    CallLog,
    Cancel,
    ChatMessage,
    ChatRequest,
    CollisionWorld,
    Completion,
    Diagnosis,
    Embedder,
    EndEffectorState,
    EnvelopeViolation,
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
    MotionLimits,
    MotionPlanner,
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
    RobotModel,
    ArmPlanner,
    Pose,
    Provenance,
    RecordingModel,
    Reflector,
    ReplayModel,
    Report,
    RetrievalHit,
    Retriever,
    Rollout,
    SafetyEnvelope,
    LastFrameReflector,
    SceneInfo,
    SceneState,
    Sensors,
    ArmReading,
    SceneSummaryReflector,
    StateReflector,
    PerceptionReflector,
    ObjectProperty,
    FrameCamera,
    VideoReflector,
    Skill,
    PostgresSkillStore,
    SkillMemory,
    ExportReport,
    ImportReport,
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
    open_store,
    time_parametrise,
)
from . import _core, sim, testing  # noqa: E402,F401 - vireskill.sim, vireskill.testing
from ._core import _evaluate as _core_evaluate
from ._core import _train as _core_train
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

# The library's log goes to Python's logging: the "vireskill.<source>" loggers
# ("vireskill.executor", "vireskill.memory.sqlite", ...). With no handler
# configured, logging's last resort prints warnings and errors to stderr, as
# the library did by itself.
_PY_LEVELS = (_logging.DEBUG, _logging.INFO, _logging.WARNING, _logging.ERROR)
_logger = _logging.getLogger("vireskill")


def _route_log(level: int, source: str, message: str) -> None:
    _logging.getLogger(f"vireskill.{source}" if source else "vireskill").log(_PY_LEVELS[min(level, 3)], message)


def set_log_level(level: Union[int, str]) -> None:
    """Sets the level of the ``vireskill`` logger and of the library's own log.

    ``level`` is a :mod:`logging` level (``logging.DEBUG``, ``"INFO"``, ...).
    Messages below it are not even produced by the C++ library (the library
    starts at WARNING); handlers and formatting are :mod:`logging`'s.
    """
    numeric = _logging.getLevelName(level.upper()) if isinstance(level, str) else level
    if not isinstance(numeric, int):
        raise ValueError(f"set_log_level: unknown level {level!r} (DEBUG, INFO, WARNING, ERROR)")
    _logger.setLevel(numeric)
    _core._set_log_level(0 if numeric <= _logging.DEBUG else 1 if numeric <= _logging.INFO
                         else 2 if numeric <= _logging.WARNING else 3 if numeric <= _logging.ERROR else 4)


_core._route_log(_route_log)
_atexit.register(_core._route_log, None)  # no Python calls from the library after shutdown begins


# "mujoco": the MuJoCo world's table and its default robot, the Panda (hand and
# arm); "mujoco-floating": its floating gripper (a world made with robot="floating").
_EXECUTOR_PRESETS = ("default", "mujoco", "mujoco-panda", "mujoco-floating")


def _executor_config(executor: Union[str, ExecutorConfig, None]) -> ExecutorConfig:
    if executor is None:
        return ExecutorConfig()
    if isinstance(executor, str):
        return ExecutorConfig(preset=executor)
    return executor


def _whole(function: str, name: str, value: object, lo: int, hi: int) -> int:
    """An int argument within [lo, hi], or the error naming it (bool is not a number here)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{function}({name}=...) must be an int, not {type(value).__name__}")
    if not lo <= value <= hi:
        raise ValueError(f"{function}({name}=...) must lie in {lo}..{hi}, got {value}")
    return value


def _checked_tasks(function: str, tasks: Iterable[Task]) -> list:
    if isinstance(tasks, Task):
        raise TypeError(f"{function}(tasks=...) must be a list of vireskill.Task, not one Task (wrap it: [task])")
    out = list(tasks)
    if not out:
        raise ValueError(f"{function}(tasks=...) is empty: give at least one vireskill.Task")
    for i, t in enumerate(out):
        if not isinstance(t, Task):
            raise TypeError(f"{function}(tasks=...)[{i}] must be a vireskill.Task, not {type(t).__name__}")
    return out


def _checked_factory(function: str, make_environment: object) -> None:
    if isinstance(make_environment, Environment):
        raise TypeError(f"{function}(make_environment=...) must make an environment per worker: pass the class or "
                        f"a function (lambda: {type(make_environment).__name__}(...)), not an instance")
    if not callable(make_environment):
        raise TypeError(f"{function}(make_environment=...) must be callable, not {type(make_environment).__name__}")


def _checked_common(function: str, trials: int, jobs: int, seed: int, executor: object, cancel: object) -> None:
    _whole(function, "trials", trials, 1, 1000)
    _whole(function, "jobs", jobs, 1, 64)
    _whole(function, "seed", seed, 0, 2**64 - 1)
    if executor is not None and not isinstance(executor, (str, ExecutorConfig)):
        raise TypeError(f"{function}(executor=...) must be a preset name or an ExecutorConfig, "
                        f"not {type(executor).__name__}")
    if isinstance(executor, str) and executor not in _EXECUTOR_PRESETS:
        raise ValueError(f"{function}(executor=...) must be one of {', '.join(map(repr, _EXECUTOR_PRESETS))}, "
                         f"not {executor!r}")
    if cancel is not None and not isinstance(cancel, Cancel):
        raise TypeError(f"{function}(cancel=...) must be a vireskill.Cancel, not {type(cancel).__name__}")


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
    progress: bool = False,
    cancel: Optional[Cancel] = None,
    reflector: Union[str, Reflector] = "perception",
    store: Union[str, Callable[[str], SkillStore]] = "",
    planner: Optional[Planner] = None,
) -> Report:
    """Trains and evaluates each strategy (Algorithms 1 and 2), as ``vireskill train``.

    ``make_environment`` is called once by each worker (``jobs``) for
    training and once for evaluation, and must return a
    :class:`Environment` (your subclass, ``sim.MujocoEnvironment``, ...). With
    neither ``model`` (your LanguageModel) nor ``models`` (the built-in
    OpenAI-compatible endpoint) the planner and reflectors are the offline ones:
    ``reflector="perception"`` (default: from the frames' depth and instance
    masks), ``"oracle"`` (privileged simulator state) or ``"auto"`` (the best
    one the world's declared ``Environment.sensors()`` support; the report's
    column labels say which). A reflector the world cannot serve (declared
    sensors) is refused before the first rollout; a run none of whose failures
    could be diagnosed raises, and each run reports
    ``failures_not_diagnosed``.
    ``executor`` is ``"default"``, ``"mujoco"`` (the MuJoCo world's table and
    its default robot, the Panda; ``"mujoco-panda"`` the same), ``"mujoco-floating"``
    (for a world made with ``robot="floating"``) or an :class:`ExecutorConfig`. Writes ``<out>/<strategy>.db``
    (or, with ``store``, the memories in that store: ``postgresql://...`` is
    shared with other trainers, one schema per strategy unless it names one
    with ``schema=``), resumable journals and ``report.json`` /
    ``report.html``; a rerun resumes.
    Your own parts replace the built-in ones for every strategy: ``planner``
    (a :class:`Planner` subclass: plans, repairs and, through
    ``do_generate_lmp``, the executor's programs), ``reflector`` (a
    :class:`Reflector` subclass instead of a name: diagnoses the failures of
    the strategies that reflect; its ``needs()`` are checked against the
    world's sensors) and ``store`` (a callable ``strategy -> SkillStore``
    instead of a locator: each strategy's skill memory). Report labels name
    them (``host planner <name>``).
    Callbacks run on worker threads (one at a time). ``progress=True`` shows a
    text progress bar (terminals and notebooks). Ctrl-C or ``cancel.cancel()``
    stops the run within about a second (KeyboardInterrupt / CancelledError);
    calling train again resumes it.
    """
    # Every argument is checked here, by its own name, before anything runs.
    tasks = _checked_tasks("train", tasks)
    _checked_factory("train", make_environment)
    if not isinstance(out, (str, _os.PathLike)) or not _os.fspath(out):
        raise ValueError("train(out=...) must name an output directory")
    if isinstance(strategies, str) or not all(isinstance(n, str) for n in strategies):
        raise TypeError(f"train(strategies=...) must be a list of names, e.g. [{strategies!r}]"
                        if isinstance(strategies, str) else "train(strategies=...) must be a list of str")
    strategies = list(strategies)
    if not strategies:
        raise ValueError("train(strategies=...) is empty")
    _whole("train", "rounds", rounds, 1, 100)
    _whole("train", "iterations", iterations, 1, 100)
    _checked_common("train", trials, jobs, seed, executor, cancel)
    for name, value in (("fresh", fresh), ("wait", wait), ("progress", progress)):
        if not isinstance(value, bool):
            raise TypeError(f"train({name}=...) must be True or False, not {type(value).__name__}")
    if model is not None and not isinstance(model, LanguageModel):
        raise TypeError(f"train(model=...) must be a vireskill.LanguageModel, not {type(model).__name__}")
    if models is not None and not isinstance(models, ModelConfig):
        raise TypeError(f"train(models=...) must be a vireskill.ModelConfig, not {type(models).__name__}")
    for name, value in (("on_iteration", on_iteration), ("on_snapshot", on_snapshot)):
        if value is not None and not callable(value):
            raise TypeError(f"train({name}=...) must be callable, not {type(value).__name__}")
    own_reflector = None
    if isinstance(reflector, Reflector):
        own_reflector, reflector = reflector, "perception"
    elif reflector not in ("perception", "oracle", "auto"):
        raise ValueError(
            f"train(reflector=...) must be 'perception', 'oracle', 'auto' or a vireskill.Reflector, not {reflector!r}")
    if planner is not None and not isinstance(planner, Planner):
        raise TypeError(f"train(planner=...) must be a vireskill.Planner, not {type(planner).__name__}")
    make_store = None
    if callable(store):
        make_store, store = store, ""
    elif not isinstance(store, (str, _os.PathLike)):
        raise TypeError(f"train(store=...) must be a locator (str) or a callable strategy -> SkillStore, "
                        f"not {type(store).__name__}")
    bar = _Progress(len(strategies) * len(tasks) * rounds * iterations * 2, title) if progress else None
    if bar is not None:
        on_iteration = bar.wrap_iteration(on_iteration)
        on_snapshot = bar.wrap_snapshot(on_snapshot)
    try:
        return _core_train(
            tasks, make_environment, strategies=strategies, out=_os.fspath(out), rounds=rounds,
            iterations=iterations, trials=trials, jobs=jobs, seed=seed, fresh=fresh, wait=wait, model=model,
            models=models, executor=_executor_config(executor), on_iteration=on_iteration,
            on_snapshot=on_snapshot, title=title, cancel=cancel, offline_reflector=reflector,
            store=_os.fspath(store), planner=planner, reflector=own_reflector, make_store=make_store)
    finally:
        if bar is not None:
            bar.close()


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
    cancel: Optional[Cancel] = None,
) -> EvaluationResult:
    """Scores the skills of one store (a SQLite path or ``postgresql://...?schema=NAME``) at each
    snapshot 1..K over N trials (Algorithm 2); replays only.
    With a ``journal`` a stopped evaluation resumes where it stopped."""
    tasks = _checked_tasks("evaluate", tasks)
    _checked_factory("evaluate", make_environment)
    if not isinstance(store, (str, _os.PathLike)) or not _os.fspath(store):
        raise ValueError("evaluate(store=...) must name a skill store (a path or a postgresql:// locator)")
    _whole("evaluate", "snapshots", snapshots, 1, 10000)
    _checked_common("evaluate", trials, jobs, seed, executor, cancel)
    return _core_evaluate(tasks, make_environment, store=_os.fspath(store), snapshots=snapshots, trials=trials,
                          jobs=jobs, seed=seed, journal=journal, executor=_executor_config(executor), cancel=cancel)


class _Progress:
    """A one-line text progress bar; carriage returns redraw it in terminals and notebooks alike."""

    def __init__(self, total: int, title: str, width: int = 30) -> None:
        import sys
        import time

        self.total, self.done, self.title, self.width = max(1, total), 0, title, width
        self.stream, self.start, self.clock = sys.stderr, time.monotonic(), time.monotonic

    def step(self, label: str) -> None:
        self.done = min(self.total, self.done + 1)
        filled = int(self.width * self.done / self.total)
        elapsed = self.clock() - self.start
        self.stream.write(f"\r{self.title}: [{'#' * filled}{'.' * (self.width - filled)}] "
                          f"{self.done}/{self.total} {elapsed:5.0f}s {label[:40]:<40}")
        self.stream.flush()

    def wrap_iteration(self, user):
        def on_iteration(strategy, record):
            self.step(f"{strategy} train {record.task} #{record.iteration}")
            if user is not None:
                user(strategy, record)
        return on_iteration

    def wrap_snapshot(self, user):
        def on_snapshot(strategy, task, snapshot, successes, trials):
            self.step(f"{strategy} eval {task} @{snapshot}")
            if user is not None:
                user(strategy, task, snapshot, successes, trials)
        return on_snapshot

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()



# The public API, for help(vireskill), pydoc and `from vireskill import *`:
# every class, function and error family the package exports (they are
# defined in vireskill._core, so pydoc would otherwise list none of them).
__all__ = sorted(
    [name for name, value in globals().items()
     if not name.startswith("_")
     and (getattr(value, "__module__", "") or "").startswith("vireskill")
     and not isinstance(value, type(_os))]
    + ["EnvironmentFactory", "errors", "sim", "testing", "__version__"])
