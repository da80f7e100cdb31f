"""seamless-sim: MuJoCo digital twin of the Seamless social robot."""

from seamless_sim import gl as _gl

_gl.select_backend()  # before anything imports mujoco: MuJoCo reads MUJOCO_GL once, on import

from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError  # noqa: E402

__version__ = "0.1.0"

__all__ = ["InvalidInputError", "NotFoundError", "SeamlessError", "__version__"]
