"""The ball and the two boxes of the guessing game: where the ball is, whether it is held, where it came to rest."""

from __future__ import annotations

import math

import numpy as np

from envs.person import BOXES
from seamless_sim import model
from seamless_sim.twin import Twin

__all__ = ["Ball"]

_NEAR_HAND = 0.08  # [m] the ball counts as in the hand within this distance of the hand site
_STILL_HELD = 0.05  # [m/s] a held ball this slow counts as resting over a box
_AT_REST = 0.02  # [m/s] a released ball this slow counts as at rest
_ROLL_LIMIT = 5.0  # [s] the outcome is taken this long after a release, at rest or not


def _norm3(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a contiguous 1-D float64 array, bit for bit (norm = sqrt(v.dot(v)))."""
    return math.sqrt(v.dot(v))


class Ball:
    """The ball on a twin: above which box, in the hand or not, and its outcome after a release.

    Args:
        twin: The twin whose scene holds ``ball``, ``box_a`` and ``box_b``.
        settle_time: A released ball at rest this long [s] has an outcome (``GameConfig.settle_ball_time``).
    """

    def __init__(self, twin: Twin, settle_time: float) -> None:
        self.twin = twin
        self.settle_time = settle_time
        m = twin.model
        self._body = m.body("ball").id
        self._dadr = m.jnt_dofadr[m.joint("ball").id]
        self._hand = twin.site_id("left_hand")
        self._box_pos = {b: twin.body_position(f"box_{b.lower()}") for b in BOXES}
        self.reset()

    def reset(self) -> None:
        """A new game: the ball held, no outcome."""
        self.released_at: float | None = None
        self.outcome: str | None = None
        self._rest_since: float | None = None

    def release(self) -> None:
        """The gripper opens now."""
        self.released_at = self.twin.time

    def over_box(self) -> str | None:
        """Box whose footprint the ball is above, or None."""
        p = self.twin.data.xpos[self._body]
        for b, c in self._box_pos.items():
            if abs(p[0] - c[0]) < model.BOX_INNER_HALF and abs(p[1] - c[1]) < model.BOX_INNER_HALF:
                return b
        return None

    def resting_over(self) -> str | None:
        """The box a held, almost still ball is above (the hand has arrived there), else None."""
        if self.released_at is not None or self._speed() >= _STILL_HELD:
            return None
        return self.over_box()

    def near_hand(self) -> bool:
        """The ball is within reach of the left hand's site."""
        d = self.twin.data
        return _norm3(d.xpos[self._body] - d.site_xpos[self._hand]) < _NEAR_HAND

    def holding(self) -> bool:
        """The gripper has not been opened and the ball is in the hand."""
        return self.released_at is None and self.near_hand()

    def check(self) -> None:
        """After a tick: detect a slip, or the end of a drop (at rest away from the hand, or 5 s after it)."""
        now = self.twin.time
        if self.released_at is None:
            if self.near_hand():
                return
            self.released_at = now  # slipped out of the hand: counts as a release
        if self._speed() < _AT_REST and not self.near_hand():
            self._rest_since = self._rest_since if self._rest_since is not None else now
            if now - self._rest_since >= self.settle_time:
                self.outcome = self._where()
        else:
            self._rest_since = None
        if now - self.released_at > _ROLL_LIMIT:  # still rolling (or stuck in the hand)
            self.outcome = self._where()

    def _speed(self) -> float:
        return _norm3(self.twin.data.qvel[self._dadr : self._dadr + 3])

    def _where(self) -> str:
        p = self.twin.data.xpos[self._body]
        for b, c in self._box_pos.items():
            inside = (abs(p[0] - c[0]) < model.BOX_INNER_HALF and abs(p[1] - c[1]) < model.BOX_INNER_HALF
                      and p[2] < c[2] + model.BOX_HEIGHT)  # fmt: skip
            if inside:
                return b
        return "missed"
