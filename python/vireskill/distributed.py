"""Training and evaluation on a Dask cluster, with a shared skill memory.

``vireskill.distributed.train`` is :func:`vireskill.train` with a
``dask.distributed.Client``: the same arguments, the same records and report,
the work spread over the cluster's workers::

    from dask.distributed import Client
    import vireskill, vireskill.distributed

    client = Client("tcp://scheduler:8786")
    report = vireskill.distributed.train(
        tasks, vireskill.sim.MujocoEnvironment, client=client,
        store="postgresql://lab@db/skills", out="out/study", strategies=["vireskill"])

How the work is split (Algorithm 1's order is kept):

* a unit is one training iteration of one task; every task's iteration i runs
  in parallel, and iteration i + 1 starts when all of them are done (the
  barrier the single-process trainer keeps too), so the memory each unit
  reads is P_{i-1}, as in one process;
* a unit continues its task from the task's journal lines so far (the
  trainer's exact resume), runs in a scratch directory on its worker with an
  environment of its own (``make_environment`` is called there), and returns
  its journal line; the skill it stores goes straight into ``store``;
* evaluation is one unit per task (Algorithm 2 over every snapshot);
* finally the client writes the journals to ``out`` and runs
  :func:`vireskill.train` there, which finds every iteration and trial done
  and writes ``report.json`` / ``report.html`` exactly as a single process
  would. The records and the report therefore equal ``vireskill.train``'s
  with the same seeds, whatever the number of workers.

Faults: a unit whose worker dies is run again elsewhere by Dask; it gives the
same line (puts are idempotent: the same skill at the same iteration adds no
version; trials are keyed). If the scheduler goes away, ``train`` raises
:class:`vireskill.IOError`; everything stored so far is in the store and the
journals of the finished iterations are in ``out``, so calling ``train``
again (with a new client) continues where it stopped.

The store must be one every worker reaches: a ``postgresql://`` URL (a
SQLite path works only when all workers share its file system and host).
"""

from __future__ import annotations

import json
import os
import tempfile
import uuid
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence

import vireskill
from vireskill import _core

__all__ = ["train", "evaluate"]


def _journal_path(directory: str, strategy: str, evaluation: bool = False) -> str:
    return os.path.join(directory, strategy + (".eval.jsonl" if evaluation else ".journal.jsonl"))


def _read_lines(path: str) -> List[str]:
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8") as f:
        return [line for line in f.read().splitlines() if line.strip()]


def _write_lines(path: str, lines: Sequence[str]) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("".join(line + "\n" for line in lines))
    os.replace(tmp, path)


def _run_unit(task, make_environment, strategy, store, training_lines, evaluation, until, rounds, iterations,
              trials, seed, executor, reflector, model, models):
    """One unit on a worker: the task's journals in a scratch directory, the trainer (and evaluator) resumed
    there; returns the journal lines the unit added."""
    with tempfile.TemporaryDirectory(prefix="vireskill-unit-") as scratch:
        _write_lines(_journal_path(scratch, strategy), training_lines)
        _core._train([task], make_environment, strategies=[strategy], out=scratch, rounds=rounds,
                     iterations=iterations, trials=trials, jobs=1, seed=seed, fresh=False, wait=False, model=model,
                     models=models, executor=vireskill._executor_config(executor), on_iteration=None,
                     on_snapshot=None, title="vireskill unit", cancel=None, offline_reflector=reflector, store=store,
                     train_until=0 if evaluation else until, evaluate=evaluation)
        if evaluation:
            return _read_lines(_journal_path(scratch, strategy, evaluation=True))
        return _read_lines(_journal_path(scratch, strategy))[len(training_lines):]


def _task_of(line: str) -> str:
    """The task of a training journal line (its record) or of an evaluation journal line (its score)."""
    doc = json.loads(line)
    return doc["record"]["task"] if "record" in doc else doc["score"]["task"]


def _gather(client, futures):
    """Waits for every unit; a scheduler or connection that goes away is an IOError."""
    try:
        return client.gather(futures)
    except vireskill.Error:
        raise
    except Exception as e:  # noqa: BLE001 - distributed raises many kinds for a lost scheduler
        if _is_cluster_failure(e):
            raise vireskill.IOError(
                "io_error", "the Dask cluster failed the study (%s: %s); every skill stored so far is in the "
                "store and finished iterations are journaled in the output directory: call train again to "
                "continue" % (type(e).__name__, e)) from e
        raise


def _is_cluster_failure(e: BaseException) -> bool:
    """A lost scheduler, worker or connection (as opposed to an error of the unit itself)."""
    names = {"CancelledError", "CommClosedError", "KilledWorker", "StreamClosedError"}
    return isinstance(e, (OSError, TimeoutError)) or type(e).__name__ in names


