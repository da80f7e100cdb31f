"""The mood models take a named body emission table (perception.hmm.emission_sets) as well as an array."""

from __future__ import annotations

import numpy as np
import pytest

from perception import thesis
from perception.errors import MalformedInputError
from perception.hmm import EMISSION_SETS, MISSING, MoodFusionHMM, MoodHMM, emission_set
from perception.hmm.emission_sets import resolve_emissions


def _inputs(seed: int = 3, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    obs = np.repeat(rng.integers(0, len(thesis.BODY_STATES), size=n // 8), 8)
    obs[rng.random(n) < 0.05] = MISSING
    face = rng.dirichlet(np.ones(len(thesis.FER_CLASSES)), size=n)
    face[rng.random(n) < 0.1] = 0.0
    return obs, face


@pytest.mark.parametrize("name", EMISSION_SETS)
def test_named_table_is_the_sets_table(name):
    table = emission_set(name).table
    np.testing.assert_array_equal(MoodHMM(emissions=name).emissionprob_, table)
    np.testing.assert_array_equal(MoodFusionHMM(body_emissions=name).body_emissions_, table)
    obs, face = _inputs()
    by_name, by_array = MoodHMM(emissions=name), MoodHMM(emissions=table)
    np.testing.assert_array_equal(by_name.filter(obs, face), by_array.filter(obs, face))
    np.testing.assert_array_equal(by_name.viterbi(obs, face), by_array.viterbi(obs, face))
    fused_name, fused_array = MoodFusionHMM(body_emissions=name), MoodFusionHMM(body_emissions=table)
    np.testing.assert_array_equal(fused_name.filter(obs, face), fused_array.filter(obs, face))


def test_the_named_sets_differ():
    """A name that fell back to the default would pass the test above for "thesis" only."""
    tables = [MoodHMM(emissions=n).emissionprob_ for n in EMISSION_SETS]
    for i in range(len(tables)):
        for j in range(i):
            assert not np.allclose(tables[i], tables[j]), (EMISSION_SETS[i], EMISSION_SETS[j])
    assert not np.array_equal(MoodHMM(emissions="bandai_fitted").emissionprob_, thesis.EMISSIONS)


def test_default_is_the_thesis_table_bit_for_bit():
    obs, face = _inputs(5)
    np.testing.assert_array_equal(MoodHMM().emissionprob_, thesis.EMISSIONS)
    np.testing.assert_array_equal(MoodFusionHMM().body_emissions_, thesis.EMISSIONS)
    assert resolve_emissions(None) is thesis.EMISSIONS
    a, b = MoodHMM(), MoodHMM(emissions="thesis")
    assert a.filter(obs, face).tobytes() == b.filter(obs, face).tobytes()
    assert a.predict_proba(obs, face).tobytes() == b.predict_proba(obs, face).tobytes()
    c, d = MoodFusionHMM(), MoodFusionHMM(body_emissions="thesis")
    assert c.filter(obs, face).tobytes() == d.filter(obs, face).tobytes()


def test_fit_takes_a_name_and_keeps_that_table():
    rng = np.random.default_rng(8)
    obs, face = _inputs(9, 600)
    moods = np.repeat(rng.integers(0, 2, size=6), 100)
    model = MoodFusionHMM.fit([obs], [face], [moods], body_emissions="bandai_fitted")
    np.testing.assert_array_equal(model.body_emissions_, emission_set("bandai_fitted").table)
    ref = MoodFusionHMM.fit([obs], [face], [moods], body_emissions=emission_set("bandai_fitted").table)
    assert (model.body_weight, model.face_weight, model.switch_prob) == (ref.body_weight, ref.face_weight,
                                                                         ref.switch_prob)  # fmt: skip
    np.testing.assert_array_equal(model.face_emissions_, ref.face_emissions_)


@pytest.mark.parametrize("make", [lambda n: MoodHMM(emissions=n), lambda n: MoodFusionHMM(body_emissions=n),
                                  lambda n: MoodFusionHMM.fit([[0, 1]], [np.zeros((2, 7))], [[0, 0]],
                                                              body_emissions=n)])  # fmt: skip
def test_unknown_name_lists_the_valid_ones(make):
    valid = r"valid: thesis, bandai_fitted, net_odds"
    with pytest.raises(MalformedInputError, match=r"unknown emission set 'bandai'; " + valid):
        make("bandai")
