#!/usr/bin/python3
"""Wall time of one study in one process and on a Dask LocalCluster of 1 and 2 workers.

  PYTHONPATH=build/default/python:python/tests /usr/bin/python3 tests/bench/distributed_scaling.py [TASKS] [ITERATIONS]

Starts a private PostgreSQL server (tests/support/postgres_server.sh), trains
the first TASKS MuJoCo tasks (default 6) for 1 round x ITERATIONS (default 4)
with 2 evaluation trials, strategy vireskill, each run into a schema of its
own, checks the three runs give the same records, and prints a table."""
import os
import subprocess
import sys
import tempfile
import time

import vireskill
import vireskill.distributed
from distributed import Client, LocalCluster
from worlds import mujoco_world

here = os.path.dirname(os.path.abspath(__file__))
server_script = os.path.join(here, "..", "support", "postgres_server.sh")
n_tasks = int(sys.argv[1]) if len(sys.argv) > 1 else 6
iterations = int(sys.argv[2]) if len(sys.argv) > 2 else 4
settings = dict(rounds=1, iterations=iterations, trials=2, seed=3, executor="mujoco")


def records(report):
    return [(r.task, r.iteration, r.success, r.skill_hash, r.action) for run in report.runs for r in run.records]


def main():
    # Dask's worker processes are spawned and import this file again: only the
    # parent may run the study (hence main() and the guard below).
    server = "/tmp/vireskill-scaling-pg-%d" % os.getpid()
    subprocess.run([server_script, "start", server], check=True, stdout=subprocess.DEVNULL)
    try:
        url = "postgresql:///vireskill_test?host=%s/socket&user=vireskill" % server
        tasks = vireskill.sim.tasks()[:n_tasks]
        rows = []
        with tempfile.TemporaryDirectory() as scratch:
            t0 = time.perf_counter()
            single = vireskill.train(tasks, mujoco_world, out=os.path.join(scratch, "single"), store=url + "&schema=single",
                                     **settings)
            rows.append(("one process, vireskill.train", time.perf_counter() - t0))
            for workers in (1, 2):
                with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as c:
                    with Client(c) as client:
                        t0 = time.perf_counter()
                        report = vireskill.distributed.train(tasks, mujoco_world, client=client,
                                                             store=url + "&schema=w%d" % workers,
                                                             out=os.path.join(scratch, "w%d" % workers), **settings)
                        rows.append(("%d worker%s" % (workers, "" if workers == 1 else "s"), time.perf_counter() - t0))
                assert records(report) == records(single), "the distributed run differs from the single-process one"
        print("# %d MuJoCo tasks x 1 round x %d iterations, 2 trials; %d cores; load %s" %
              (n_tasks, iterations, os.cpu_count(), open("/proc/loadavg").read().split()[:3]))
        print("| workers | wall time | speed-up over 1 worker |")
        print("|---|---|---|")
        for name, seconds in rows:
            print("| %s | %.1f s | %s |" % (name, seconds, "—" if name.startswith("one") else "%.2f×" % (rows[1][1] / seconds)))
        print("records identical in all three runs")
    finally:
        subprocess.run([server_script, "stop", server], check=False, stdout=subprocess.DEVNULL)


if __name__ == "__main__":
    main()
