"""A member of the GA's population: its genome, lineage, ratings and measured features."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from seamless_sim import gestures as G

__all__ = ["Individual"]


@dataclass
class Individual:
    """One gesture of the population.

    Attributes:
        id: Unique number within the run.
        genome: Genome (10,) after repairs.
        born: Generation it was made in.
        parents: Ids of its parents (empty for the initial population).
        ratings: Every rating it received, in order.
        features: Measured LMA summary (``GestureFeatures.to_dict()``).
        repairs: What the planner changed in the genome it was made with.
    """

    id: int
    genome: np.ndarray
    born: int
    parents: tuple[int, ...] = ()
    ratings: list[float] = field(default_factory=list)
    features: dict[str, Any] = field(default_factory=dict)
    repairs: tuple[str, ...] = ()

    @property
    def fitness(self) -> float:
        """Mean rating (NaN before the first rating)."""
        return float(np.mean(self.ratings)) if self.ratings else math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "id": self.id,
            "genome": [float(x) for x in self.genome],
            "born": self.born,
            "parents": list(self.parents),
            "ratings": [float(x) for x in self.ratings],
            "fitness": None if not self.ratings else self.fitness,
            "features": self.features,
            "repairs": list(self.repairs),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Individual:
        """Inverse of :meth:`to_dict`."""
        return cls(
            id=int(d["id"]),
            genome=G.check_genome(d["genome"]),
            born=int(d["born"]),
            parents=tuple(int(p) for p in d.get("parents", ())),
            ratings=[float(x) for x in d.get("ratings", [])],
            features=dict(d.get("features", {})),
            repairs=tuple(d.get("repairs", ())),
        )
