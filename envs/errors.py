"""The error the environments raise on bad input (a ``SeamlessError``, and a ``ValueError`` as Gymnasium expects)."""

from __future__ import annotations

from seamless_sim.errors import InvalidInputError

__all__ = ["EnvError"]


class EnvError(InvalidInputError):
    """A bad constructor argument, config field, reset option or action of an env; the message names it.

    A subclass of ``seamless_sim.errors.InvalidInputError``, so of ``SeamlessError`` and ``ValueError``: code
    that catches ``ValueError`` (Gymnasium's convention for a bad action) keeps working, and the command line
    prints it in one line.
    """
