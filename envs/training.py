"""PPO on the guessing game (Stable-Baselines3, the ``[rl]`` extra): seeded, checkpointed, with curves."""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["EPISODES_CSV", "FINAL_MODEL", "FINAL_POLICY", "IMITATION_MODEL", "IMITATION_POLICY", "STATE_MODEL",
           "GameFeatures", "PPOConfig", "plot_curves", "train_ppo"]

EPISODES_CSV = "episodes.csv"  # one finished training episode per row, appended as it ends
# The latest checkpoint (resume point): the policy's and the optimiser's tensors and the step count, read back
# with torch's weights-only loader (SB3's own zip would unpickle whatever the file holds).
STATE_MODEL = "ppo_state.pt"
_STATE_FORMAT = "seamless-sim-ppo-state"
FINAL_MODEL = "ppo_game.zip"  # the trained model as SB3 saves it (pickled: `--policy sb3:PPO:... --trust-pickle`)
IMITATION_MODEL = "imitation.zip"  # the policy after imitation, before PPO (with a teacher only)
# The same policies in the safe format (JSON + weights-only .pt): `rollout --policy ppo:OUT/ppo_game.json`.
FINAL_POLICY = "ppo_game.json"
IMITATION_POLICY = "imitation.json"
_ENV_ID = "Seamless/GuessingGame-v0"
# Fixed scales of the unbounded Box observations (the MLP sees values of order 1): scores in points (the drop
# threshold is 80), times in s (an episode lasts up to 120 s, a dwell a few s).
_OBS_SCALE = {"scores": 100.0, "time": 120.0, "dwell": 10.0}
_COLUMNS = ("timesteps", "episode", "success", "outcome", "return", "decision_time", "truncated")


@dataclass(frozen=True)
class PPOConfig:
    """Settings of a PPO run on ``Seamless/GuessingGame-v0`` (persons drawn as in the default population).

    Attributes:
        total_steps: Environment steps in all (summed over the sub-envs).
        n_envs: Games in the native vector env.
        seed: Seed of the policy initialisation, the sampling and the games (sub-env i starts at seed + i).
        face_images: Faces as images through the face CNN (the full pipeline); False gives the CNN's output
            distribution as scores (no images, same perception otherwise; about twice as fast).
        n_steps: Steps per sub-env per rollout.
        batch_size: Minibatch size.
        n_epochs: Passes over each rollout.
        learning_rate: Adam step size.
        gamma: Discount per 0.5 s step.
        gae_lambda: GAE parameter.
        ent_coef: Entropy bonus.
        net_arch: Hidden layers of the policy and value MLPs.
        checkpoint_every: Save the resume point after about this many steps.
        teacher_threshold: Start from imitation: before PPO, the policy is fitted (cross-entropy) to the
            actions of ``ThesisPolicy(threshold=teacher_threshold, dwell=teacher_dwell)`` and the value head
            to its discounted returns, on ``imitation_steps`` steps of the teacher's own games. None: PPO from
            a random initialisation. The imitation steps come on top of PPO's ``total_steps`` (the record
            reports both).
        teacher_dwell: The teacher's dwell over a box before it switches [s].
        imitation_steps: Teacher environment steps recorded (summed over the sub-envs).
        imitation_epochs: Passes over the teacher's steps.
    """

    total_steps: int = 100_000
    n_envs: int = 2
    seed: int = 0
    face_images: bool = False
    n_steps: int = 256
    batch_size: int = 128
    n_epochs: int = 4
    learning_rate: float = 3e-4
    gamma: float = 0.995
    gae_lambda: float = 0.95
    ent_coef: float = 0.01
    net_arch: tuple[int, ...] = (64, 64)
    checkpoint_every: int = 10_000
    teacher_threshold: float | None = None
    teacher_dwell: float = 6.0
    imitation_steps: int = 20_000
    imitation_epochs: int = 30

    def __post_init__(self) -> None:
        for name in ("total_steps", "n_envs", "n_steps", "batch_size", "n_epochs", "checkpoint_every",
                     "imitation_steps", "imitation_epochs"):  # fmt: skip
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if (self.n_steps * self.n_envs) % self.batch_size:
            raise ValueError(f"n_steps * n_envs ({self.n_steps * self.n_envs}) must be a multiple of batch_size "
                             f"({self.batch_size})")  # fmt: skip
        if not (0 < self.gamma <= 1 and 0 < self.gae_lambda <= 1):
            raise ValueError(f"gamma and gae_lambda must be in (0, 1], got {self.gamma}, {self.gae_lambda}")
        if not (self.learning_rate > 0 and self.ent_coef >= 0):
            raise ValueError(f"learning_rate must be > 0, ent_coef >= 0, got {self.learning_rate}, {self.ent_coef}")
        if self.teacher_threshold is not None and not (self.teacher_threshold > 0 and self.teacher_dwell > 0):
            raise ValueError(f"teacher_threshold and teacher_dwell must be > 0, got {self.teacher_threshold}, "
                             f"{self.teacher_dwell}")  # fmt: skip


