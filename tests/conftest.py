"""Suite-wide settings: one intra-op thread for torch (set before torch is imported).

On a 2-core machine pytest, MuJoCo and torch compete for cores; torch with 2 threads then runs several times
slower than with 1 (measured while writing the face tests), so the suite pins 1 thread unless told otherwise.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
