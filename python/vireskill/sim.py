"""The MuJoCo tabletop world and its task suite (``available`` is False in a build without MuJoCo)."""
from ._core.sim import *  # noqa: F401,F403
from typing import List, Optional

from ._core import Task
from ._core.sim import available, task_suite  # noqa: F401


def tasks(directory: Optional[str] = None, libero: Optional[str] = None) -> List[Task]:
    """The task suite (vireskill.Task): the built-in 18 tasks, or every task file under `directory`,
    and/or LIBERO's BDDL files under `libero` (groups: their directories' names)."""
    return task_suite(directory, libero)
