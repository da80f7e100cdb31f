"""Which body state the synthetic person performs when: segments drawn from the mood's emission row.

The person performs *segments*: a body state drawn from :data:`perception.thesis.EMISSIONS` (row = the mood),
held for ``1.2 s + Gamma(shape 3, scale 0.4 s)`` (mean 2.4 s), independently of the state, rounded to whole
100 ms steps; a mood change ends the current segment at once. So the share of steps in each state is the
emission row in expectation. Why 2.4 s: ``docs/synthetic_person.md``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from perception.synthetic.motion import Segment
from perception.thesis import BODY_STATES, EMISSIONS, KINECT_FPS, STATE_PERIOD

__all__ = ["FRAMES_PER_STEP", "draw_segment", "plan_steps"]

FRAMES_PER_STEP = int(round(KINECT_FPS * STATE_PERIOD))  # 3 frames per 100 ms step
# Segment durations [s]: _DUR_MIN + Gamma(_DUR_SHAPE, _DUR_SCALE), independent of the state (mean 2.4 s).
_DUR_MIN = 1.2
_DUR_SHAPE = 3.0
_DUR_SCALE = 0.4


def draw_segment(rng: np.random.Generator, mood: int) -> tuple[int, int]:
    """The next segment's state (an index of ``BODY_STATES``) and its planned length in frames."""
    state = int(rng.choice(len(BODY_STATES), p=EMISSIONS[mood]))
    dur = _DUR_MIN + rng.gamma(_DUR_SHAPE, _DUR_SCALE)
    return state, FRAMES_PER_STEP * max(1, int(round(dur / STATE_PERIOD)))


def plan_steps(moods: np.ndarray, first_step: int, current: Segment | None,
               start: Callable[[int, int, Segment | None], Segment],
               ) -> tuple[np.ndarray, list[tuple[Segment, int, int]], Segment | None]:  # fmt: skip
    """The segments of the steps ``first_step ..`` with the given moods.

    Args:
        moods: Mood per step, shape (n,).
        first_step: Index of the first step.
        current: The segment running before the first step (None at the start).
        start: ``start(k0, mood, current) -> Segment`` begins a new segment at frame ``k0``.

    Returns:
        ``(states, pieces, current)``: the intended state per step (n,), the ``(segment, first frame, end
        frame)`` runs of the steps, and the segment running at the end.
    """
    n = moods.size
    states = np.empty(n, dtype=np.int64)
    pieces: list[tuple[Segment, int, int]] = []
    for i in range(n):
        k = FRAMES_PER_STEP * (first_step + i)
        seg = current
        if seg is None or k >= seg.k1 or seg.mood != moods[i]:
            if seg is not None and k < seg.k1:
                seg.k1 = k  # a mood change ends the segment
            current = seg = start(k, int(moods[i]), seg)
        states[i] = seg.state
        if pieces and pieces[-1][0] is seg:
            pieces[-1] = (seg, pieces[-1][1], k + FRAMES_PER_STEP)
        else:
            pieces.append((seg, k, k + FRAMES_PER_STEP))
    return states, pieces, current