def _extractor_class() -> type:
    from stable_baselines3.common.torch_layers import CombinedExtractor

    import torch

    class _GameFeatures(CombinedExtractor):
        """SB3's Dict extractor (one-hot discrete entries, flattened boxes) with the boxes scaled to order 1,
        plus the score of the box the hand is over and of the other box (0 over no box): the thesis' rule
        reads exactly these, and an MLP would otherwise have to learn the product of hover and scores."""

        obs_scale = dict(_OBS_SCALE)  # what each Box entry is divided by (saved with a policy's config)

        def __init__(self, observation_space: Any, **kwargs: Any) -> None:
            super().__init__(observation_space, **kwargs)
            self._hovered = {"hover", "scores"} <= set(observation_space.spaces)
            if self._hovered:
                self._features_dim += 2

        def forward(self, observations: Any) -> Any:
            scaled = {k: v / _OBS_SCALE[k] if k in _OBS_SCALE else v for k, v in observations.items()}
            out = super().forward(scaled)
            if not self._hovered:
                return out
            n = out.shape[0]  # rollout buffers add a unit axis to discrete entries: flatten both
            over = scaled["hover"].reshape(n, -1)[:, :2]  # one-hot of box A, box B (the third: over no box)
            scores = scaled["scores"].reshape(n, -1)
            here = (over * scores).sum(1, keepdim=True)
            there = (over.flip(1) * scores).sum(1, keepdim=True)
            return torch.cat([out, here, there], dim=1)

    _GameFeatures.__qualname__ = _GameFeatures.__name__ = "GameFeatures"
    return _GameFeatures


def __getattr__(name: str) -> Any:
    # GameFeatures needs SB3; built on first access so that importing this module does not import SB3 (a saved
    # model names it as envs.training.GameFeatures and finds it here when loaded).
    if name == "GameFeatures":
        cls = _extractor_class()
        globals()["GameFeatures"] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _vec_env(config: PPOConfig, env_workers: int = 1) -> Any:
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)
    from envs.sb3 import make_sb3_vec_env

    venv = gym.make_vec(_ENV_ID, num_envs=config.n_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode="SameStep", face_images=config.face_images,
                        n_workers=env_workers)  # fmt: skip
    return make_sb3_vec_env(venv)


