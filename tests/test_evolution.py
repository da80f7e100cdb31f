"""Interactive GA: operators within bounds, replacement, similarity, resume, simulated and human raters."""

from __future__ import annotations

import io
import json
from types import SimpleNamespace

import numpy as np
import pytest

from seamless_sim import evolution as E
from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError, NotFoundError

LO, HI = G.GENOME_LOWER, G.GENOME_UPPER
# Hand-made typical gestures (the same as tests/test_gestures.py): arms up and fast / hands low and still.
POSITIVE_ARM = (2.0, -0.5, 0.3, 1.6, 0.0, 0.0)
NEGATIVE_ARM = (0.0, -0.3, -1.0, 0.9, 0.0, 0.0)


def _features(**kw) -> G.GestureFeatures:
    base = dict(
        dx=0.0,
        dy=0.2,
        dz=0.1,
        l1=0.5,
        l2=0.5,
        l3=0.5,
        shoulder_width=0.4,
        speed=0.2,
        motion=0.2,
        direction_change=0.2,
        state_counts=(0,) * 10,
        n_steps=20,
        centroid_error=0.0,
        tracking_error=0.0,
        n_contacts=0,
    )
    base.update(kw)
    return G.GestureFeatures(**base)


POSITIVE_TYPICAL = _features(dy=0.40, l2=0.80, dz=0.08, speed=0.60, direction_change=0.70)
NEGATIVE_TYPICAL = _features(dy=0.10, l2=0.20, dz=0.13, speed=0.05, direction_change=0.05)


class FakeEvaluator:
    """Cheap stand-in for GestureEvaluator: features are a smooth function of the genome (no MuJoCo).

    Genomes with right_q1 above 2.3 are infeasible; the planner "repairs" dz by clipping it to 0.45.
    """

    def __init__(self) -> None:
        self.n_simulated = 0

    def evaluate(self, genome):
        g = G.check_genome(genome)
        if g[0] > 2.3:
            raise G.InfeasibleGestureError("left hand out of reach: fake")
        repairs = ()
        if g[8] > 0.45:
            g = g.copy()
            g[8] = 0.45
            repairs = ("fake dz repair",)
        self.n_simulated += 1
        f = _features(
            dx=g[6],
            dy=g[7],
            dz=g[8],
            l2=0.2 + 0.5 * (g[1] - LO[1]),
            speed=0.35 * g[9],
            direction_change=0.3 * g[9] + 0.1 * g[3],
        )
        return SimpleNamespace(plan=SimpleNamespace(genome=g, repairs=repairs), features=f)


class ScriptedRater:
    kind = "simulated"

    def __init__(self, fn) -> None:
        self.fn = fn

    def rate(self, item):
        return float(self.fn(item.individual))

    def state_dict(self):
        return {"kind": "simulated"}

    def load_state_dict(self, state):
        pass


def _random_parents(rng, n):
    g = LO + rng.uniform(size=(n, 10)) * (HI - LO)
    corner = rng.uniform(size=(n, 10)) < 0.3
    return np.where(corner, np.where(rng.uniform(size=(n, 10)) < 0.5, LO, HI), g)


# -------------------------------------------------------------------------------------- operators
def test_operators_keep_genomes_within_bounds():
    rng = np.random.default_rng(0)
    parents = _random_parents(rng, 400)
    for a, b in zip(parents[::2], parents[1::2], strict=True):
        for child in E.crossover(a, b, rng, rate=1.0):
            assert ((child == a) | (child == b)).all()  # every gene comes from a parent
            for scale in (0.07, 1.0, 5.0):
                m = E.mutate(child, rng, rate=1.0, scale=scale)
                assert ((m >= LO) & (m <= HI)).all()
    g = parents[0]
    assert np.array_equal(E.mutate(g, rng, rate=0.0), g)
    kids = E.crossover(parents[0], parents[1], rng, rate=0.0)
    assert np.array_equal(kids[0], parents[0]) and np.array_equal(kids[1], parents[1])


def test_mutation_reflects_at_the_bounds():
    lo, hi = np.zeros(3), np.ones(3)
    np.testing.assert_allclose(E.operators._reflect(np.array([1.25, -0.25, 2.5]), lo, hi), [0.75, 0.25, 0.5])


