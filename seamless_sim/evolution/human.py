"""The human rater: each gesture as a clip (mp4 or rerun replay), its score typed at the terminal."""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from seamless_sim import gestures as G
from seamless_sim import replay
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

if TYPE_CHECKING:
    from seamless_sim.evolution.raters import RatingItem

__all__ = ["HumanRater", "StopEvolution"]


class StopEvolution(SeamlessError):
    """The rater asked to stop (typed ``q`` or closed the input); the last complete generation is saved."""


class HumanRater:
    """A person at the terminal: each gesture is written as a clip, then a score 0-100 is read.

    For every gesture the rater writes ``clip_dir/gesture_NNNN.mp4`` (rendered from the front camera;
    made once per gesture) and/or ``clip_dir/gesture_NNNN.rrd`` (a rerun replay; ``rerun FILE`` opens it),
    prints their paths, and asks for a score. Input is validated: a number in [0, 100]; anything else asks
    again (up to ``max_attempts`` times); ``q`` or the end of input stops the run (raises
    :class:`StopEvolution`; the last complete generation is on disk).

    Args:
        clip_dir: Where the clips go.
        formats: Any of ``"mp4"``, ``"rrd"``, or empty for no clip (e.g. when watching elsewhere).
        stdin: Input stream (default ``sys.stdin``).
        stdout: Prompt stream (default ``sys.stdout``).
        camera: Camera of the mp4 clips.
        width: Clip width in [px].
        height: Clip height in [px].
        max_attempts: Invalid answers tolerated per gesture.
        viewer: Spawn the rerun viewer on each replay (needs a display).
    """

    kind = "human"

    def __init__(
        self,
        clip_dir: str | Path,
        *,
        formats: Sequence[str] = ("mp4",),
        stdin: TextIO | None = None,
        stdout: TextIO | None = None,
        camera: str = "front",
        width: int = 480,
        height: int = 360,
        max_attempts: int = 5,
        viewer: bool = False,
    ) -> None:
        bad = [f for f in formats if f not in ("mp4", "rrd")]
        if bad:
            raise NotFoundError("clip format", bad[0], ("mp4", "rrd"))
        if max_attempts < 1:
            raise InvalidInputError("max_attempts must be >= 1")
        self.clip_dir = Path(clip_dir)
        self.formats = tuple(formats)
        self.stdin = stdin
        self.stdout = stdout
        self.camera, self.width, self.height = camera, int(width), int(height)
        self.max_attempts = int(max_attempts)
        self.viewer = viewer

    def _clips(self, item: RatingItem) -> list[Path]:
        ind = item.individual
        paths = []
        if not self.formats or item.evaluator is None:
            return paths
        self.clip_dir.mkdir(parents=True, exist_ok=True)
        for fmt in self.formats:
            path = self.clip_dir / f"gesture_{ind.id:04d}.{fmt}"
            if not path.exists():
                if fmt == "mp4":
                    plan = item.evaluator.plan(ind.genome)
                    G.render_gesture(plan, path, camera=self.camera, width=self.width, height=self.height)
                else:
                    replay.write_gesture_replay(item.evaluator.evaluate(ind.genome), path)
            paths.append(path)
            if fmt == "rrd" and self.viewer:
                replay.open_viewer(path)
        return paths

    def rate(self, item: RatingItem) -> float:
        """Show the gesture and read its score.

        Raises:
            StopEvolution: ``q`` typed or input closed.
            InvalidInputError: ``max_attempts`` invalid answers in a row.
        """
        out = self.stdout or sys.stdout
        inp = self.stdin or sys.stdin
        clips = self._clips(item)
        ind = item.individual
        where = ", ".join(str(p) for p in clips) if clips else "(no clip)"
        out.write(
            f"\n[generation {item.generation}] gesture {item.position}/{item.total} (id {ind.id}), "
            f"should look {item.mood}: {where}\n"
        )
        for _ in range(self.max_attempts):
            out.write("  score 0-100 (q = stop and save): ")
            out.flush()
            line = inp.readline()
            if line == "":
                raise StopEvolution("input closed")
            text = line.strip()
            if text.lower() in ("q", "quit", "exit"):
                raise StopEvolution("stopped by the rater")
            try:
                x = float(text)
            except ValueError:
                out.write(f"  {text!r} is not a number; type a score from 0 to 100\n")
                continue
            if not math.isfinite(x) or not 0.0 <= x <= 100.0:
                out.write(f"  {text} is outside 0..100\n")
                continue
            return x
        raise InvalidInputError(
            f"no valid score (0-100) after {self.max_attempts} answers for gesture {ind.id}"
        )

    def state_dict(self) -> dict[str, Any]:
        """No state."""
        return {"kind": self.kind}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Nothing to restore."""
