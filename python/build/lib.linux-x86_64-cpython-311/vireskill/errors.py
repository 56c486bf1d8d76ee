"""The exceptions vireskill raises.

Every failure of the library is a :class:`vireskill.Error` carrying the
stable ``code`` name of the C++ ``ErrorCode`` (``"no_path"``) and its
``message``. Codes are grouped in families, one class each, so callers can
catch what they can act on::

    try:
        vireskill.train(...)
    except vireskill.ModelError as e:      # endpoint down, rate limited, bad reply, budget
        ...

A Python exception raised inside your own Environment, LanguageModel,
Embedder, Planner, Reflector or SkillStore reaches the C++ caller as a
``user`` error and comes back out of the library call as itself.
"""

from __future__ import annotations


class Error(Exception):
    """A vireskill failure: ``code`` (e.g. ``"parse_error"``) and ``message``."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message

    def __reduce__(self):  # picklable, e.g. across Dask workers
        return (type(self), (self.code, self.message))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.code!r}, {self.message!r})"


class InvalidArgumentError(Error, ValueError):
    """invalid_argument, out_of_range: a value that can never work."""


class NotFoundError(Error, LookupError):
    """not_found, already_exists."""


class UnsupportedError(Error):
    """unsupported: not available in this build or implementation."""


class DataError(Error):
    """parse_error, version_mismatch, corrupt_data: input that cannot be read as it is."""


class IOError(Error, OSError):  # noqa: A001 - the family's name
    """io_error."""


class CancelledError(Error):
    """cancelled, deadline_exceeded."""


class PlanningError(Error):
    """code_error, no_path, out_of_workspace, envelope_violation, unsupported_instruction, cache_miss."""


class ModelError(Error):
    """model_unavailable, rate_limited, bad_response, budget_exceeded."""


class EnvironmentError(Error):  # noqa: A001 - the family's name
    """environment_error: the host's world reported a failure."""


class UserError(Error):
    """user: a host callback failed (not raised for Python callbacks: their own exception is)."""


class BusyError(Error):
    """busy: the output directory is held by another run."""


class InternalError(Error):
    """internal: a bug in vireskill; please report it."""


_FAMILY = {
    "invalid_argument": InvalidArgumentError,
    "out_of_range": InvalidArgumentError,
    "not_found": NotFoundError,
    "already_exists": NotFoundError,
    "unsupported": UnsupportedError,
    "parse_error": DataError,
    "version_mismatch": DataError,
    "corrupt_data": DataError,
    "io_error": IOError,
    "cancelled": CancelledError,
    "deadline_exceeded": CancelledError,
    "code_error": PlanningError,
    "no_path": PlanningError,
    "out_of_workspace": PlanningError,
    "envelope_violation": PlanningError,
    "unsupported_instruction": PlanningError,
    "cache_miss": PlanningError,
    "model_unavailable": ModelError,
    "rate_limited": ModelError,
    "bad_response": ModelError,
    "budget_exceeded": ModelError,
    "environment_error": EnvironmentError,
    "user": UserError,
    "internal": InternalError,
    "busy": BusyError,
}


def _from_code(code: str, message: str) -> Error:
    """The exception for a C++ error (called by the extension)."""
    return _FAMILY.get(code, Error)(code, message)


__all__ = ["Error", "InvalidArgumentError", "NotFoundError", "UnsupportedError", "DataError", "IOError",
           "CancelledError", "PlanningError", "ModelError", "EnvironmentError", "UserError", "BusyError",
           "InternalError"]