def test_tournament_selection():
    rng = np.random.default_rng(1)
    fit = np.array([10.0, 80.0, 30.0, 60.0])
    assert all(E.tournament_select(fit, 4, rng) == 1 for _ in range(20))
    assert all(E.tournament_select(fit, 4, rng, exclude=1) == 3 for _ in range(20))
    picks = [E.tournament_select(fit, 2, rng) for _ in range(400)]
    assert np.bincount(picks, minlength=4)[0] == 0  # the weakest never wins a tournament of two
    assert np.bincount(picks, minlength=4)[1] > 150


def test_genome_distance():
    assert E.genome_distance(LO, LO) == 0.0
    assert E.genome_distance(LO, HI) == pytest.approx(1.0)
    a, b = _random_parents(np.random.default_rng(2), 2)
    assert E.genome_distance(a, b) == pytest.approx(E.genome_distance(b, a))
    one = LO.copy()
    one[0] = HI[0]
    assert E.genome_distance(LO, one) == pytest.approx(np.sqrt(1 / 10))


# ------------------------------------------------------------------------------------- replacement
def _evolution(fn, min_distance=0.05, population=4, **kw):
    cfg = E.EvolutionConfig(
        population=population, min_distance=min_distance, rerate=False, max_generations=5, **kw
    )
    return E.Evolution("positive", ScriptedRater(fn), FakeEvaluator(), cfg, rng=np.random.default_rng(5))


def test_offspring_replaces_the_weakest_only_when_fitter_and_distinct():
    # Initial members rate 50 + 10 k (ids 0..3: weakest is id 0 at 50); children rate 95.
    evo = _evolution(lambda ind: 50 + 10 * ind.id if ind.id < 4 else 95)
    evo.initialize()
    e = evo.step()
    assert e["replaced"] == 0 and "replaced 0" in e["decision"]
    assert 0 not in [p.id for p in evo.population] and max(p.id for p in evo.population) >= 4


def test_offspring_not_fitter_is_discarded():
    evo = _evolution(lambda ind: 50 + 10 * ind.id if ind.id < 4 else 40)
    evo.initialize()
    before = [p.id for p in evo.population]
    e = evo.step()
    assert e["replaced"] is None and "not fitter" in e["decision"]
    assert [p.id for p in evo.population] == before


def test_offspring_too_similar_is_discarded():
    evo = _evolution(lambda ind: 50 + 10 * ind.id if ind.id < 4 else 95, min_distance=0.0)
    evo.initialize()
    evo.config = E.EvolutionConfig(population=4, min_distance=0.99, rerate=False)  # nothing is that far apart
    e = evo.step()
    assert e["replaced"] is None and "too similar" in e["decision"]


def test_infeasible_children_are_redrawn_and_repairs_kept():
    evo = _evolution(lambda ind: 60.0, population=6)
    evo.initialize()
    for _ in range(3):
        evo.step()
    assert all(p.genome[0] <= 2.3 for p in evo.population)
    assert all(p.genome[8] <= 0.45 for p in evo.population)
    assert all(((p.genome >= LO) & (p.genome <= HI)).all() for p in evo.population)


def test_stop_condition_and_generation_cap():
    evo = _evolution(lambda ind: 85.0)
    evo.run()
    assert evo.generation == 0 and "average fitness" in evo.stop_reason
    evo = _evolution(lambda ind: 20.0)
    evo.run()
    assert evo.generation == 5 and "generation cap" in evo.stop_reason


def test_rerating_averages_every_rating():
    counter = iter(range(10_000))
    cfg = E.EvolutionConfig(population=3, rerate=True, max_generations=2, stop_fitness=100)
    evo = E.Evolution(
        "negative",
        ScriptedRater(lambda ind: float(next(counter) % 100)),
        FakeEvaluator(),
        cfg,
        rng=np.random.default_rng(0),
    )
    evo.run()
    for p in evo.population:
        assert p.fitness == pytest.approx(np.mean(p.ratings))
        assert len(p.ratings) == 1 + 2 - p.born  # one rating at birth, one per later generation


