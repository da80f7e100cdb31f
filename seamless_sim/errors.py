"""Exceptions raised by seamless_sim; all subclass ``SeamlessError``."""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["Interrupted", "InvalidInputError", "NotFoundError", "SeamlessError", "UnreachableError"]


class SeamlessError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidInputError(SeamlessError, ValueError):
    """An argument has the wrong shape, is not finite, or lies outside its allowed range."""


class NotFoundError(SeamlessError, KeyError):
    """A name (joint, actuator, site, arm, file) does not exist; the message lists the valid names."""

    def __init__(self, kind: str, name: object, valid: Iterable[object] = ()) -> None:
        valid = list(valid)
        msg = f"unknown {kind} {name!r}"
        if valid:
            msg += f"; valid: {', '.join(map(str, valid))}"
        super().__init__(msg)
        self.kind = kind
        self.name = name
        self.valid = valid

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class UnreachableError(SeamlessError):
    """A motion target cannot be reached (only raised where the API promises an exception)."""


class Interrupted(SeamlessError):
    """A long run stopped early (Ctrl-C); the message says what was saved, e.g. "3 episodes saved in DIR"."""
