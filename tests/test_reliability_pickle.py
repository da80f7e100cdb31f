"""No code from a policy file: SB3 zips only behind the trust flag; safe-format policies load without it."""

from __future__ import annotations

import base64
import hashlib
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces

from envs.policies import make_policy
from seamless_sim import cli
from seamless_sim.errors import InvalidInputError

SHIPPED = Path(__file__).resolve().parents[1] / "experiments" / "results" / "ppo_imitation"
FAST = ["rollout", "--episodes", "1", "--face-scores", "--mode", "serial", "--quiet"]


class _Marker:
    """Unpickling this creates a file: the proof that loading ran code from the file."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _evil_data(marker: Path, data: dict | None = None) -> bytes:
    """An SB3 ``data`` member whose serialised field runs code when SB3 deserialises it (cloudpickle = pickle)."""
    data = dict(data or {})
    payload = base64.b64encode(pickle.dumps(_Marker(marker))).decode()
    data["evil"] = {":type:": "<class 'object'>", ":serialized:": payload}
    return json.dumps(data).encode()


def _crafted_zip(path: Path, marker: Path, base: Path | None = None) -> Path:
    """A zip laid out as SB3 saves models; with ``base`` (a real SB3 zip) every other member is a working model."""
    members: dict[str, bytes] = {}
    data: dict = {}
    if base is not None:
        with zipfile.ZipFile(base) as zf:
            members = {n: zf.read(n) for n in zf.namelist()}
        data = json.loads(members["data"])
    members["data"] = _evil_data(marker, data)
    members.setdefault("_stable_baselines3_version", b"2.3.0")
    with zipfile.ZipFile(path, "w") as zf:
        for name, blob in members.items():
            zf.writestr(name, blob)
    return path


def test_an_sb3_zip_without_the_trust_flag_is_refused_and_runs_no_code(tmp_path):
    marker = tmp_path / "ran"
    model = _crafted_zip(tmp_path / "model.zip", marker)
    with pytest.raises(InvalidInputError, match=r"refused: a Stable-Baselines3 \.zip stores Python objects with "
                                                r"cloudpickle, and loading it runs any code.*--trust-pickle"):  # fmt: skip
        make_policy(f"sb3:PPO:{model}", seed=0, action_space=spaces.Discrete(3))
    assert not marker.exists()


def test_the_rollout_command_refuses_an_sb3_zip_in_one_line_and_its_help_names_the_risk(tmp_path, capsys):
    marker = tmp_path / "ran"
    model = _crafted_zip(tmp_path / "model.zip", marker)
    out = tmp_path / "r"
    assert cli.main([*FAST, "--policy", f"sb3:PPO:{model}", "--out", str(out)]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "runs any code" in err and "--trust-pickle" in err, err
    assert not marker.exists() and not out.exists()
    with pytest.raises(SystemExit):
        cli.main(["rollout", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "--trust-pickle" in help_text and "loading it runs any code placed in it" in help_text


def test_a_shipped_policy_loads_without_the_flag_and_plays(tmp_path, capsys):
    for name in ("ppo_game", "imitation"):
        policy = make_policy(f"ppo:{SHIPPED / f'{name}.json'}", seed=0, action_space=spaces.Discrete(3))
        obs = {"body_state": 0, "dwell": np.array([0.0]), "hand_pos": np.zeros(3), "holding": 1, "hover": 2,
               "mood": 1, "p_positive": np.array([0.5]), "scores": np.zeros(2), "time": np.array([0.0])}  # fmt: skip
        assert policy(obs, {}) in (0, 1, 2)
    assert cli.main([*FAST, "--episodes", "2", "--policy", f"ppo:{SHIPPED / 'ppo_game.json'}",
                     "--out", str(tmp_path / "r")]) == 0  # fmt: skip
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["episodes"] == 2


def test_a_safe_policy_for_other_actions_is_refused():
    with pytest.raises(InvalidInputError, match=r"trained for Discrete actions Discrete\(3\)"):
        make_policy(f"ppo:{SHIPPED / 'ppo_game.json'}", seed=0, action_space=spaces.Box(-1, 1, (6,)))


def _copy_shipped(tmp_path: Path) -> Path:
    for suffix in (".json", ".pt"):
        shutil.copy(SHIPPED / f"ppo_game{suffix}", tmp_path / f"ppo_game{suffix}")
    return tmp_path / "ppo_game.json"


def test_weights_that_are_not_the_configs_are_refused(tmp_path):
    from envs.saved_policy import load_policy

    config = _copy_shipped(tmp_path)
    weights = tmp_path / "ppo_game.pt"
    weights.write_bytes(weights.read_bytes() + b"\0")
    with pytest.raises(InvalidInputError, match="SHA-256 differs"):
        load_policy(config)


def test_a_weights_file_holding_a_pickled_object_runs_no_code_even_with_a_matching_hash(tmp_path):
    import torch

    from envs.saved_policy import load_policy

    config = _copy_shipped(tmp_path)
    marker = tmp_path / "ran"
    weights = tmp_path / "ppo_game.pt"
    buf = io.BytesIO()
    torch.save({"action.bias": _Marker(marker)}, buf)
    weights.write_bytes(buf.getvalue())
    doc = json.loads(config.read_text())
    doc["weights_sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
    config.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match="not a weights-only torch file"):
        load_policy(config)
    assert not marker.exists()


@pytest.mark.parametrize(("field", "value", "text"), [
    ("format", "x", "not a seamless-sim-policy config"),
    ("weights", "../ppo_game.pt", "must name a file beside the config"),
    ("activation", "sigmoid", "activation 'sigmoid'"),
    ("net_arch", [64], "do not match the config"),
    ("action", {"type": "Discrete", "n": 0}, "bad Discrete action"),
])  # fmt: skip
def test_a_malformed_config_gives_the_projects_error_naming_the_file(tmp_path, field, value, text):
    from envs.saved_policy import load_policy

    config = _copy_shipped(tmp_path)
    doc = json.loads(config.read_text())
    doc[field] = value
    config.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match=text) as err:
        load_policy(config)
    assert str(config) in str(err.value) or str(tmp_path) in str(err.value)


@pytest.mark.extras
def test_with_the_trust_flag_the_crafted_zip_loads_and_its_code_runs(tmp_path):
    """The flag's risk is real: a working model with the payload loads, and the payload ran."""
    pytest.importorskip("stable_baselines3")
    marker = tmp_path / "ran"
    model = _crafted_zip(tmp_path / "model.zip", marker, base=SHIPPED / "ppo_game.zip")
    policy = make_policy(f"sb3:PPO:{model}", seed=0, action_space=spaces.Discrete(3), trust_pickle=True)
    assert marker.exists()
    obs = {"body_state": 0, "dwell": np.array([0.0]), "hand_pos": np.zeros(3), "holding": 1, "hover": 2,
           "mood": 1, "p_positive": np.array([0.5]), "scores": np.zeros(2), "time": np.array([0.0])}  # fmt: skip
    assert policy(obs, {}) in (0, 1, 2)


