"""Saving and resuming an evolution run: ``state.json``, the generation snapshots, generator states."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from perception import io as safe_io
from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError
from seamless_sim.evolution.config import EvolutionConfig
from seamless_sim.evolution.individuals import Individual

if TYPE_CHECKING:
    from seamless_sim.evolution.raters import Rater
    from seamless_sim.evolution.run import Evolution

__all__ = ["load_run", "run_state", "save_run"]

_STATE_FILE = "state.json"
_FORMAT = "seamless-evolution"
_VERSION = 1


def _rng_state(rng: np.random.Generator) -> dict[str, Any]:
    return rng.bit_generator.state


def _rng_from_state(state: Mapping[str, Any]) -> np.random.Generator:
    name = state.get("bit_generator")
    if name != "PCG64":
        raise InvalidInputError(f"saved random generator is {name!r}; only PCG64 states can be resumed")
    bg = np.random.PCG64()
    bg.state = dict(state)
    return np.random.Generator(bg)


def run_state(evo: Evolution) -> dict[str, Any]:
    """Everything needed to resume ``evo`` (JSON-ready): :meth:`Evolution.state_dict`."""
    return {
        "format": _FORMAT,
        "version": _VERSION,
        "mood": evo.mood,
        "config": asdict(evo.config),
        "meta": evo.meta,
        "generation": evo.generation,
        "next_id": evo.next_id,
        "n_infeasible": evo.n_infeasible,
        "infeasible_reasons": evo.infeasible_reasons,
        "rng": _rng_state(evo.rng),
        "rater": evo.rater.state_dict(),
        "population": [p.to_dict() for p in evo.population],
        "history": evo.history,
        "done": evo.done,
        "stop_reason": evo.stop_reason,
    }


def save_run(evo: Evolution) -> None:
    """Write ``generations/gen_NNNN.json``, then ``state.json`` (atomic replaces): :meth:`Evolution.save`."""
    if evo.out_dir is None:
        return
    state = evo.state_dict()
    evo.out_dir.mkdir(parents=True, exist_ok=True)
    snap = {
        "generation": evo.generation,
        "mood": evo.mood,
        "population": state["population"],
        "stats": evo.history[-1] if evo.history else None,
    }
    # The snapshot first: state.json names the generation to resume from, so once it says N, gen_N exists.
    _write_json(evo.out_dir / "generations" / f"gen_{evo.generation:04d}.json", snap)
    _write_json(evo.out_dir / _STATE_FILE, state)


def load_run(
    cls: type[Evolution],
    out_dir: str | Path,
    rater: Rater,
    evaluator: G.GestureEvaluator,
    config: EvolutionConfig | None = None,
) -> Evolution:
    """Resume the run saved in ``out_dir`` as a ``cls`` (:meth:`Evolution.load` documents the arguments).

    Raises:
        NotFoundError: No saved run in ``out_dir``.
        InvalidInputError: The file is not a saved run, or the rater kind or configuration differs.
    """
    path = Path(out_dir) / _STATE_FILE
    if not path.is_file():
        raise NotFoundError("saved evolution run", str(path))
    try:
        st = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(st, dict) or st.get("format") != _FORMAT:
        raise InvalidInputError(f"{path}: not a saved evolution run")
    try:
        return _restore(cls, st, path, rater, evaluator, config)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        if isinstance(exc, SeamlessError):
            raise
        what = f"field {exc}" if isinstance(exc, KeyError) else str(exc)
        raise InvalidInputError(
            f"{path}: not a valid saved evolution run ({type(exc).__name__}: {what})"
        ) from None


def _restore(
    cls: type[Evolution],
    st: dict[str, Any],
    path: Path,
    rater: Rater,
    evaluator: G.GestureEvaluator,
    config: EvolutionConfig | None,
) -> Evolution:
    saved_cfg = EvolutionConfig(**st["config"])
    if config is not None:
        keep = {"max_generations", "stop_fitness"}
        diff = [
            f.name
            for f in fields(EvolutionConfig)
            if f.name not in keep and getattr(config, f.name) != getattr(saved_cfg, f.name)
        ]
        if diff:
            raise InvalidInputError(f"{path}: the saved run used different settings for {', '.join(diff)}")
        saved_cfg = config
    saved_kind = st["rater"].get("kind")
    want = "human" if saved_kind == "human" else "simulated"
    if rater.kind != want:
        raise InvalidInputError(f"{path}: the saved run was rated by a {want} rater, not a {rater.kind} one")
    rater.load_state_dict(st["rater"])
    rng = _rng_from_state(st["rng"])
    evo = cls(st["mood"], rater, evaluator, saved_cfg, rng=rng, out_dir=path.parent, meta=st["meta"])
    evo.generation = int(st["generation"])
    evo.next_id = int(st["next_id"])
    evo.n_infeasible = int(st["n_infeasible"])
    evo.infeasible_reasons = dict(st["infeasible_reasons"])
    evo.population = [Individual.from_dict(p) for p in st["population"]]
    evo.history = list(st["history"])
    return evo


def _remove_temps(out_dir: Path) -> list[Path]:
    """Remove the temporary files of atomic writes a kill cut short (``.gen_NNNN.json.*.tmp`` and the like).

    Runs under the folder's lock (or from the one process that owns the run), so no writer is using them.
    """
    gen_dir = Path(out_dir) / "generations"
    names = [p.name[1:].split(".json.", 1)[0] + ".json" for p in gen_dir.glob(".gen_*.json.*.tmp")]
    removed = safe_io.remove_stale_temps(gen_dir, names) if gen_dir.is_dir() else []
    return removed + safe_io.remove_stale_temps(out_dir, [_STATE_FILE, "gestures.json"])


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    safe_io.write_text(path, json.dumps(obj, indent=1) + "\n")
