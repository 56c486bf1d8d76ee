"""Fakes for tests: a scripted model, a box world and an in-memory store (no model, no simulator)."""
from ._core.testing import FakeEnvironment, InMemorySkillStore, ScriptedModel  # noqa: F401

__all__ = ["FakeEnvironment", "InMemorySkillStore", "ScriptedModel"]