@pytest.mark.extras
def test_the_safe_format_acts_as_sb3_does_on_many_observations(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from envs.saved_policy import load_policy, save_sb3_policy

    for name in ("ppo_game", "imitation"):
        model = PPO.load(SHIPPED / f"{name}.zip", device="cpu")
        shipped = load_policy(SHIPPED / f"{name}.json")
        fresh = load_policy(save_sb3_policy(model, tmp_path / f"{name}.json"))
        model.observation_space.seed(7)
        for _ in range(500):
            obs = model.observation_space.sample()
            want = int(model.predict(obs, deterministic=True)[0])
            assert shipped(obs) == want and fresh(obs) == want


@pytest.mark.extras
def test_a_ppo_resume_point_runs_no_code_and_a_real_one_resumes(tmp_path):
    pytest.importorskip("stable_baselines3")
    import torch

    from envs.training import FINAL_POLICY, STATE_MODEL, PPOConfig, train_ppo

    config = PPOConfig(total_steps=64, n_envs=2, n_steps=16, batch_size=16, n_epochs=1, checkpoint_every=32)
    out = tmp_path / "ppo"
    train_ppo(PPOConfig(**{**config.__dict__, "total_steps": 32}), out, progress=False)
    state = torch.load(out / STATE_MODEL, weights_only=True)  # tensors and numbers only
    assert state["num_timesteps"] == 32
    make_policy(f"ppo:{out / FINAL_POLICY}", action_space=spaces.Discrete(3))
    import json as _json

    record = _json.loads((out / "ppo_record.json").read_text())
    record["config"]["total_steps"] = 64  # the same run, asked to go on to 64 steps
    (out / "ppo_record.json").write_text(_json.dumps(record))
    assert train_ppo(config, out, resume=True, progress=False)["timesteps"] == 64
    marker = tmp_path / "ran"
    buf = io.BytesIO()
    torch.save({"format": "seamless-sim-ppo-state", "version": 1, "params": _Marker(marker)}, buf)
    (out / STATE_MODEL).write_bytes(buf.getvalue())
    with pytest.raises(InvalidInputError, match="not a weights-only resume point"):
        train_ppo(config, out, resume=True, progress=False)
    assert not marker.exists()
