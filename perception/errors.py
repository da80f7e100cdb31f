"""Exceptions raised by the perception package.

``perception`` depends on nothing else of ours, so its errors have their own root,
``PerceptionError``; ``seamless_sim`` code that wraps perception may re-raise them as ``SeamlessError``.
"""

from __future__ import annotations

__all__ = ["MalformedInputError", "PerceptionError"]


class PerceptionError(Exception):
    """Base class of every error this package raises on purpose."""


class MalformedInputError(PerceptionError, ValueError):
    """A file, frame or array is malformed: truncated, wrong counts, non-numbers, NaN, wrong shape.

    The message names the file and line (for files) or the frame/field (for arrays).
    """
