"""The end of a run: its final population, fittest first, as the mood's gesture library."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from seamless_sim import gestures as G

if TYPE_CHECKING:
    from seamless_sim.evolution.run import Evolution

__all__ = ["library_entries", "write_library"]


def library_entries(evo: Evolution) -> list[dict[str, Any]]:
    """The population, fittest first, as gesture-library entries (with the key poses m1..m3)."""
    out = []
    for rank, ind in enumerate(evo.ranked()):
        entry: dict[str, Any] = {"rank": rank + 1, **ind.to_dict()}
        if hasattr(evo.evaluator, "plan"):
            try:
                plan = evo.evaluator.plan(ind.genome)
                entry["segments"] = plan.segment_poses()
                entry["amplitude"] = plan.amplitude
            except G.InfeasibleGestureError as exc:  # a stored genome is always feasible; say so if not
                entry["segments_error"] = exc.reason
        out.append(entry)
    return out


def write_library(evo: Evolution, path: str | Path) -> Path:
    """Write the final population as the mood's gesture library (``gestures.save_library``)."""
    meta = {
        "generations": evo.generation,
        "stop_reason": evo.stop_reason,
        "average_fitness": evo.average_fitness,
        "config": asdict(evo.config),
        "run": evo.meta,
        "history": [{k: h[k] for k in ("generation", "mean", "max", "min")} for h in evo.history],
    }
    return G.save_library(path, evo.mood, library_entries(evo), meta=meta)
