"""BVH reader on hostile and large files: time and peak memory of the current reader against the previous one.

Cases (files generated under ``--work``, removed afterwards):

* ``header_1e9`` / ``header_1e18``: the 3 KB CMU-style test fixture whose ``Frames:`` line claims 10^9
  (10^18) frames; 3 are present.
* ``valid_100mb``: a valid BVH of about ``--mb`` MB (the Mixamo convention fixture's hierarchy, random
  angles).
* ``joints_2000``: the CMU-style fixture with 2,000 extra one-channel joints, ``--frames-2000`` frames.
* ``chain_4000`` / ``chain_20000``: a single chain of 4,000 (20,000) one-channel joints, no humanoid in it.
* ``fifo``: a named pipe called ``take.bvh`` that nobody writes to (a reader that opens it blocks).

Each case runs in its own process (address space capped at ``--mem-limit-gb``), once per reader: ``new`` is
``perception.streams.bvh``; ``old`` is the reader's source at a git revision (``--old-rev``, default the
commit before the streaming reader), written to a temporary file and imported from there. Peak memory is
the child's ``ru_maxrss``; ``import`` is that after the imports alone. The ratio column is old / new time.

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/bench_readers_bvh.py \
        --out experiments/results/readers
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
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIXTURE = ROOT / "tests" / "data" / "bvh" / "cmu_style_inches.bvh"
MIXAMO = ROOT / "tests" / "data" / "bvh" / "conventions" / "mixamo.bvh"
OLD_REV = "44ac6fc"  # the last commit with the single-module reader
CASES = ("header_1e9", "header_1e18", "valid_100mb", "joints_2000", "chain_4000", "chain_20000", "fifo")
FIFO_TIMEOUT = 10.0  # [s] a reader still waiting on the named pipe after this is counted as blocked

_CHILD = r"""
import importlib.util, json, resource, sys, time, warnings
impl, src, path, limit = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
if impl == "old":
    spec = importlib.util.spec_from_file_location("old_bvh_reader", src)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["old_bvh_reader"] = mod
    spec.loader.exec_module(mod)
    read = mod.read_bvh_arrays
else:
    from perception.streams.bvh import read_bvh_arrays as read
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
try:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t, xyz, _ = read(path)
    outcome = f"read {xyz.shape[0]} frames"
except MemoryError:
    outcome = "MemoryError (traceback)"
