import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.hmm import MoodFilter, MoodFusionHMM, MoodHMM, MoodModel

SEED = 20261217


@pytest.mark.parametrize("model", [MoodHMM(), MoodFusionHMM()], ids=["thesis", "fusion"])
def test_both_mood_models_share_one_protocol(model):
    print("seed", SEED)
    rng = np.random.default_rng(SEED)
    assert isinstance(model, MoodModel) and model.name in ("thesis", "fusion")
    obs = rng.integers(-1, 10, size=40)
    trans = rng.dirichlet(np.ones(2), size=(40, 2))
    online = model.online()
    assert isinstance(online, MoodFilter)
    got = [online.step(int(o), None, t) for o, t in zip(obs, trans)]
    assert online.n_steps == 40
    np.testing.assert_allclose(got, model.filter(obs, transitions=trans), atol=1e-12)
    online.reset()
    assert online.n_steps == 0


def test_thesis_online_step_takes_face_or_transmat_not_both():
    with pytest.raises(MalformedInputError, match="not both"):
        MoodHMM().online().step(1, np.full(7, 1 / 7), np.full((2, 2), 0.5))
