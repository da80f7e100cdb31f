"""Screenshot of the rerun view of perception: a headless rerun viewer (software Vulkan) renders an .rrd.

Needs a Vulkan driver, e.g. Debian's ``mesa-vulkan-drivers`` (lavapipe) on a machine without a GPU.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main(argv: list[str] | None = None) -> int:
    """Perceive a seeded synthetic person into an .rrd, open it headless, wait for the viewer, save a PNG."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rrd", type=Path, help="recording to show (default: perceive --synthetic positive)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "perception_view.png")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time", type=float, default=6.5, help="time cursor [s] of the screenshot")
    ap.add_argument("--size", default="1400x850", help="viewer size in logical points")
    ap.add_argument("--settle", type=float, default=12.0, help="wait [s] before the shot (notices fade)")
    args = ap.parse_args(argv)
    from rerun.experimental import ViewerClient

    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or "rerun"
    with tempfile.TemporaryDirectory() as tmp:
        rrd = args.rrd
        if rrd is None:
            rrd = Path(tmp) / "perceive.rrd"
            cmd = [sys.executable, "-m", "seamless_sim", "perceive", "--synthetic", "positive"]
            subprocess.run([*cmd, "--seed",
                            str(args.seed), "--duration", "10", "--rrd", str(rrd)], check=True)  # fmt: skip
        port = _free_port()
        env = {**os.environ, "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", tmp)}
        viewer = subprocess.Popen(
            [
                rerun,
                "--headless",
                "--bind",
                "127.0.0.1",
                "--port",
                str(port),
                "--window-size",
                args.size,
                str(rrd),
            ],  # fmt: skip
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,  # its own process group: the wrapper and the viewer binary end together
        )
        try:
            client = None
            for _ in range(120):
                try:
                    client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                    client.get_state()
                    break
                except Exception:  # noqa: BLE001  (not listening yet)
                    client = None
                    time.sleep(0.5)
            if client is None:
                raise SystemExit(
                    f"the headless viewer did not answer: {viewer.stderr.read().decode()[-2000:]}"
                )
            time.sleep(args.settle)
            client.set_time("time", duration=args.time)
            time.sleep(2.0)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            client.save_screenshot(str(args.out.resolve()))
            print(f"screenshot: {args.out}")
        finally:
            os.killpg(viewer.pid, signal.SIGTERM)  # the rerun command runs the viewer binary as a child
            viewer.wait(10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
