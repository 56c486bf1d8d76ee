"""The MuJoCo tabletop world and its task suite (``available`` is False in a build without MuJoCo)."""
from ._core.sim import *  # noqa: F401,F403
from ._core.sim import available  # noqa: F401
