"""The env docstrings' action and observation tables agree with the spaces (keys, shapes, dtypes, bounds)."""

import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import envs
from envs.guessing_game_v0 import GuessingGameEnv

FAST = {"face_images": False}
# Every registered id of ours; the Joint env's observation table is the parent's (its docstring says so).
IDS = sorted(i for i in gym.registry if i.startswith("Seamless/"))
_SPACE = re.compile(r"^(Box|Discrete)\((.*)\)$")


def _section(doc: str | None, title: str) -> str:
    """The text of a docstring's ``## title`` section ("" if it has none)."""
    match = re.search(rf"^\s*## {re.escape(title)}\s*$(.*?)(?=^\s*## |\Z)", doc or "", re.M | re.S)
    return match.group(1) if match else ""


def _rows(section: str) -> list[list[str]]:
    """The table's body rows as stripped cells (header and separator dropped)."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in section.splitlines()
            if line.strip().startswith("|")]  # fmt: skip
    return [r for r in rows[2:] if r]


def _number(text: str) -> float | None:
    """A listed bound (``0``, ``-1e5``, ``inf``), or None for a symbolic one (``lower``: from the model)."""
    try:
        return float(text)
    except ValueError:
        return None


def _check_space(doc_space: str, space: gym.Space, where: str) -> None:
    m = _SPACE.match(doc_space.strip("`"))
    assert m, f"{where}: cannot read the space {doc_space!r}"
    kind, args = m.groups()
    if kind == "Discrete":
        assert isinstance(space, spaces.Discrete) and space.n == int(args) and space.start == 0, where
        return
    assert isinstance(space, spaces.Box), f"{where}: documented Box, is {space}"
    parts = re.match(r"^\s*([^,]+),\s*([^,]+),\s*\(([\d, ]*)\),\s*(\w+)\s*$", args)
    assert parts, f"{where}: Box must read Box(low, high, (shape,), dtype), got {doc_space!r}"
    low, high, shape, dtype = parts.groups()
    documented_shape = tuple(int(s) for s in shape.split(",") if s.strip())
    assert space.shape == documented_shape, f"{where}: shape {space.shape}"
    assert space.dtype == np.dtype(dtype), f"{where}: dtype {space.dtype}"
    for text, bound in ((low, space.low), (high, space.high)):
        if _number(text) is not None:
            assert np.all(bound == _number(text)), f"{where}: documented bound {text}, space has {bound}"


def _env(env_id: str, **kwargs) -> GuessingGameEnv:
    return gym.make(env_id, **FAST, **kwargs).unwrapped


@pytest.mark.parametrize("env_id", IDS)
def test_observation_table_matches_the_space(env_id):
    cls = type(_env(env_id))
    # An env without its own table documents "As <parent's id> ...": the table of the parent class.
    owner = next(c for c in cls.__mro__ if "| key | space |" in _section(c.__doc__, "Observation Space"))
    rows = _rows(_section(owner.__doc__, "Observation Space"))
    table = {r[0].strip("`"): r for r in rows}
    assert len(table) == len(rows), "a key appears twice"
    for obs_mode in ("default", "full"):
        env = _env(env_id, obs_mode=obs_mode)
        space = env.observation_space
        documented = {k for k, r in table.items() if obs_mode == "full" or 'obs_mode="full"' not in r[2]}
        assert documented == set(space.spaces), f"{obs_mode}: table {sorted(documented)}, space {list(space)}"
        for key in documented:
            _check_space(table[key][1], space[key], f"{env_id} {obs_mode} {key}")
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_action_space_matches_the_docstring(env_id):
    env = _env(env_id)
    section = _section(type(env).__doc__, "Action Space")
    assert section, "no '## Action Space' section"
    doc_space = re.search(r"``((?:Box|Discrete)\(.*?\))``", section)
    assert doc_space, "the Action Space section names no space"
    _check_space(doc_space.group(1), env.action_space, f"{env_id} action")
    if isinstance(env.action_space, spaces.Discrete):
        assert [int(r[0]) for r in _rows(section)] == list(range(env.action_space.n))
    env.close()


def test_the_parser_sees_a_wrong_bound():
    with pytest.raises(AssertionError, match="documented bound"):
        _check_space("Box(0, inf, (1,), float64)", spaces.Box(0.0, 1.0e4, (1,), np.float64), "dwell")
    with pytest.raises(AssertionError, match="shape"):
        _check_space("Box(0, 1, (2,), float64)", spaces.Box(0.0, 1.0, (1,), np.float64), "p")
    assert envs.GuessingGameEnv is GuessingGameEnv