# ------------------------------------------------------------------------------------------ resume
def _panel_run(out, generations, seed=11):
    cfg = E.EvolutionConfig(population=5, max_generations=generations, stop_fitness=100.0)
    ga, rs = np.random.SeedSequence(seed).spawn(2)
    panel = E.make_panel("positive", 3, np.random.default_rng(rs))
    if (out / "state.json").is_file():
        evo = E.Evolution.load(out, panel, FakeEvaluator(), config=cfg)
    else:
        evo = E.Evolution("positive", panel, FakeEvaluator(), cfg, rng=np.random.default_rng(ga), out_dir=out)
    return evo.run()


def test_resume_gives_the_same_result_as_an_uninterrupted_run(tmp_path):
    full = _panel_run(tmp_path / "full", 8)
    assert full.generation == 8 and full.average_fitness < 100  # ran all generations, no early stop
    _panel_run(tmp_path / "split", 3)
    assert json.loads((tmp_path / "split" / "state.json").read_text())["generation"] == 3
    resumed = _panel_run(tmp_path / "split", 8)
    a, b = full.state_dict(), resumed.state_dict()
    for key in ("population", "history", "rng", "rater", "generation", "next_id"):
        assert a[key] == b[key], key
    assert (tmp_path / "split" / "generations" / "gen_0008.json").is_file()
    lib_a = json.loads((tmp_path / "full" / "gestures.json").read_text())
    lib_b = json.loads((tmp_path / "split" / "gestures.json").read_text())
    assert lib_a["gestures"] == lib_b["gestures"] and lib_a["mood"] == "positive"


def test_load_errors(tmp_path):
    with pytest.raises(NotFoundError):
        E.Evolution.load(tmp_path, E.make_panel("positive", 1, np.random.default_rng(0)), FakeEvaluator())
    _panel_run(tmp_path, 1)
    with pytest.raises(InvalidInputError, match="human"):
        E.Evolution.load(tmp_path, E.HumanRater(tmp_path, formats=()), FakeEvaluator())
    with pytest.raises(InvalidInputError, match="population"):
        E.Evolution.load(
            tmp_path,
            E.make_panel("positive", 1, np.random.default_rng(0)),
            FakeEvaluator(),
            config=E.EvolutionConfig(population=7),
        )
    with pytest.raises(InvalidInputError):
        E.EvolutionConfig(population=1)


# ------------------------------------------------------------------------------------------ raters
def test_simulated_raters_prefer_mood_typical_features():
    prof = E.RaterProfile()
    assert E.expected_score(POSITIVE_TYPICAL, "positive", prof) > 90
    assert E.expected_score(NEGATIVE_TYPICAL, "positive", prof) < 10
    assert E.expected_score(NEGATIVE_TYPICAL, "negative", prof) > 90
    assert E.expected_score(POSITIVE_TYPICAL, "negative", prof) < 10
    # Monotone in each cue: higher, wider, faster reads more positive and less negative.
    for name, values in (
        ("dy", (0.0, 0.2, 0.4)),
        ("l2", (0.2, 0.5, 0.8)),
        ("speed", (0.1, 0.4, 0.7)),
        ("direction_change", (0.1, 0.5, 0.9)),
    ):
        pos = [E.expected_score(_features(**{name: v}), "positive", prof) for v in values]
        neg = [E.expected_score(_features(**{name: v}), "negative", prof) for v in values]
        assert pos[0] < pos[1] < pos[2] and neg[0] > neg[1] > neg[2], name


def test_table_3_9_profiles_read_as_their_mood():
    from perception.thesis import TRIANGLE_BY_MOOD

    ev = {m: E.mood_evidence(_features(**TRIANGLE_BY_MOOD[m])) for m in ("positive", "negative")}
    assert ev["positive"]["shape"] > 1.0 and ev["negative"]["shape"] < -1.0
    # The profiles are symmetric about the decision boundary: same evidence, opposite signs.
    assert ev["positive"]["shape"] == pytest.approx(-ev["negative"]["shape"], rel=0.05)


