"""The PostgreSQL skill memory from Python, against ctest's test server
(VIRESKILL_TEST_POSTGRES): a store shared by two trainers, locators, moving a
memory to SQLite and back."""
import os

import pytest

import vireskill
from worlds import TASK, TableWorld

URL = os.environ.get("VIRESKILL_TEST_POSTGRES", "")


def schema_url(name):
    assert URL, "VIRESKILL_TEST_POSTGRES is not set: run through ctest, whose fixture starts a PostgreSQL server"
    return URL + "&schema=py_%s_%d" % (name, os.getpid())


def test_a_store_by_url_and_by_class(tmp_path):
    url = schema_url("basic")
    store = vireskill.open_store(url)
    assert isinstance(store, vireskill.PostgresSkillStore) and store.schema.startswith("py_basic")
    assert store.changes_since(0) == (0, [])
    store.put(vireskill.Skill("t/drawer", vireskill.Plan(["grasp the handle"]), "open the top drawer"), 1)
    assert store.changes_since(0) == (1, ["t/drawer"])
    same = vireskill.PostgresSkillStore(URL, schema=store.schema, create_if_missing=False)
    assert same.get("t/drawer").task_description == "open the top drawer"
    assert "password" not in same.location and same.schema_version == 1
    hits = vireskill.Retriever(same, vireskill.LexicalEmbedder()).retrieve("open the bottom drawer", k=1)
    assert [h.skill.task_id for h in hits] == ["t/drawer"]
    # JSON lines move the memory to a SQLite file and back.
    assert store.export_jsonl(str(tmp_path / "m.jsonl")).records == 1
    laptop = vireskill.SqliteSkillStore(str(tmp_path / "laptop.db"))
    assert laptop.import_jsonl(str(tmp_path / "m.jsonl")).records == 1
    assert laptop.get("t/drawer") == store.get("t/drawer")
    with pytest.raises(vireskill.NotFoundError):
        vireskill.PostgresSkillStore(URL, schema="py_never_made_%d" % os.getpid(), create_if_missing=False)
    with pytest.raises(vireskill.InvalidArgumentError):
        vireskill.open_store(URL + "&schema=not-an-identifier")


def test_two_trainers_share_one_memory(tmp_path):
    url = schema_url("train")
    other = vireskill.Task("py/block_on_plate_2", TASK.description, group="object")
    for out, task in (("a", TASK), ("b", other)):
        report = vireskill.train([task], TableWorld, out=str(tmp_path / out), store=url, rounds=1, iterations=2,
                                 trials=1)
        assert report.runs[0].records[-1].success
    store = vireskill.open_store(url, read_only=True)
    assert sorted(store.tasks()) == ["py/block_on_plate", "py/block_on_plate_2"]
    result = vireskill.evaluate([TASK, other], TableWorld, store=url, snapshots=2, trials=1)
    assert result.complete and result.learning_curve()[-1] == 1.0
    with pytest.raises(vireskill.InvalidArgumentError, match="one memory"):
        vireskill.train([TASK], TableWorld, out=str(tmp_path / "c"), store=url, strategies=["vireskill", "retry"])