except Exception as e:
    outcome = f"{type(e).__name__}: {str(e).splitlines()[0][:300]}"
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"s": dt, "peak_mib": peak / 1024, "import_mib": base / 1024, "outcome": outcome}))
"""


def _header_claim(work: Path, n: int) -> Path:
    p = work / f"header_{n}.bvh"
    p.write_text(FIXTURE.read_text().replace("Frames: 3", f"Frames: {n}", 1))
    return p


def _valid(work: Path, mb: float, rng: np.random.Generator) -> Path:
    text = MIXAMO.read_text()
    head, first = text[: text.index("Frames:")], text.splitlines()[-1]
    n_ch = len(first.split())
    base = np.array([float(v) for v in first.split()])
    sample = base + rng.uniform(-20, 20, (100, n_ch))
    row_bytes = np.mean([len(" ".join(f"{v:.4f}" for v in row)) + 1 for row in sample])
    n = int(mb * 1e6 / row_bytes)
    p = work / "valid.bvh"
    with open(p, "w") as fh:
        fh.write(head + f"Frames: {n}\nFrame Time: 0.033333\n")
        for a in range(0, n, 10_000):
            m = min(10_000, n - a)
            block = base + rng.uniform(-20, 20, (m, n_ch))
            fh.write("\n".join(" ".join(f"{v:.4f}" for v in row) for row in block) + "\n")
    return p


def _extra_joints(work: Path, n_extra: int, frames: int) -> Path:
    text = FIXTURE.read_text()
    tail = "".join(f"JOINT tail{k}\n{{\nOFFSET 0 0 -1\nCHANNELS 1 Xrotation\n" for k in range(n_extra))
    tail += "End Site\n{\nOFFSET 0 0 -1\n}\n" + "}\n" * n_extra
    at = text.index("  JOINT LowerBack")
    text = text[:at] + tail + text[at:]
    lines = text.splitlines()
    i = lines.index("Frame Time: 0.0083333")
    rows = [r.split() for r in lines[i + 1 :]]
    lines[i - 1] = f"Frames: {frames}"
    body = [" ".join(r[:6] + ["5"] * n_extra + r[6:]) for r in rows]
    p = work / f"joints_{n_extra}.bvh"
    p.write_text("\n".join(lines[: i + 1] + [body[k % len(body)] for k in range(frames)]) + "\n")
    return p


def _chain(work: Path, n: int) -> Path:
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]  # fmt: skip
    for k in range(1, n):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 1 Xrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    lines += ["MOTION", "Frames: 2", "Frame Time: 0.01"] + [" ".join(["0"] * (6 + n - 1))] * 2
    p = work / f"chain_{n}.bvh"
    p.write_text("\n".join(lines) + "\n")
    return p


def _fifo(work: Path) -> Path:
    p = work / "take.bvh"
    os.mkfifo(p)
    return p


def _run(impl: str, src: Path, path: Path, args: argparse.Namespace) -> dict[str, Any]:
    cmd = [sys.executable, "-c", _CHILD, impl, str(src), str(path), str(int(args.mem_limit_gb * 2**30))]
    timeout = min(args.timeout, FIFO_TIMEOUT) if path.is_fifo() else args.timeout
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"s": None, "peak_mib": None, "outcome": f"blocked: killed after {timeout:g} s"}
    if res.returncode != 0 or not res.stdout.strip():
        tail = (res.stderr or "").strip().splitlines()[-1:] or ["?"]
        return {"s": None, "peak_mib": None, "outcome": f"crashed (rc {res.returncode}): {tail[0][:200]}"}
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "results" / "readers", help="folder for bvh.json")
    ap.add_argument(
        "--work", type=Path, default=None, help="folder for the generated files (default: a temp dir)"
    )
    ap.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    ap.add_argument("--mb", type=float, default=100.0, help="size of the valid file [MB]")
    ap.add_argument("--frames-2000", type=int, default=3000, help="frames of the 2,000-extra-joint file")
    ap.add_argument("--old-rev", default=OLD_REV, help="git revision of the previous reader")
    ap.add_argument("--no-old", action="store_true", help="measure the current reader only")
    ap.add_argument("--skip-old", nargs="*", default=[], help="cases not run with the old reader")
    ap.add_argument("--timeout", type=float, default=900.0, help="per case and reader [s]")
    ap.add_argument("--mem-limit-gb", type=float, default=12.0, help="address-space cap of each child [GiB]")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    work = Path(tempfile.mkdtemp(prefix="bench_bvh_")) if args.work is None else args.work
    work.mkdir(parents=True, exist_ok=True)
    old_src = work / "old_bvh.py"
    if not args.no_old:
        old_src.write_text(
            subprocess.run(
                ["git", "show", f"{args.old_rev}:perception/streams/bvh.py"],
                cwd=ROOT,
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )
    makers = {
        "header_1e9": lambda: _header_claim(work, 10**9),
        "header_1e18": lambda: _header_claim(work, 10**18),
        "valid_100mb": lambda: _valid(work, args.mb, rng),
        "joints_2000": lambda: _extra_joints(work, 2000, args.frames_2000),
        "chain_4000": lambda: _chain(work, 4000),
        "chain_20000": lambda: _chain(work, 20000),
        "fifo": lambda: _fifo(work),
    }
    rows = []
    try:
        for case in args.cases:
            path = makers[case]()
            row: dict[str, Any] = {"case": case, "bytes": 0 if path.is_fifo() else path.stat().st_size}
            row["new"] = _run("new", old_src, path, args)
            skip = args.no_old or case in args.skip_old
            row["old"] = None if skip else _run("old", old_src, path, args)
            rows.append(row)
            print(_line(row), flush=True)
    finally:
        if args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    result = {
        "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "host": {"python": platform.python_version(), "machine": platform.machine(), "numpy": np.__version__},
        "cases": rows,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bvh.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out / 'bvh.json'}")
    return 0


def _fmt(r: dict[str, Any] | None) -> str:
    if r is None:
        return f"{'(not run)':>32}"
    s = "-" if r["s"] is None else f"{r['s']:.2f} s"
    m = "-" if r["peak_mib"] is None else f"{r['peak_mib']:.0f} MiB"
    return f"{s:>10} {m:>10}  {r['outcome'][:70]}"


def _line(row: dict[str, Any]) -> str:
    new, old = row["new"], row["old"]
    ratio = (
        "" if not (old and old["s"] and new["s"]) else f"  old/new time {old['s'] / max(new['s'], 1e-9):.1f}x"
    )
    return f"{row['case']:<12} {row['bytes'] / 1e6:8.2f} MB\n  new {_fmt(new)}\n  old {_fmt(old)}{ratio}"


if __name__ == "__main__":
    sys.exit(main())
