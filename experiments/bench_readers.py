"""Skeleton readers on large and hostile files: time and peak memory, the old Kinect CSV reader as reference.

Every case runs in a fresh Python process (one thread), which reports its wall time and its peak resident
memory above the resident memory it had just before the call (``VmHWM`` minus ``VmRSS``). Cases:

* ``kinect_csv_old`` / ``kinect_csv_new``: a ``--size-mb`` Kinect V2 body data CSV (KinectReader layout,
  seeded random joints) through the Kinect CSV reader of git revision ``--old-ref`` (the line-by-line parser)
  and through the current one; ratios old / new.
* ``kinect_csv_read_skeleton``: the same file through ``read_skeleton`` (the reader plus the validated
  ``SkeletonSequence``).
* ``ntu_old`` / ``ntu_new``: a ``--size-mb`` NTU RGB+D file (one body) through the NTU reader of ``--old-ref``
  (the whole file as a list of lines) and the current one (blocks of lines).
* ``k4abt_json`` / ``mediapipe_json`` / ``mediapipe_csv``: ``--size-mb`` files of those formats through
  ``read_skeleton``.
* ``ntu_claims_1e9_frames``: a 3 KB NTU file whose header claims 10^9 frames.
* ``fifo``: ``read_skeleton`` on a named pipe nobody writes to.

Usage::

    .venv/bin/python experiments/bench_readers.py --out experiments/results/readers
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_OUT = HERE / "results" / "readers"
# The last revision with the line-by-line Kinect CSV reader.
DEFAULT_OLD_REF = "b1e145c"

_CHILD = r"""
import json, os, sys, time
sys.path.insert(0, {root!r})
def status_kib(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0
{setup}
base = status_kib("VmRSS")
t0 = time.perf_counter()
err = None
try:
    out = CALL()
except Exception as exc:
    err = f"{{type(exc).__name__}}: {{exc}}"
    out = None
wall = time.perf_counter() - t0
peak = status_kib("VmHWM")  # this address space's peak (ru_maxrss would include the parent's at fork)
print(json.dumps({{"wall_s": wall, "peak_above_start_mib": (peak - base) / 1024, "start_rss_mib": base / 1024,
                  "result": RESULT(out) if out is not None else None, "error": err}}))
"""


def run_case(setup: str, timeout: float) -> dict[str, Any]:
    """Run one case in a fresh one-thread interpreter; returns its report."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    code = _CHILD.format(root=str(ROOT), setup=setup)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, env=env
    )
    if proc.returncode != 0:
        return {"error": f"exit {proc.returncode}: {proc.stderr.strip().splitlines()[-1:]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def git_show(ref: str, path: str) -> str:
    """A file as it was at git revision ``ref``."""
    return subprocess.run(
        ["git", "show", f"{ref}:{path}"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout


def write_ntu(path: Path, size_mb: float, seed: int) -> int:
    """An NTU RGB+D .skeleton file of about ``size_mb`` MB, one body; returns the frame count."""
    import numpy as np

    rng = np.random.default_rng(seed)
    target = int(size_mb * 1e6)
    n = 0
    written = 0
    rest = "277.419 191.8218 1036.233 519.1677 -0.2285648 0.0199474 0.9705397 -0.07139592 2"
    body = path.with_suffix(".frames")
    with body.open("w", encoding="ascii", newline="") as fh:  # frames first, streamed: the count goes on top
        while written < target:
            xyz = rng.normal(0.0, 0.5, (25, 3)) + [0.0, 0.0, 2.5]
            lines = ["1", "72057594037931101 0 1 1 1 1 0 0.02764709 0.05745083 2", "25"]
            lines += [f"{x:.7g} {y:.7g} {z:.7g} {rest}" for x, y, z in xyz]
            text = "\r\n".join(lines) + "\r\n"
            fh.write(text)
            written += len(text)
            n += 1
    with path.open("wb") as out, body.open("rb") as src:
        out.write(f"{n}\r\n".encode())
        shutil.copyfileobj(src, out)
    body.unlink()
    return n


def write_kinect_csv(path: Path, size_mb: float, seed: int) -> int:
    """A KinectReader-style file of about ``size_mb`` MB; returns the frame count."""
    import numpy as np

    rng = np.random.default_rng(seed)
    target = int(size_mb * 1e6)
    n = 0
    tick = 89810293609
    with path.open("w", encoding="ascii", newline="") as fh:
        written = 0
        while written < target:
            block = rng.normal(0.0, 0.5, (2000, 25, 3)) + [0.0, 0.0, 2.5]
            states = rng.choice([0, 1, 2], (2000, 25), p=[0.02, 0.08, 0.9])
            lines = []
            for f in range(2000):
                tick += 333_333
                cells = [str(tick)]
                for j in range(25):
                    x, y, z = block[f, j]
                    cells += [f"{x:.6g}", f"{y:.6g}", f"{z:.6g}", str(states[f, j])]
                lines.append(",".join(cells) + ",\r\n")
            text = "".join(lines)
            fh.write(text)
            written += len(text)
            n += 2000
    return n


def write_k4abt(path: Path, size_mb: float, seed: int) -> int:
    import numpy as np

    rng = np.random.default_rng(seed)
    target = int(size_mb * 1e6)
    n = 0
    with path.open("w", encoding="utf-8") as fh:
        fh.write('{"bone_list": [], "frames": [\n')
        written = 0
        while written < target:
            pos = rng.normal(0, 400, (32, 3)) + [0, 0, 2500]
            frame = {
                "bodies": [
                    {
                        "body_id": 1,
                        "confidence_levels": rng.integers(1, 3, 32).tolist(),
                        "joint_orientations": [[1.0, 0.0, 0.0, 0.0]] * 32,
                        "joint_positions": pos.round(3).tolist(),
                    }
                ],
                "frame_id": n,
                "num_bodies": 1,
                "timestamp_usec": 1_000_000 + 33_333 * n,
            }
            text = ("" if n == 0 else ",\n") + json.dumps(frame, indent=4)
            fh.write(text)
            written += len(text)
            n += 1
        fh.write('\n], "k4abt_sdk_version": "1.1.2"}\n')
    return n


def write_mediapipe(json_path: Path, csv_path: Path, size_mb: float, seed: int) -> tuple[int, int]:
    import numpy as np

    rng = np.random.default_rng(seed)
    target = int(size_mb * 1e6)
    counts = []
    with json_path.open("w", encoding="utf-8") as fh:
        fh.write("[")
        n = written = 0
        while written < target:
            lm = rng.normal(0, 0.3, (33, 3))
            pose = [{"x": x, "y": y, "z": z, "visibility": 0.9, "presence": 0.95} for x, y, z in lm.tolist()]
            text = ("" if n == 0 else ",\n") + json.dumps(
                {"timestamp_ms": 33 * n, "pose_world_landmarks": [pose]}
            )
            fh.write(text)
            written += len(text)
            n += 1
        fh.write("]\n")
        counts.append(n)
    with csv_path.open("w", encoding="utf-8") as fh:
        fh.write(
            ",".join(
                ["timestamp_ms"] + [f"{a}_{i}" for i in range(33) for a in ("x", "y", "z", "visibility")]
            )
        )
        fh.write("\n")
        n = written = 0
        while written < target:
            lm = rng.normal(0, 0.3, (33, 3))
            text = ",".join([str(33 * n)] + [f"{v:.6f}" for p in lm for v in (*p, 0.9)]) + "\n"
            fh.write(text)
            written += len(text)
            n += 1
        counts.append(n)
    return counts[0], counts[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (readers.json)")
    ap.add_argument("--size-mb", type=float, default=100.0, help="size of the large files [MB] (default 100)")
    ap.add_argument(
        "--old-ref", default=DEFAULT_OLD_REF, help="git revision of the reference Kinect CSV reader"
    )
    ap.add_argument("--seed", type=int, default=0, help="random seed of the generated files")
    ap.add_argument("--timeout", type=float, default=600.0, help="per case [s]")
    ap.add_argument(
        "--work-dir", type=Path, default=None, help="where the large files go (default: a temp dir)"
    )
    args = ap.parse_args()

    from perception.io import prepare_output_dir, write_text

    out_dir = prepare_output_dir(args.out)
    old_src = git_show(args.old_ref, "perception/streams/kinect_csv.py")  # fmt: skip
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    cases: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(dir=args.work_dir) as tmp:
        work = Path(tmp)
        old_mod = work / "old_kinect_csv.py"
        old_mod.write_text(old_src, encoding="utf-8")
        csv_path = work / "big_kinect.csv"
        n_csv = write_kinect_csv(csv_path, args.size_mb, args.seed)
        size = {"kinect_csv": csv_path.stat().st_size}
        shape = "RESULT = lambda r: list(r.xyz.shape)"
        load_old = (
            "import importlib.util\n"
            f"spec = importlib.util.spec_from_file_location('old_kinect_csv', {str(old_mod)!r})\n"
            "old = importlib.util.module_from_spec(spec); spec.loader.exec_module(old)\n"
        )
        cases["kinect_csv_old"] = run_case(
            load_old + f"CALL = lambda: old.read_kinect_csv_arrays({str(csv_path)!r})\n{shape}", args.timeout
        )
        cases["kinect_csv_new"] = run_case(
            "from perception.streams.kinect_csv import read_kinect_csv_arrays\n"
            f"CALL = lambda: read_kinect_csv_arrays({str(csv_path)!r})\n{shape}",
            args.timeout,
        )
        cases["kinect_csv_read_skeleton"] = run_case(
            f"from perception import read_skeleton\nCALL = lambda: read_skeleton({str(csv_path)!r})\n{shape}",
            args.timeout,
        )
        csv_path.unlink()
        k4_path = work / "big_bt.json"
        n_k4 = write_k4abt(k4_path, args.size_mb, args.seed)
        size["k4abt_json"] = k4_path.stat().st_size
        cases["k4abt_json"] = run_case(
            f"from perception import read_skeleton\nCALL = lambda: read_skeleton({str(k4_path)!r})\n{shape}",
            args.timeout,
        )
        k4_path.unlink()
        mj, mc = work / "big_pose.json", work / "big_pose.csv"
        n_mj, n_mc = write_mediapipe(mj, mc, args.size_mb, args.seed)
        size["mediapipe_json"], size["mediapipe_csv"] = mj.stat().st_size, mc.stat().st_size
        for name, p in (("mediapipe_json", mj), ("mediapipe_csv", mc)):
            cases[name] = run_case(
                f"from perception import read_skeleton\nCALL = lambda: read_skeleton({str(p)!r})\n{shape}",
                args.timeout,
            )
            p.unlink()
        big_ntu = work / "big.skeleton"
        n_ntu = write_ntu(big_ntu, args.size_mb, args.seed)
        size["ntu"] = big_ntu.stat().st_size
        old_skel = work / "old_skeleton.py"
        old_skel.write_text(git_show(args.old_ref, "perception/streams/skeleton.py"), encoding="utf-8")
        cases["ntu_old"] = run_case(
            "import importlib.util\n"
            f"spec = importlib.util.spec_from_file_location('old_skeleton', {str(old_skel)!r})\n"
            "old = importlib.util.module_from_spec(spec); spec.loader.exec_module(old)\n"
            f"CALL = lambda: old.read_ntu_skeleton({str(big_ntu)!r})\n{shape}",
            args.timeout,
        )
        cases["ntu_new"] = run_case(
            "from perception.streams.skeleton import read_ntu_skeleton\n"
            f"CALL = lambda: read_ntu_skeleton({str(big_ntu)!r})\n{shape}",
            args.timeout,
        )
        big_ntu.unlink()
        ntu = work / "claims.skeleton"
        joint = "0.1 0.2 2.5 0 0 0 0 1 0 0 0 2"
        ntu.write_text("\n".join(["1000000000", "1", "1 0 0 0 0 0 0 0 0 2", "25"] + [joint] * 25) + "\n")
        size["ntu_claims_1e9_frames"] = ntu.stat().st_size
        cases["ntu_claims_1e9_frames"] = run_case(
            f"from perception import read_skeleton\nCALL = lambda: read_skeleton({str(ntu)!r})\n{shape}",
            args.timeout,
        )
        fifo = work / "pipe.csv"
        os.mkfifo(fifo)
        cases["fifo"] = run_case(
            f"from perception import read_skeleton\nCALL = lambda: read_skeleton({str(fifo)!r})\n{shape}",
            60.0,
        )
    ratios = {}
    for name in ("kinect_csv", "ntu"):
        old, new = cases[f"{name}_old"], cases[f"{name}_new"]
        if "wall_s" in old and "wall_s" in new:
            ratios[f"{name}_time_old_over_new"] = old["wall_s"] / new["wall_s"]
            ratios[f"{name}_peak_memory_old_over_new"] = (
                old["peak_above_start_mib"] / new["peak_above_start_mib"]
            )
    doc = {
        "started_utc": started,
        "config": vars(args) | {"out": str(args.out), "work_dir": str(args.work_dir)},
        "host": {
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
        },  # fmt: skip
        "frames": {
            "kinect_csv": n_csv,
            "ntu": n_ntu,
            "k4abt_json": n_k4,
            "mediapipe_json": n_mj,
            "mediapipe_csv": n_mc,
        },
        "file_bytes": size,
        "cases": cases,
        "ratios": ratios,
    }
    write_text(out_dir / "readers.json", json.dumps(doc, indent=2) + "\n")
    for name, rep in cases.items():
        if "wall_s" in rep:
            line = f"{name:28s} {rep['wall_s']:8.3f} s  peak +{rep['peak_above_start_mib']:8.1f} MiB"
            print(line + (f"  error: {rep['error']}" if rep.get("error") else f"  shape {rep.get('result')}"))
        else:
            print(f"{name:28s} {rep}")
    for k, v in ratios.items():
        print(f"{k}: {v:.2f}x")
    print(f"wrote {out_dir / 'readers.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
