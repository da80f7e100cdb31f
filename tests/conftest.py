"""Suite-wide settings, applied before any test module imports torch or mujoco.

* One intra-op thread for torch: on a 2-core machine pytest, MuJoCo and torch compete for cores, and torch with 2
  threads then runs several times slower than with 1 (measured while writing the face tests).
* The headless GL backend (EGL, else OSMesa): MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and
  some test modules import ``mujoco`` before ``seamless_sim`` (which would choose it).
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

from seamless_sim import gl  # noqa: E402

gl.select_backend()
