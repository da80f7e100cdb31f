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


import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

_REPO = Path(__file__).resolve().parents[1]


def _run_script(name: str, *argv: str, timeout: float = 1800) -> subprocess.CompletedProcess:
    """Run ``experiments/<name>.py`` with ``argv`` in a fresh interpreter (tests never import a script)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_REPO), env.get("PYTHONPATH", "")) if p)
    return subprocess.run(
        [sys.executable, str(_REPO / "experiments" / f"{name}.py"), *map(str, argv)],
        capture_output=True, text=True, env=env, cwd=_REPO, timeout=timeout, check=False,
    )  # fmt: skip


@pytest.fixture(scope="session")
def run_script():
    """``run_script(name, *argv) -> CompletedProcess`` (``returncode``, ``stdout``, ``stderr``)."""
    return _run_script


@pytest.fixture(scope="session")
def run_serial_and_ray():
    """``run_serial_and_ray(name, out, *argv, per_mode=..., ok=(0,)) -> {"serial": dir, "ray": dir}``.

    Runs ``experiments/<name>.py`` once with ``--mode serial`` and once with ``--mode ray --workers 2`` (the
    script starts a 2-CPU cluster), each with ``--out out/<mode>`` and the extra ``per_mode(mode)`` arguments,
    and checks each exit code is in ``ok``.
    """

    def run(name: str, out: Path, *argv: str, per_mode=lambda mode: [], ok=(0,)) -> dict[str, Path]:
        dirs = {}
        for mode in ("serial", "ray"):
            workers = ["--workers", "2"] if mode == "ray" else []
            res = _run_script(name, *argv, "--mode", mode, *workers, "--out", out / mode, *per_mode(mode))
            assert res.returncode in ok, res.stderr
            dirs[mode] = out / mode
        return dirs

    return run
