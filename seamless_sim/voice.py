"""Voice commands of thesis Appendix A as a state machine over the twin's motions.

| command | reply | task |
| --- | --- | --- |
| Hello | Hello, Nice to meet you | standby (nod) |
| Take this | Yes, sir | grip the ball (hand-over) |
| Game start | Ok, Let have fun | hand over box A, then box B |
| Bye bye | Bye bye, see you again | wave |
| Set home | Yes, sir | home position |

Commands are matched case- and punctuation-insensitively. A command the robot does not know, or one that does
not fit its state ("Game start" without the ball, "Take this" while holding it), gets a clear reply and changes
nothing (no motion, same state).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from seamless_sim import motions
from seamless_sim.twin import Twin

__all__ = ["COMMANDS", "Reply", "VoiceInterface", "normalize"]

COMMANDS: dict[str, tuple[str, str]] = {
    "hello": ("Hello, Nice to meet you", "standby"),
    "take this": ("Yes, sir", "grip"),
    "game start": ("Ok, Let have fun", "game"),
    "bye bye": ("Bye bye, see you again", "wave"),
    "set home": ("Yes, sir", "home"),
}
_KNOWN = "Hello, Take this, Game start, Bye bye, Set home"


def normalize(text: str) -> str:
    """Lower-case, drop punctuation, collapse spaces: ``"  Bye-bye! "`` -> ``"bye bye"``."""
    return " ".join(re.sub(r"[^a-z0-9 ]+", " ", str(text).lower()).split())


@dataclass(frozen=True)
class Reply:
    """The robot's answer to one utterance.

    Attributes:
        text: What the robot says.
        task: The task it performed (``standby``, ``grip``, ``game``, ``wave``, ``home``), or None.
        accepted: Whether the command was carried out.
    """

    text: str
    task: str | None
    accepted: bool


class VoiceInterface:
    """The Appendix A command set driving a twin.

    Args:
        twin: The twin to move.
        callback: Called as ``callback(twin)`` after every control period of a motion (e.g. to record video).

    Attributes:
        state: ``"home"``, ``"standby"``, ``"holding"`` (ball gripped) or ``"game"`` (ball gripped, hand over
            the boxes).
    """

    def __init__(self, twin: Twin, callback: Callable[[Twin], None] | None = None) -> None:
        self.twin = twin
        self.callback = callback
        self.state = "home"
        self.log: list[tuple[str, Reply]] = []

    @property
    def holding(self) -> bool:
        """Whether the robot holds the ball."""
        return self.state in ("holding", "game")

    def hear(self, utterance: str) -> Reply:
        """Carry out one utterance and return the reply."""
        key = normalize(utterance)
        if key not in COMMANDS:
            reply = Reply(f"Sorry, I don't know \"{utterance.strip()}\". I understand: {_KNOWN}.", None, False)
        else:
            text, task = COMMANDS[key]
            refusal = self._refusal(task)
            reply = Reply(refusal, None, False) if refusal else Reply(text, task, True)
            if reply.accepted:
                self._perform(task)
        self.log.append((utterance, reply))
        return reply

    def _refusal(self, task: str) -> str | None:
        if task == "grip" and self.holding:
            return "I am already holding the ball."
        if task == "game" and not self.holding:
            return "Please give me the ball first (say \"Take this\")."
        return None

    def _perform(self, task: str) -> None:
        twin, cb = self.twin, self.callback
        poses = motions.hover_poses()
        if task == "standby":
            motions.nod(twin, callback=cb)
            if self.state == "home":
                self.state = "standby"
        elif task == "grip":
            pose = poses["start"].copy()
            pose[twin.joint_names.index("left_grip")] = 0.0
            motions.go_to(twin, pose, callback=cb)
            motions.grip_ball(twin, callback=cb)
            self.state = "holding"
        elif task == "game":
            motions.go_to(twin, poses["A"], callback=cb)
            twin.move_to(poses["B"], duration=1.0, callback=cb)
            self.state = "game"
        elif task == "wave":
            motions.wave(twin, callback=cb)
        elif task == "home":
            if self.holding:  # put the ball down first: open the hand where it is
                twin.move_to(left_grip=0.0, duration=0.3, callback=cb)
                twin.step(50)
            motions.go_home(twin, callback=cb)
            self.state = "home"
