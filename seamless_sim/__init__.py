"""seamless-sim: MuJoCo digital twin of the Seamless social robot."""

from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

__version__ = "0.1.0"

__all__ = ["InvalidInputError", "NotFoundError", "SeamlessError", "__version__"]
