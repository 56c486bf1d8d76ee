#!/usr/bin/env python3
"""Two `vireskill train` processes on different tasks, one PostgreSQL memory.

  cli_postgres.py VIRESKILL_BINARY POSTGRES_SERVER_SCRIPT WORK_DIR

On a server of its own (postgres_server.sh):
1. two trainers started at once with the same --store, on different tasks,
   both finish and the memory holds both task sets;
2. two more trainers on new tasks, whose first tries fail: their replans get
   examples retrieved from the first trainers' skills (transfer across
   processes; the tasks are ones the offline planner does not solve at once);
3. `skills copy` to a SQLite file and back gives the same records;
4. the server restarted in the middle of a run: the trainer reconnects and
   finishes (or, if it gives up, a rerun resumes from its journal), and the
   memory holds every iteration once.
"""
import json
import os
import shutil
import subprocess
import sys
import time

vireskill, server_script, work = sys.argv[1], sys.argv[2], sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
server_dir = "/tmp/vireskill-cli-pg-%d" % os.getpid()


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def server(cmd):
    subprocess.run([server_script, cmd, server_dir], check=True, stdout=subprocess.DEVNULL)


def train(out, tasks, store, iterations=2, background=False):
    args = [vireskill, "train", "--offline", "--store", store, "--out", os.path.join(work, out), "--tasks",
            ",".join(tasks), "--rounds", "1", "--iterations", str(iterations), "--trials", "1", "--image", "64"]
    log = open(os.path.join(work, out + ".log"), "w")
    p = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
    if background:
        return p
    if p.wait() != 0:
        fail("%s failed:\n%s" % (out, open(log.name).read()))
    return p


def journal(out):
    with open(os.path.join(work, out, "vireskill.journal.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def skills(store):
    r = subprocess.run([vireskill, "skills", "--store", store, "list"], capture_output=True, text=True)
    if r.returncode != 0:
        fail("skills list: " + r.stderr)
    return r.stdout


server("start")
try:
    url = "postgresql:///vireskill_test?host=%s/socket&user=vireskill" % server_dir
    store = url + "&schema=fleet"

    # 1. Two trainers at once, different tasks, one memory.
    a = train("a", ["object/red_block_in_basket"], store, background=True)
    b = train("b", ["object/green_can_in_basket"], store, background=True)
    for name, p in (("a", a), ("b", b)):
        if p.wait() != 0:
            fail("trainer %s failed:\n%s" % (name, open(os.path.join(work, name + ".log")).read()))
    listing = skills(store)
    for task in ("object/red_block_in_basket", "object/green_can_in_basket"):
        if task not in listing:
            fail("the shared memory lacks %s:\n%s" % (task, listing))

    # 2. New tasks in two more processes: their plans get examples retrieved
    # from the skills the first two trainers stored (as of the previous
    # iteration, Algorithm 1's P_{i-1}: from iteration 2 on). Retrieval comes
    # with planning, so these are tasks whose first plans fail for a while
    # (a drawer and a lid; a task solved at its first attempt never replans).
    c = train("c", ["long/open_drawer_put_bowl_inside"], store, iterations=4, background=True)
    d = train("d", ["rlbench/take_lid_off_saucepan"], store, iterations=4, background=True)
    for name, p in (("c", c), ("d", d)):
        if p.wait() != 0:
            fail("trainer %s failed:\n%s" % (name, open(os.path.join(work, name + ".log")).read()))
        records = [r["record"] for r in journal(name)]
        if max(r["examples"] for r in records) < 1:
            fail("trainer %s never got an example from the shared memory: %s" %
                 (name, [(r["iteration"], r["action"], r["examples"]) for r in records]))

    # 3. skills copy, out to SQLite and back into another schema.
    laptop = os.path.join(work, "laptop.db")
    for src, dst in ((store, laptop), (laptop, url + "&schema=copied")):
        r = subprocess.run([vireskill, "skills", "copy", src, dst], capture_output=True, text=True)
        if r.returncode != 0:
            fail("skills copy %s %s: %s" % (src, dst, r.stderr))
    copied, original = skills(url + "&schema=copied"), skills(store)
    if copied != original:
        fail("the copy differs:\n%s\nvs\n%s" % (copied, original))

    # 4. The server restarted under a running trainer.
    restart_store = url + "&schema=restart"
    p = train("r", ["goal/bowl_on_plate"], restart_store, iterations=8, background=True)
    journal_file = os.path.join(work, "r", "vireskill.journal.jsonl")
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None:
        if os.path.exists(journal_file) and open(journal_file).read().count("\n") >= 1:
            break
        time.sleep(0.05)
    if p.poll() is not None:
        fail("the trainer finished before the server restart: the restart was not exercised")
    server("restart")
    rc = p.wait()
    if rc != 0:  # gave up on the server: a rerun resumes from the journal
        train("r", ["goal/bowl_on_plate"], restart_store, iterations=8)
    iterations_done = [json.loads(line)["record"]["iteration"] for line in open(journal_file) if line.strip()]
    if iterations_done != list(range(1, 9)):
        fail("after the restart the journal holds iterations %s, not 1..8 once each" % iterations_done)
    hist = subprocess.run([vireskill, "skills", "--store", restart_store, "list"], capture_output=True, text=True).stdout
    if "goal/bowl_on_plate" not in hist:
        fail("no skill after the restart:\n" + hist)
    print("ok: two trainers shared one memory, transferred skills, copied it, and survived a server restart")
finally:
    server("stop")