def _teacher_steps(config: PPOConfig, venv: Any, progress: bool) -> dict[str, Any]:
    """Play the teacher in ``venv`` for ``imitation_steps`` steps: observations, actions, returns-to-go."""
    from tqdm import tqdm

    from envs.policies import ThesisPolicy

    n = config.n_envs
    teachers = [ThesisPolicy(threshold=config.teacher_threshold, dwell=config.teacher_dwell) for _ in range(n)]
    obs = venv.reset()
    infos: list[dict[str, Any]] = [{} for _ in range(n)]
    seen: dict[str, list[np.ndarray]] = {k: [] for k in obs}
    actions, rewards, dones, ends = [], [], [], []
    for _ in tqdm(range(math.ceil(config.imitation_steps / n)), desc="teacher", unit="step", disable=not progress):
        act = np.array([t({k: v[i] for k, v in obs.items()}, infos[i]) for i, t in enumerate(teachers)])
        for k, v in obs.items():
            seen[k].append(np.array(v, copy=True))
        actions.append(act)
        obs, rew, done, infos = venv.step(act)
        rewards.append(rew)
        dones.append(done)
        ends += [info for info, d in zip(infos, done) if d]
    rew, done = np.array(rewards), np.array(dones, dtype=bool)  # (T, n)
    # Discounted returns-to-go within each episode; the steps of episodes still running at the end have no
    # return and train the policy only.
    ret, known = np.zeros_like(rew), np.zeros(rew.shape, dtype=bool)
    acc, finished = np.zeros(n), np.zeros(n, dtype=bool)
    for t in range(len(rew) - 1, -1, -1):
        acc = np.where(done[t], 0.0, acc)
        finished |= done[t]
        acc = rew[t] + config.gamma * acc
        ret[t], known[t] = acc, finished
    flat = {k: np.concatenate(v) for k, v in seen.items()}  # (T * n, ...), time-major like the actions
    success = [int(e["outcome"] == e["preferred_box"]) for e in ends]
    times = [float(e["decision_time"]) for e in ends if e.get("decision_time") is not None
             and np.isfinite(e["decision_time"])]  # fmt: skip
    return {
        "obs": flat,
        "actions": np.concatenate(actions),
        "returns": ret.reshape(-1),
        "known": known.reshape(-1),
        "episodes": len(ends),
        "success_rate": float(np.mean(success)) if success else None,
        "decision_time_mean_s": float(np.mean(times)) if times else None,
    }


def _imitate(model: Any, data: dict[str, Any], config: PPOConfig, progress: bool) -> dict[str, Any]:
    """Fit the policy to the teacher's actions (cross-entropy) and the value head to its returns (MSE)."""
    import torch

    from envs.guessing_game_v0 import ACTION_RELEASE
    from tqdm import tqdm

    policy = model.policy
    policy.set_training_mode(True)
    obs, _ = policy.obs_to_tensor(data["obs"])
    actions = torch.as_tensor(data["actions"], dtype=torch.long)
    returns = torch.as_tensor(data["returns"], dtype=torch.float32)
    known = torch.as_tensor(data["known"], dtype=torch.float32)
    opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(config.seed)
    n, bs = len(actions), config.batch_size
    for _ in tqdm(range(config.imitation_epochs), desc="imitation", unit="epoch", disable=not progress):
        for idx in torch.randperm(n, generator=g).split(bs):
            batch = {k: v[idx] for k, v in obs.items()}
            values, log_prob, _ = policy.evaluate_actions(batch, actions[idx])
            w = known[idx]
            value_loss = ((values.flatten() - returns[idx]) ** 2 * w).sum() / w.sum().clamp_min(1.0)
            loss = -log_prob.mean() + 0.5 * value_loss
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        dist = policy.get_distribution(obs)
        predicted = dist.distribution.probs.argmax(1)
        agree = float((predicted == actions).float().mean())
        released = actions == ACTION_RELEASE
        release_recall = float((predicted[released] == ACTION_RELEASE).float().mean()) if released.any() else None
        nll = float(-dist.log_prob(actions).mean())
    return {"teacher": {"policy": "thesis", "threshold": config.teacher_threshold, "dwell": config.teacher_dwell},
            "steps": int(n), "teacher_episodes": data["episodes"], "teacher_success_rate": data["success_rate"],
            "teacher_decision_time_mean_s": data["decision_time_mean_s"], "agreement": agree,
            "release_recall": release_recall,
            "nll": nll}  # fmt: skip


