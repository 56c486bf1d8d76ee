"""What a researcher meets first in a notebook (issue 33): the version, help(),
the library's log in Python's logging, and train()'s own argument names in
every error, before anything runs."""
import logging
import pydoc
import threading

import pytest

import vireskill
from worlds import TASK, TableWorld


def test_version_and_help_list_the_api():
    assert vireskill.__version__ == vireskill._core.__version__
    assert vireskill.__version__.count(".") == 2
    text = pydoc.render_doc(vireskill, renderer=pydoc.plaintext)
    for name in ("class Planner", "class SkillStore", "class Frame",
                 "train(", "evaluate(", "set_log_level("):
        assert name in text, name
    assert {"Planner", "Reflector", "SkillStore", "train", "Error", "sim"} <= set(vireskill.__all__)


def test_the_librarys_log_reaches_pythons_logging_from_any_thread(caplog):
    caplog.set_level(logging.WARNING, logger="vireskill")
    vireskill._core._log(2, "executor", "a warning from C++")
    worker = threading.Thread(target=vireskill._core._log, args=(3, "memory.sqlite", "an error on another thread"))
    worker.start()
    worker.join()
    got = [(r.name, r.levelno, r.getMessage()) for r in caplog.records]
    assert ("vireskill.executor", logging.WARNING, "a warning from C++") in got
    assert ("vireskill.memory.sqlite", logging.ERROR, "an error on another thread") in got


def test_set_log_level_reaches_the_library(caplog):
    before = vireskill._core._log_level()
    try:
        caplog.set_level(logging.DEBUG, logger="vireskill")
        vireskill.set_log_level("INFO")
        assert vireskill._core._log_level() == 1
        vireskill._core._log(0, "x", "debug: not produced")
        vireskill._core._log(1, "x", "info: produced")
        messages = [r.getMessage() for r in caplog.records]
        assert "info: produced" in messages and "debug: not produced" not in messages
        with pytest.raises(ValueError, match="unknown level"):
            vireskill.set_log_level("LOUD")
    finally:
        vireskill._core._set_log_level(before)


@pytest.mark.parametrize("argument, value, error, words", [
    ("rounds", 0, ValueError, r"train\(rounds=...\) must lie in 1..100, got 0"),
    ("iterations", "2", TypeError, r"train\(iterations=...\) must be an int, not str"),
    ("trials", 0, ValueError, r"train\(trials=...\) must lie in 1..1000"),
    ("jobs", True, TypeError, r"train\(jobs=...\) must be an int, not bool"),
    ("seed", -1, ValueError, r"train\(seed=...\) must lie in 0.."),
    ("strategies", "vireskill", TypeError, r"train\(strategies=...\) must be a list of names, e.g. \['vireskill'\]"),
    ("strategies", [], ValueError, r"train\(strategies=...\) is empty"),
    ("executor", "big", ValueError, r"train\(executor=...\) must be one of 'default', 'mujoco', 'mujoco-panda', 'mujoco-floating'"),
    ("out", "", ValueError, r"train\(out=...\) must name an output directory"),
    ("fresh", 1, TypeError, r"train\(fresh=...\) must be True or False"),
    ("on_iteration", 5, TypeError, r"train\(on_iteration=...\) must be callable"),
    ("model", "gpt", TypeError, r"train\(model=...\) must be a vireskill.LanguageModel"),
])
def test_train_names_its_own_bad_arguments_before_anything_runs(tmp_path, argument, value, error, words):
    made = []

    def world():
        made.append(1)
        return TableWorld()

    kwargs = dict(out=str(tmp_path / "run"), strategies=["retry"], rounds=1, iterations=1, trials=1)
    kwargs[argument] = value
    with pytest.raises(error, match=words):
        vireskill.train([TASK], world, **kwargs)
    assert made == []  # refused before the first world was made
    assert not (tmp_path / "run").exists()


def test_train_and_evaluate_name_bad_tasks_and_worlds(tmp_path):
    with pytest.raises(ValueError, match=r"train\(tasks=...\) is empty"):
        vireskill.train([], TableWorld, out=str(tmp_path))
    with pytest.raises(TypeError, match=r"not one Task \(wrap it: \[task\]\)"):
        vireskill.train(TASK, TableWorld, out=str(tmp_path))
    with pytest.raises(TypeError, match=r"train\(tasks=...\)\[1\] must be a vireskill.Task, not str"):
        vireskill.train([TASK, "py/x"], TableWorld, out=str(tmp_path))
    with pytest.raises(TypeError, match=r"pass the class or a function \(lambda: TableWorld\(...\)\), not an instance"):
        vireskill.train([TASK], TableWorld(), out=str(tmp_path))
    with pytest.raises(ValueError, match=r"evaluate\(snapshots=...\) must lie in 1..10000"):
        vireskill.evaluate([TASK], TableWorld, store=str(tmp_path / "x.db"), snapshots=0)
