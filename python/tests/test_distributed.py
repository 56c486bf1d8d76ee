"""vireskill.distributed on a Dask cluster on this machine, against ctest's
PostgreSQL server (VIRESKILL_TEST_POSTGRES): the same records, memory and
report as one process; a worker killed mid-unit; a unit run twice; the
scheduler gone, then the study continued."""
import json
import os
import signal
import socket
import subprocess
import sys

import pytest

import vireskill
import vireskill.distributed
from worlds import DieOnce, mujoco_world

import distributed  # noqa: F401 - python3-distributed (scripts/setup): missing is a failure, not a skip

URL = os.environ.get("VIRESKILL_TEST_POSTGRES", "")
TASK_IDS = ["object/red_block_in_basket", "object/green_can_in_basket", "spatial/bowl_in_front_of_plate_on_plate",
            "rlbench/take_lid_off_saucepan"]  # the lid fails its first attempts: the study replans
SETTINGS = dict(rounds=1, iterations=3, trials=2, seed=7, executor="mujoco")


def store_url(name):
    assert URL, "VIRESKILL_TEST_POSTGRES is not set: run through ctest, whose fixture starts a PostgreSQL server"
    return URL + "&schema=dask_%s_%d" % (name, os.getpid())


def tasks():
    by_id = {t.id: t for t in vireskill.sim.tasks()}
    return [by_id[i] for i in TASK_IDS]


def records(report):
    """Every field of every record but the timings."""
    out = []
    for run in report.runs:
        for r in run.records:
            out.append((run.strategy, r.task, r.round, r.iteration, r.k, r.seed, r.success, r.from_memory, r.skill_hash,
                        r.stored_version, r.action, r.examples, r.planner_calls,
                        r.diagnosis.to_json() if r.diagnosis else None, repr(r.error)))
    return out


def memory(url):
    store = vireskill.open_store(url, read_only=True)
    return {t: [(v.version, v.iterations, v.content_hash, v.trials, v.successes) for v in store.history(t)]
            for t in store.tasks()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The single-process run every distributed one must equal."""
    url = store_url("single")
    out = str(tmp_path_factory.mktemp("single"))
    report = vireskill.train(tasks(), mujoco_world, out=out, store=url, **SETTINGS)
    return report, memory(url)


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c:
        with Client(c) as client:
            yield client


def test_two_workers_give_the_single_process_results(reference, cluster, tmp_path):
    url = store_url("two_workers")
    units = []
    report = vireskill.distributed.train(tasks(), mujoco_world, client=cluster, store=url, out=str(tmp_path),
                                         on_unit=lambda s, t, i: units.append((s, t, i)), **SETTINGS)
    ref_report, ref_memory = reference
    assert records(report) == records(ref_report)
    assert any(r.action == "replanned" for run in report.runs for r in run.records)  # not a trivial study
    assert report.table() == ref_report.table()
    assert memory(url) == ref_memory
    assert len(units) == len(TASK_IDS) * 3 + len(TASK_IDS)  # a unit per task and iteration, then evaluation
    assert (tmp_path / "report.html").exists()
    # The cluster's workers did the work: the closing single-process pass planned nothing.
    assert report.runs[0].evaluation_planner_calls == 0


def test_a_killed_worker_changes_nothing(reference, cluster, tmp_path):
    url = store_url("killed")
    marker = str(tmp_path / "killed-once")
    report = vireskill.distributed.train(tasks(), DieOnce(marker), client=cluster, store=url,
                                         out=str(tmp_path / "out"), **SETTINGS)
    assert os.path.exists(marker)  # a worker did die in a unit
    ref_report, ref_memory = reference
    assert records(report) == records(ref_report)
    assert memory(url) == ref_memory  # no duplicate version, every trial once


def test_a_unit_run_twice_adds_nothing(reference):
    """A unit retried after its put (its worker died before answering): the same line, the same memory."""
    url = store_url("twice")
    # The first iteration of the reference run that stored a skill: the unit to run twice.
    stored = next(r for run in reference[0].runs for r in run.records if r.action == "stored")
    task = next(t for t in tasks() if t.id == stored.task)

    def unit(lines, iteration):
        return vireskill.distributed._run_unit(task, mujoco_world, "vireskill", url, lines, False, iteration,
                                               SETTINGS["rounds"], SETTINGS["iterations"], SETTINGS["trials"],
                                               SETTINGS["seed"], "mujoco", "perception", None, None)

    def without_timing(lines):
        docs = [json.loads(line) for line in lines]
        for d in docs:
            d["record"].pop("seconds")
        return docs

    lines = []
    for iteration in range(1, stored.iteration):
        lines += unit(lines, iteration)
    first = unit(lines, stored.iteration)
    before = memory(url)
    assert before, "the unit stored no skill: the retry after a put was not exercised"
    assert without_timing(unit(lines, stored.iteration)) == without_timing(first)
    assert memory(url) == before


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_scheduler_gone_then_continued(reference, tmp_path):
    from distributed import Client, LocalCluster

    url = store_url("gone")
    port = free_port()
    env = dict(os.environ)
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard", "--dashboard-address", "127.0.0.1:0"], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "tcp://127.0.0.1:%d" % port,
                               "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1",
                               "--dashboard-address", "127.0.0.1:0"], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    out = str(tmp_path / "out")
    try:
        client = Client("tcp://127.0.0.1:%d" % port, timeout=60)
        client.wait_for_workers(1, timeout=60)

        def kill_after_first(strategy, task, iteration):
            if scheduler.poll() is None:
                scheduler.send_signal(signal.SIGKILL)
                scheduler.wait()

        with pytest.raises(vireskill.IOError, match="call train again"):
            vireskill.distributed.train(tasks(), mujoco_world, client=client, store=url, out=out,
                                        on_unit=kill_after_first, **SETTINGS)
        client.close(timeout=5)
    finally:
        for p in (worker, scheduler):
            if p.poll() is None:
                p.kill()
            p.wait()
    stored = memory(url)  # readable, and what the finished units stored
    # A new cluster continues the study from the journals and the store.
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c:
        with Client(c) as client:
            report = vireskill.distributed.train(tasks(), mujoco_world, client=client, store=url, out=out,
                                                 **SETTINGS)
    ref_report, ref_memory = reference
    assert records(report) == records(ref_report)
    assert memory(url) == ref_memory
    for task, versions in stored.items():  # nothing stored before the loss went missing
        ref_versions = ref_memory[task][:len(versions)]
        assert [(v[0], v[2]) for v in versions] == [(v[0], v[2]) for v in ref_versions]
        # A version stored before the loss may be stored again at later
        # iterations (identical content): its iterations then were the first of them.
        for v, r in zip(versions, ref_versions):
            assert v[1] == r[1][:len(v[1])]


def test_evaluate_on_the_cluster_equals_one_process(reference, cluster):
    url = store_url("single")  # the reference's memory: evaluating it again counts no trial twice (keyed)
    before = memory(url)
    kwargs = dict(store=url, snapshots=3, trials=2, seed=7, executor="mujoco")
    spread = vireskill.distributed.evaluate(tasks(), mujoco_world, client=cluster, **kwargs)
    local = vireskill.evaluate(tasks(), mujoco_world, **kwargs)

    def scores(result):
        return [(s.task, s.snapshot, s.has_skill, s.successes, s.trials) for s in result.scores]

    assert spread.complete and scores(spread) == scores(local)
    assert spread.learning_curve() == local.learning_curve() == reference[0].runs[0].evaluation.learning_curve()
    assert memory(url) == before
