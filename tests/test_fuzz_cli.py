"""Property-based fuzzing of the argument checks of ``rollout`` and ``talk``: refused in one line before any work
(and before any worker process), or accepted only when every episode can really be played."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from envs.person import GamePersonTraits, sample_traits
from seamless_sim import cli
from seamless_sim.commands import rollout as rollout_cmd

FUZZ = settings(max_examples=150, derandomize=True, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))  # fmt: skip
NO_SHRINK = settings(FUZZ, phases=[Phase.explicit, Phase.generate])  # a put-back bug only has to be found
_VALUES = [-1.0, 0.0, 0.05, 0.1, 0.3, 1.0, 1.5, 10.0, math.nan, math.inf]
_PAIRS = st.one_of(st.none(), st.tuples(st.sampled_from(_VALUES), st.sampled_from(_VALUES)))
_ANY = {  # every field over good and bad values
    "episodes": st.integers(-2, 4), "seed": st.integers(-3, 3), "workers": st.integers(-3, 3),
    "processes": st.integers(-1, 3), "mode": st.sampled_from(["async", "sync", "native", "serial"]),
    "expressiveness": _PAIRS, "noise": _PAIRS, "preference": st.one_of(st.none(), st.sampled_from(_VALUES)),
    "no_body": st.booleans(), "no_face": st.booleans(), "video": st.lists(st.integers(-2, 8), max_size=2),
}  # fmt: skip


def _pair(values: list[float]):
    return st.one_of(st.none(), st.lists(st.sampled_from(values), min_size=2, max_size=2).map(sorted).map(tuple))


_GOOD = {  # a run that can be played
    "episodes": st.integers(1, 3), "seed": st.integers(0, 3), "workers": st.integers(0, 3), "processes": st.just(1),
    "mode": st.sampled_from(["async", "sync", "native", "serial"]), "expressiveness": _pair([0.0, 0.3, 1.0]),
    "noise": _pair([0.0, 0.05, 0.1]), "preference": st.one_of(st.none(), st.sampled_from([0.0, 0.3, 1.0])),
    "no_body": st.booleans(), "no_face": st.just(False), "video": st.just([]),
}  # fmt: skip


@st.composite
def _args(draw) -> dict:
    """A good run with up to two fields drawn over good and bad values (each check is met alone and together)."""
    a = {k: draw(v) for k, v in _GOOD.items()}
    for field in draw(st.lists(st.sampled_from(sorted(_ANY)), max_size=2, unique=True)):
        a[field] = draw(_ANY[field])
    return a


def _trait_ok(name: str, value: float) -> bool:
    """Whether a person with this trait value can exist (what a worker's env would build)."""
    try:
        GamePersonTraits(**{name: value})
    except ValueError:
        return False
    return True


def _valid(a: dict) -> bool:
    """The oracle: when the episodes could all be played, written from the rules, not from the command's code."""
    ranges = {"expressiveness": a["expressiveness"], "noise_std": a["noise"],
              "preference": None if a["preference"] is None else (a["preference"],) * 2}  # fmt: skip
    for name, pair in ranges.items():
        if pair is not None and not (pair[0] <= pair[1] and _trait_ok(name, pair[0]) and _trait_ok(name, pair[1])):
            return False
    seeds = range(a["seed"], a["seed"] + a["episodes"])
    return (a["episodes"] >= 1 and a["seed"] >= 0 and a["workers"] >= 0 and a["processes"] >= 1
            and (a["processes"] == 1 or a["mode"] == "native") and not (a["no_body"] and a["no_face"])
            and all(s in seeds for s in a["video"]))  # fmt: skip


def _argv(a: dict, out) -> list[str]:
    argv = ["rollout", "--episodes", str(a["episodes"]), "--seed", str(a["seed"]), "--workers", str(a["workers"]),
            "--processes", str(a["processes"]), "--mode", a["mode"], "--face-scores", "--quiet", "--out", str(out)]  # fmt: skip
    for flag, pair in (("--expressiveness", a["expressiveness"]), ("--noise", a["noise"])):
        if pair is not None:
            argv += [flag, str(pair[0]), str(pair[1])]
    if a["preference"] is not None:
        argv += ["--preference", str(a["preference"])]
    argv += ["--no-body"] * a["no_body"] + ["--no-face"] * a["no_face"]
    if a["video"]:
        argv += ["--video", *map(str, a["video"])]
    return argv


def _rollout_property(monkeypatch, tmp_path, capsys, profile: settings = FUZZ):
    """The property as a callable (the tests below also run it with a check removed)."""
    played: list = []
    reached_workers: list = []  # what a worker would have died of (a traceback in the real run)

    def fake_run(args, specs, settings):  # stands in for the episodes: what each worker would build first
        try:
            for spec in specs:
                kw = spec.env_kwargs
                sample_traits(np.random.default_rng(spec.seed), kw["person_ranges"])  # impossible range: raises
                for name in ("expressiveness", "noise_std", "preference"):
                    for end in getattr(kw["person_ranges"], name):
                        GamePersonTraits(**{name: end})
                assert spec.seed >= 0 and (kw["use_body"] or kw["use_face"])
        except (ValueError, AssertionError) as exc:
            reached_workers.append(exc)
            return 0
        played.append(len(specs))
        return 0

    monkeypatch.setattr(rollout_cmd, "_run_locked", fake_run)

    @profile
    @given(a=_args())
    def prop(a: dict) -> None:
        played.clear()
        rc = cli.main(_argv(a, tmp_path / "r"))
        err = capsys.readouterr().err
        assert not reached_workers, f"bad arguments reached the workers: {reached_workers[0]}"
        if _valid(a):
            assert rc == 0 and played == [a["episodes"]], err
        else:
            assert rc == cli.EXIT_ERROR and not played, (rc, err)
            assert err.count("\n") == 1 and err.startswith("seamless-sim rollout: error: "), err

    return prop


def test_rollout_arguments_are_refused_in_one_line_or_every_episode_can_be_played(monkeypatch, tmp_path, capsys):
    _rollout_property(monkeypatch, tmp_path, capsys)()


def test_the_cli_fuzz_catches_trait_ranges_left_to_the_workers(monkeypatch, tmp_path, capsys):
    """Put back the old behaviour (ranges checked only where a worker draws a person): the property fails."""
    monkeypatch.setattr(rollout_cmd, "_check_ranges", lambda *a: None)
    with pytest.raises(BaseException) as err:  # noqa: PT011  (whatever the first failing example raises)
        _rollout_property(monkeypatch, tmp_path, capsys, NO_SHRINK)()
    assert not isinstance(err.value, KeyboardInterrupt)


def test_the_cli_fuzz_catches_a_missing_bound(monkeypatch, tmp_path, capsys):
    """Put back ``--workers -1`` running as 0 (the old exit 0): the property fails."""
    real = rollout_cmd.run

    def lax(args):
        args.workers = max(args.workers, 0)
        return real(args)

    monkeypatch.setattr(rollout_cmd, "run", lax)  # the parser binds module.run when it is built
    with pytest.raises(BaseException) as err:  # noqa: PT011
        _rollout_property(monkeypatch, tmp_path, capsys, NO_SHRINK)()
    assert not isinstance(err.value, KeyboardInterrupt)


@FUZZ
@given(text=st.text(max_size=16))
def test_talk_refuses_every_phrase_it_does_not_know_before_starting(text):
    import contextlib
    import io

    from seamless_sim.voice import COMMANDS, normalize

    if normalize(text) in COMMANDS or text.startswith("-"):
        return  # a known command would start the robot; a leading dash is an option to argparse
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = cli.main(["talk", "--say", text])
    assert rc == cli.EXIT_ERROR and err.getvalue().count("\n") == 1 and "robot>" not in out.getvalue()
