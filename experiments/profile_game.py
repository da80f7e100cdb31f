"""cProfile of one ``Seamless/GuessingGame-v0`` (face CNN on): time per part and the top functions, as Markdown.

``--tree DIR`` profiles another checkout of the project (e.g. a ``git worktree`` of an older commit) instead of
the installed one, so that before/after profiles come from the same script.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time
from pathlib import Path


def _use_tree(tree: Path) -> None:
    """Import the project's packages from ``tree`` (ahead of an editable install's finder)."""
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in (type(f).__module__ + type(f).__name__).lower()]
    sys.path.insert(0, str(tree.resolve()))


def profile(steps: int, seed: int) -> tuple[str, float]:
    """Markdown report of ``steps`` env steps under cProfile, and the wall time [s]."""
    import gymnasium as gym
    import torch

    import envs

    torch.set_num_threads(1)
    env = gym.make("Seamless/GuessingGame-v0")
    env.reset(seed=seed)
    env.step(0)  # warm up (torch, caches)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    for i in range(steps):
        env.step(((i + 1) // 12) % 2)  # 6 s over each box
    prof.disable()
    wall = time.perf_counter() - t0
    env.close()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    root = os.path.dirname(os.path.dirname(envs.__file__))

    def own(name: str) -> float:
        return sum(v[2] for k, v in stats.items() if k[2] == name)

    def cum(path: str, *names: str) -> float:
        return sum(v[3] for k, v in stats.items() if k[0].endswith(path) and k[2] in names)

    parts = {
        "physics: mj_step": own("<built-in method mujoco._functions.mj_step>"),
        "physics: mj_forward": own("<built-in method mujoco._functions.mj_forward>"),
        "person streams (skeleton + face synthesis)": cum("perception/synthetic/person.py", "record"),
        "face CNN (FaceClassifier.predict_proba)": cum("perception/face/inference.py", "predict_proba"),
        "estimator push (all, CNN included)": cum("perception/estimator.py", "push"),
        "body-state tracker (BodyStateTracker.push)": cum("perception/states.py", "push"),
        "servo targets (Twin.set_targets / tick_controls)": cum("seamless_sim/twin.py", "set_targets")
        + cum("envs/game/arm.py", "tick_controls"),
    }
    game = steps * env.unwrapped.dt
    lines = [f"code: {root}",
             f"wall {wall:.2f} s for {game:.0f} s of game under cProfile (x{game / wall:.1f} real time)",
             "", "| part | s | share |", "| --- | --- | --- |"]  # fmt: skip
    lines += [f"| {k} | {v:.2f} | {v / wall:.0%} |" for k, v in parts.items()]
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(20)
    rows = [r for r in buf.getvalue().splitlines() if r.strip()]
    start = next(i for i, r in enumerate(rows) if r.strip().startswith("ncalls"))
    site = os.path.join(sys.prefix, "lib", f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages") + "/"
    lines += ["", "Top 20 functions by own time (tottime):", "```"]
    lines += [r.replace(root + "/", "").replace(site, "") for r in rows[start : start + 21]]
    lines += ["```"]
    return "\n".join(lines) + "\n", wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=120, help="env steps of 0.5 s to profile")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tree", type=Path, default=None, help="profile the project checkout in this folder")
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown here (default: print it)")
    args = parser.parse_args()
    if args.steps < 1:
        parser.error("--steps must be >= 1")
    if args.tree is not None:
        if not (args.tree / "envs" / "__init__.py").is_file():
            parser.error(f"--tree {args.tree}: not a seamless-sim checkout (no envs/__init__.py)")
        _use_tree(args.tree)
    report, _ = profile(args.steps, args.seed)
    if args.out is None:
        print(report, end="")
        return 0
    from perception.io import atomic_write

    with atomic_write(args.out) as fh:
        fh.write(report)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