def train(
    tasks: Iterable[vireskill.Task],
    make_environment: Callable[[], Any],
    *,
    client: Any,
    store: str,
    out: str,
    strategies: Sequence[str] = ("vireskill",),
    rounds: int = 2,
    iterations: int = 5,
    trials: int = 5,
    jobs: int = 1,
    seed: int = 0,
    fresh: bool = False,
    wait: bool = False,
    model: Optional[vireskill.LanguageModel] = None,
    models: Optional[vireskill.ModelConfig] = None,
    executor: Optional[str] = None,
    on_unit: Optional[Callable[[str, str, int], None]] = None,
    title: str = "vireskill study",
    progress: bool = False,
    reflector: str = "perception",
) -> vireskill.Report:
    """:func:`vireskill.train` on a Dask cluster (``client``), into the shared ``store``.

    ``make_environment`` (and ``model``, if given) must be picklable: each
    worker calls it for its own environment. ``on_unit(strategy, task_id,
    iteration)`` is called on the client as units finish (iteration 0: the
    task's evaluation); ``progress=True`` prints a line per barrier. ``jobs``
    is the local resume's and has no effect on the cluster. Returns the same
    Report as :func:`vireskill.train`."""
    tasks = list(tasks)
    if not store:
        raise vireskill.InvalidArgumentError(
            "invalid_argument", "vireskill.distributed.train needs a store every worker reaches (postgresql://...)")
    ids = [t.id for t in tasks]
    if len(set(ids)) != len(ids):
        raise vireskill.InvalidArgumentError("invalid_argument", "a task id appears twice")
    if executor is not None and not isinstance(executor, str):
        raise vireskill.InvalidArgumentError(
            "invalid_argument", "vireskill.distributed takes the executor as a preset name ('default', 'mujoco'): "
            "it is sent to the workers")
    strategies = list(strategies)
    os.makedirs(out, exist_ok=True)
    run = uuid.uuid4().hex[:8]
    total = rounds * iterations
    for strategy in strategies:
        memory = _core.study_store_for(store, out, strategy, len(strategies))
        path = _journal_path(out, strategy)
        eval_path = _journal_path(out, strategy, evaluation=True)
        if fresh:
            for p in (path, eval_path):
                if os.path.exists(p):
                    os.remove(p)

        def run_units(todo, lines, iteration):
            """One unit per task in `todo` (iteration 0: evaluation), all at once; their journal lines."""
            evaluation = iteration == 0
            futures = [client.submit(_run_unit, t, make_environment, strategy, memory, lines[t.id], evaluation,
                                     iteration, rounds, iterations, trials, seed, executor, reflector, model, models,
                                     key="vireskill-%s-%s-%s-%d" % (run, strategy, t.id, iteration), pure=False)
                       for t in todo]
            added = _gather(client, futures)
            if on_unit is not None:
                for t in todo:
                    on_unit(strategy, t.id, iteration)
            return added

        # A previous call's finished iterations and evaluations.
        lines: Dict[str, List[str]] = {t.id: [] for t in tasks}
        for line in _read_lines(path):
            lines.get(_task_of(line), []).append(line)
        evaluated: Dict[str, List[str]] = {t.id: [] for t in tasks}
        for line in _read_lines(eval_path):
            evaluated.get(_task_of(line), []).append(line)
        for it in range(1, total + 1):
            todo = [t for t in tasks if len(lines[t.id]) < it]
            if not todo:
                continue
            for t, added in zip(todo, run_units(todo, lines, it)):
                lines[t.id].extend(added)
            # Journaled after each barrier: a later call continues from here.
            _write_lines(path, [line for t in tasks for line in lines[t.id]])
            if progress:
                print("%s %s: iteration %d/%d of %d tasks done" % (title, strategy, it, total, len(tasks)),
                      flush=True)
        todo = [t for t in tasks if len(evaluated[t.id]) < total]
        for t, added in zip(todo, run_units(todo, lines, 0) if todo else []):
            evaluated[t.id] = added
        _write_lines(eval_path, [line for t in tasks for line in evaluated[t.id]])
        if progress:
            print("%s %s: evaluation of %d tasks done" % (title, strategy, len(tasks)), flush=True)
    # Everything is journaled: the single-process study only reads it and writes the report.
    return vireskill.train(tasks, make_environment, out=out, strategies=strategies, rounds=rounds,
                           iterations=iterations, trials=trials, jobs=jobs, seed=seed, wait=wait, model=model,
                           models=models, executor=executor, title=title, reflector=reflector, store=store)


def _evaluate_unit(task, make_environment, store, snapshots, trials, seed, executor):
    with tempfile.TemporaryDirectory(prefix="vireskill-unit-") as scratch:
        journal = os.path.join(scratch, "eval.jsonl")
        vireskill.evaluate([task], make_environment, store=store, snapshots=snapshots, trials=trials, seed=seed,
                           journal=journal, executor=executor)
        return _read_lines(journal)


def evaluate(
    tasks: Iterable[vireskill.Task],
    make_environment: Callable[[], Any],
    *,
    client: Any,
    store: str,
    snapshots: int,
    trials: int = 5,
    seed: int = 0,
    executor: Optional[str] = None,
) -> vireskill.EvaluationResult:
    """:func:`vireskill.evaluate` with one unit per task on the cluster; the same result (the units'
    journals are replayed on the client)."""
    tasks = list(tasks)
    futures = [client.submit(_evaluate_unit, t, make_environment, store, snapshots, trials, seed, executor,
                             pure=False) for t in tasks]
    lines = [line for part in _gather(client, futures) for line in part]
    with tempfile.TemporaryDirectory(prefix="vireskill-evaluate-") as scratch:
        journal = os.path.join(scratch, "eval.jsonl")
        _write_lines(journal, lines)
        return vireskill.evaluate(tasks, make_environment, store=store, snapshots=snapshots, trials=trials,
                                  seed=seed, journal=journal, executor=executor)