def test_panel_noise_bias_seeded_and_resumable():
    items = [
        E.RatingItem(E.Individual(i, LO.copy(), 0, features=POSITIVE_TYPICAL.to_dict()), "positive", 0, 1, 1)
        for i in range(30)
    ]
    a = E.make_panel("positive", 4, np.random.default_rng(9))
    b = E.make_panel("positive", 4, np.random.default_rng(9))
    ra = [a.rate(it) for it in items[:10]]
    assert ra == [b.rate(it) for it in items[:10]]
    state = json.loads(json.dumps(a.state_dict()))
    c = E.make_panel("positive", 4, np.random.default_rng(123))
    c.load_state_dict(state)
    assert [a.rate(it) for it in items[10:]] == [c.rate(it) for it in items[10:]]
    single = [r.score(POSITIVE_TYPICAL) for r in a.raters for _ in range(5)]
    assert all(float(s).is_integer() and 0 <= s <= 100 for s in single)
    assert len(set(single)) > 3  # rating noise
    biases = [r.profile.bias for r in a.raters]
    assert np.ptp(biases) > 0  # individual bias


def test_simulated_raters_prefer_measured_typical_gestures():
    """On gestures run on the twin: each mood's panel rates its own mood's typical gesture far higher."""
    feats = {}
    for mood, arm, v in (("positive", POSITIVE_ARM, 2.0), ("negative", NEGATIVE_ARM, 0.2)):
        ev = G.GestureEvaluator(mood)
        feats[mood] = ev.evaluate(G.clip_genome(G.symmetric_genome(arm, v, mood))[0]).features
    for mood in ("positive", "negative"):
        panel = E.make_panel(mood, 5, np.random.default_rng(0), noise=0.0)
        own = np.mean([E.expected_score(feats[mood], mood, r.profile) for r in panel.raters])
        other = np.mean(
            [E.expected_score(feats[m], mood, r.profile) for m in feats if m != mood for r in panel.raters]
        )
        assert own > 80 and other < 30, (mood, own, other)


# ------------------------------------------------------------------------------------------- human
def _item(evaluator=None):
    return E.RatingItem(E.Individual(3, LO.copy(), 0), "positive", 1, 2, 12, evaluator)


def test_human_rater_validates_piped_input(tmp_path):
    out = io.StringIO()
    r = E.HumanRater(tmp_path, formats=(), stdin=io.StringIO("great\n150\nnan\n 72.5 \n"), stdout=out)
    assert r.rate(_item()) == 72.5
    text = out.getvalue()
    assert "'great' is not a number" in text and "150 is outside 0..100" in text and "nan is outside" in text
    assert "gesture 2/12 (id 3)" in text
    with pytest.raises(E.StopEvolution):
        E.HumanRater(tmp_path, formats=(), stdin=io.StringIO("q\n"), stdout=io.StringIO()).rate(_item())
    with pytest.raises(E.StopEvolution, match="input closed"):
        E.HumanRater(tmp_path, formats=(), stdin=io.StringIO(""), stdout=io.StringIO()).rate(_item())
    with pytest.raises(InvalidInputError, match="after 2 answers"):
        E.HumanRater(
            tmp_path, formats=(), stdin=io.StringIO("x\ny\n"), stdout=io.StringIO(), max_attempts=2
        ).rate(_item())
    with pytest.raises(NotFoundError, match="clip format"):
        E.HumanRater(tmp_path, formats=("gif",))


def test_human_rated_evolution_stops_and_resumes_from_piped_input(tmp_path):
    cfg = E.EvolutionConfig(population=2, max_generations=2, stop_fitness=100, rerate=False)

    def human(text):
        return E.HumanRater(tmp_path / "clips", formats=(), stdin=io.StringIO(text), stdout=io.StringIO())

    evo = E.Evolution(
        "positive",
        human("40\n60\n70\nq\n"),
        FakeEvaluator(),
        cfg,
        rng=np.random.default_rng(0),
        out_dir=tmp_path,
    )
    with pytest.raises(E.StopEvolution):
        evo.run()  # rates the 2 initial gestures, 1 of the first 2 children, then the person quits
    st = json.loads((tmp_path / "state.json").read_text())
    assert st["generation"] == 0 and [p["ratings"] for p in st["population"]] == [[40.0], [60.0]]
    evo = E.Evolution.load(tmp_path, human("70\n80\n90\n95\n"), FakeEvaluator(), config=cfg)
    evo.run()
    assert evo.generation == 2 and sorted(p.fitness for p in evo.population) == [80.0, 95.0]
    assert (tmp_path / "gestures.json").is_file()