def _save_model(model: Any, *paths: Path) -> None:
    """Serialise the model once and write the same bytes to every path (each atomically)."""
    from perception.io import atomic_write

    buf = io.BytesIO()
    model.save(buf)
    for path in paths:
        with atomic_write(path, "wb") as fh:
            fh.write(buf.getvalue())


def _save_state(model: Any, path: Path) -> None:
    """The resume point: tensors and plain numbers only (``torch.load(..., weights_only=True)`` reads it)."""
    import torch

    from perception.io import atomic_write

    payload = {"format": _STATE_FORMAT, "version": 1, "params": model.get_parameters(),
               "num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates)}  # fmt: skip
    with atomic_write(path, "wb") as fh:
        torch.save(payload, fh)


def _load_state(model: Any, path: Path) -> None:
    """Put a :func:`_save_state` file's policy, optimiser and step count into ``model`` (built from the config).

    Raises:
        InvalidInputError: Not a readable resume point of this format, or tensors that do not fit the model.
    """
    import torch

    from seamless_sim.errors import InvalidInputError

    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises UnpicklingError, RuntimeError, ... on foreign files
        raise InvalidInputError(f"{path}: not a weights-only resume point ({type(exc).__name__}: {exc})") from None
    if not isinstance(payload, dict) or payload.get("format") != _STATE_FORMAT or payload.get("version") != 1:
        raise InvalidInputError(f"{path}: not a {_STATE_FORMAT} file (version 1)")
    try:
        model.set_parameters(payload["params"], exact_match=True, device="cpu")
        model.num_timesteps = int(payload["num_timesteps"])
        model._n_updates = int(payload["n_updates"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise InvalidInputError(f"{path}: does not fit this run's model ({exc})") from None


def _callback(config: PPOConfig, out: Path, progress: bool, episodes_done: int) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class _Log(BaseCallback):
        """Episode rows to CSV as they end, a tqdm bar, the resume point every ``checkpoint_every`` steps."""

        def _on_training_start(self) -> None:
            self.returns = np.zeros(config.n_envs)
            self.episode = episodes_done
            self.last_save = self.num_timesteps
            new = not (out / EPISODES_CSV).exists()
            self.fh = open(out / EPISODES_CSV, "a", newline="", encoding="utf-8")
            self.writer = csv.writer(self.fh)
            if new:
                self.writer.writerow(_COLUMNS)
            self.bar = tqdm(total=config.total_steps, initial=self.num_timesteps, desc="PPO", unit="step",
                            disable=not progress)  # fmt: skip

        def _on_step(self) -> bool:
            self.returns += self.locals["rewards"]
            for i in np.flatnonzero(self.locals["dones"]):
                info = self.locals["infos"][i]
                self.episode += 1
                dt = info.get("decision_time")
                dt = None if dt is None or not np.isfinite(dt) else round(float(dt), 2)
                self.writer.writerow([self.num_timesteps, self.episode, int(info["outcome"] == info["preferred_box"]),
                                      info["outcome"], round(float(self.returns[i]), 4), dt,
                                      int(info["TimeLimit.truncated"])])  # fmt: skip
                self.returns[i] = 0.0
            self.fh.flush()
            self.bar.update(config.n_envs)
            if self.num_timesteps - self.last_save >= config.checkpoint_every:
                _save_state(self.model, out / STATE_MODEL)
                self.last_save = self.num_timesteps
            return True

        def _on_training_end(self) -> None:
            self.bar.close()
            self.fh.close()

    return _Log()


def train_ppo(
    config: PPOConfig, out: str | Path, *, resume: bool = False, progress: bool = True, env_workers: int = 1
) -> dict[str, Any]:
    """Train PPO on the native vector game; write the policy, the episode log, the curves and a record.

    The run is seeded. ``resume`` continues from ``OUT/ppo_state.pt`` (saved every ``checkpoint_every``
    steps; the episode log is cut back to that point) with the same settings: the policy and optimiser
    continue exactly, the games start new episodes, so a resumed run is not bit-identical to an unbroken one.

    Args:
        config: Settings.
        out: Output folder: ``ppo_game.json`` + ``ppo_game.pt`` (the policy in the safe format,
            ``--policy ppo:OUT/ppo_game.json``), ``ppo_game.zip`` (SB3's own file of it), ``ppo_state.pt``
            (the resume point, weights only), ``episodes.csv``, ``ppo_curves.png``, ``ppo_record.json``, and
            with a teacher ``imitation.json`` / ``.pt`` / ``.zip`` (the policy before PPO).
        resume: Continue an interrupted run in ``out``.
        progress: Show a tqdm bar.
        env_workers: Processes the games are spread over (the native vector env's ``n_workers``, at most
            ``config.n_envs``; the same games, so the same run: not part of the settings).

    Returns:
        The record written to ``ppo_record.json``.

    Raises:
        InvalidInputError: ``out`` holds a run with other settings (resume) or any run (no resume).
    """
    import torch
    from stable_baselines3 import PPO

    from envs.saved_policy import save_sb3_policy
    from envs.training import GameFeatures

    from perception.io import prepare_output_dir, write_text
    from seamless_sim.errors import InvalidInputError

    out = prepare_output_dir(out)
    record_path = out / "ppo_record.json"
    settings = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(config).items()}
    episodes_done = 0
    if resume and (out / STATE_MODEL).is_file():
        saved = json.loads(record_path.read_text())["config"] if record_path.is_file() else None
        if saved != settings:
            raise InvalidInputError(f"{out} holds a PPO run with other settings; resume with the same ones")
    elif any((out / f).exists() for f in (STATE_MODEL, FINAL_MODEL, EPISODES_CSV)):
        if not resume:
            raise InvalidInputError(f"{out} already holds a PPO run; pass --resume to continue it, or another --out")
    torch.set_num_threads(1)  # small MLPs: threads cost more than they give on shared cores
    venv = _vec_env(config, env_workers)
    try:  # the games' worker processes end with the run, also when it fails or is interrupted
        venv.seed(config.seed)
        t0 = time.perf_counter()
        imitation = None
        model = PPO("MultiInputPolicy", venv, n_steps=config.n_steps, batch_size=config.batch_size,
                    n_epochs=config.n_epochs, learning_rate=config.learning_rate, gamma=config.gamma,
                    gae_lambda=config.gae_lambda, ent_coef=config.ent_coef, seed=config.seed, device="cpu",
                    policy_kwargs={"net_arch": list(config.net_arch), "features_extractor_class": GameFeatures},
                    verbose=0)  # fmt: skip
        if resume and (out / STATE_MODEL).is_file():
            _load_state(model, out / STATE_MODEL)
            episodes_done = _truncate_log(out / EPISODES_CSV, model.num_timesteps)
            imitation = json.loads(record_path.read_text()).get("imitation")
        else:
            write_text(record_path, json.dumps({"config": settings}, indent=2) + "\n")
            if config.teacher_threshold is not None:
                imitation = _imitate(model, _teacher_steps(config, venv, progress), config, progress)
                imitation["wall_s"] = time.perf_counter() - t0
                _save_model(model, out / IMITATION_MODEL)
                _save_state(model, out / STATE_MODEL)  # a resume starts after imitation
                save_sb3_policy(model, out / IMITATION_POLICY)
                write_text(record_path, json.dumps({"config": settings, "imitation": imitation}, indent=2) + "\n")
        remaining = config.total_steps - model.num_timesteps
        if remaining > 0:
            model.learn(remaining, callback=_callback(config, out, progress, episodes_done), reset_num_timesteps=False)
        wall = time.perf_counter() - t0
    finally:
        venv.close()
    _save_model(model, out / FINAL_MODEL)
    _save_state(model, out / STATE_MODEL)  # the final policy is also the resume point
    save_sb3_policy(model, out / FINAL_POLICY)
    rows = _read_log(out / EPISODES_CSV)
    plot_curves(rows, out / "ppo_curves.png")
    tail = rows[-200:]
    record = {
        "config": settings,
        "timesteps": int(model.num_timesteps),
        "episodes": len(rows),
        "wall_s_this_call": wall,
        "imitation": imitation,
        "last_200_episodes": {
            "success_rate": float(np.mean([r["success"] for r in tail])) if tail else None,
            "decision_time_mean_s": _mean([r["decision_time"] for r in tail]),
        },
        "torch": torch.__version__,
    }
    write_text(record_path, json.dumps(record, indent=2) + "\n")
    return record


def _mean(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def _read_log(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            rows.append({
                "timesteps": int(row["timesteps"]),
                "success": int(row["success"]),
                "return": float(row["return"]),
                "decision_time": float(row["decision_time"]) if row["decision_time"] else None,
            })  # fmt: skip
    return rows


def _truncate_log(path: Path, timesteps: int) -> int:
    """Drop the logged episodes after the checkpoint's step count; returns how many stay."""
    from perception.io import write_text

    if not path.is_file():
        return 0
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    keep = [lines[0]] + [ln for ln in lines[1:] if ln.strip() and int(ln.split(",")[0]) <= timesteps]
    write_text(path, "".join(keep))
    return len(keep) - 1


def plot_curves(rows: list[dict[str, Any]], path: str | Path, window: int = 100) -> Path:
    """Rolling success rate, return and decision time of the training episodes against the steps (PNG).

    Grey dots are single episodes; the line is the mean of the last ``window`` episodes, with its 95 %
    interval as a band from 10 episodes on (Wilson for the success rate, Student t for the others). The
    success axis spans 0-100 %.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from envs.rollout import wilson_interval
    from perception.io import atomic_write
    from seamless_sim.stats import t_ppf

    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.0))
    panels = (("success", "success (ball in the preferred box) [%]", 100.0),
              ("return", "episode return", 1.0), ("decision_time", "decision time [s]", 1.0))  # fmt: skip
    k = min(window, len(rows)) if rows else window
    if rows:
        t = np.array([r["timesteps"] for r in rows])
        for ax, (key, label, scale) in zip(axes, panels, strict=True):
            v = np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)
            mean, lo, hi = (np.full(len(v), np.nan) for _ in range(3))
            for i in range(len(v)):
                w = v[max(0, i - k + 1) : i + 1]
                w = w[np.isfinite(w)]
                if len(w) == 0:
                    continue
                mean[i] = w.mean()
                if len(w) < 10:  # no interval over fewer than 10 episodes
                    continue
                if key == "success":
                    lo[i], hi[i] = wilson_interval(int(w.sum()), len(w))
                else:
                    half = t_ppf(0.975, len(w) - 1) * w.std(ddof=1) / np.sqrt(len(w))
                    lo[i], hi[i] = mean[i] - half, mean[i] + half
            ax.plot(t, scale * v, ".", ms=2, alpha=0.25, color="0.5", label="one training episode")
            ax.fill_between(t, scale * lo, scale * hi, alpha=0.25, color="tab:blue", lw=0,
                            label="95 % interval of the mean")  # fmt: skip
            ax.plot(t, scale * mean, lw=2, color="tab:blue", label=f"mean of the last {k} episodes")
            ax.set_xlabel("environment steps (PPO)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[0].set_ylim(-3, 103)
        axes[0].legend(fontsize=7, loc="lower right", framealpha=0.95)
    fig.suptitle(f"PPO training episodes: rolling means over {k} episodes", fontsize=10)
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)
    return Path(path)