def test_human_rater_writes_replay_clips(tmp_path):
    ev = G.GestureEvaluator("positive")
    genome = G.clip_genome(G.symmetric_genome(POSITIVE_ARM, 1.0, "positive"))[0]
    ind = E.Individual(7, genome, 0)
    r = E.HumanRater(tmp_path, formats=("rrd",), stdin=io.StringIO("55\n"), stdout=io.StringIO())
    assert r.rate(E.RatingItem(ind, "positive", 0, 1, 1, ev)) == 55.0
    assert (tmp_path / "gesture_0007.rrd").stat().st_size > 10_000


# ------------------------------------------------------------------------------------- crash safety
def test_generation_snapshot_is_written_before_state(tmp_path, monkeypatch):
    written = []
    real = E.resume._write_json
    monkeypatch.setattr(E.resume, "_write_json", lambda path, obj: (written.append(path.name), real(path, obj)))
    _panel_run(tmp_path, 2)
    states = [i for i, n in enumerate(written) if n == "state.json"]
    assert states and all(i > 0 and written[i - 1].startswith("gen_") for i in states), written


def test_wrong_shape_state_json_is_a_one_line_error(tmp_path, capsys):
    from seamless_sim import cli

    _panel_run(tmp_path, 1)
    st = json.loads((tmp_path / "state.json").read_text())
    no_rng = {k: v for k, v in st.items() if k != "rng"}
    for broken in ({**st, "config": [1, 2]}, {**st, "population": [{"id": 1}]}, no_rng):
        (tmp_path / "state.json").write_text(json.dumps(broken))
        with pytest.raises(InvalidInputError, match="state.json: not a valid saved evolution run"):
            E.Evolution.load(tmp_path, E.make_panel("positive", 3, np.random.default_rng(0)), FakeEvaluator())
    code = cli.main(["evolve", "--mood", "positive", "--panel", "3", "--population", "5", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR and err.count("\n") == 1 and "not a valid saved evolution run" in err


def test_second_evolve_run_on_one_folder_refuses(tmp_path, capsys):
    from perception.io import DirectoryLock
    from seamless_sim import cli

    with DirectoryLock(tmp_path, "evolve run"):  # stands in for a run in another process
        code = cli.main(["evolve", "--mood", "positive", "--generations", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR and "another evolve run is using this folder" in err and err.count("\n") == 1
    assert not (tmp_path / "state.json").exists()
    with pytest.raises(BlockingIOError), DirectoryLock(tmp_path, "evolve run"):
        E.run_evolution("positive", E.make_panel("positive", 1, np.random.default_rng(0)), FakeEvaluator(),
                        E.EvolutionConfig(population=5, max_generations=1), rng=np.random.default_rng(0),
                        out_dir=tmp_path)  # fmt: skip


def test_evolve_checks_its_folder_before_any_work(tmp_path, capsys):
    from seamless_sim import cli

    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert cli.main(["evolve", "--mood", "positive", "--out", str(blocker)]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert "not a folder" in err and str(blocker) in err


def test_ctrl_c_during_evolve_says_what_is_saved(tmp_path, capsys, monkeypatch):
    from seamless_sim import cli

    real_step = E.Evolution.step
    calls = []

    def step_then_interrupt(self):
        if calls:
            raise KeyboardInterrupt
        calls.append(1)
        return real_step(self)

    monkeypatch.setattr(E.Evolution, "step", step_then_interrupt)
    code = cli.main(["evolve", "--mood", "positive", "--population", "5", "--panel", "1", "--no-progress",
                     "--out", str(tmp_path)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == cli.EXIT_INTERRUPTED
    assert err == f"seamless-sim evolve: interrupted: generation 1 is saved in {tmp_path}; the same command resumes\n"
    assert json.loads((tmp_path / "state.json").read_text())["generation"] == 1
