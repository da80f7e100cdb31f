"""Training of the IK network: winner-takes-all regression of joint angles from sampled FK poses."""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError
from seamless_sim.ik import data as ikdata
from seamless_sim.ik.model import IKNetwork, NetConfig, build_module, encode_pose
from seamless_sim.ik.solver import rank_hypotheses

__all__ = ["TrainConfig", "evaluate_network", "train_network"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainConfig:
    """Training settings.

    Attributes:
        n_samples: Training poses sampled (joint angles -> FK).
        gesture_fraction: Share of them with the hand in the gesture workspace (``data.GESTURE_WORKSPACE``).
        steps: Adam steps.
        batch: Mini-batch size.
        lr: Peak learning rate of the one-cycle schedule.
        position_only_fraction: Share of each batch whose orientation input is hidden (flag 0), so that the
            same network proposes starts for position-only targets.
        wta_mix: Weight of the mean over heads added to the winner-takes-all minimum, so that no head
            starves (relaxed winner-takes-all).
        seed: Seed of the data sampling, the weight initialisation and the batch order.
        n_val: Held-out poses (own seed) for the error report stored in the checkpoint.
        threads: Torch intra-op threads (the machine has 2 cores).
    """

    n_samples: int = 1_500_000
    gesture_fraction: float = 0.5
    steps: int = 12_000
    batch: int = 2048
    lr: float = 2e-3
    position_only_fraction: float = 0.3
    wta_mix: float = 0.05
    seed: int = 0
    n_val: int = 5000
    threads: int = 2

    def __post_init__(self) -> None:
        if min(self.n_samples, self.steps, self.batch, self.n_val, self.threads) < 1 or not self.lr > 0:
            raise InvalidInputError(f"training sizes and learning rate must be positive: {self}")
        if not (0 <= self.gesture_fraction <= 1 and 0 <= self.position_only_fraction <= 1):
            raise InvalidInputError(f"fractions must lie in [0, 1]: {self}")


def evaluate_network(network: IKNetwork, data: ikdata.IKDataset) -> dict[str, float]:
    """Hand error of the network alone: per pose, the head whose FK lands closest (cost as in the solver).

    Args:
        network: Inference network (left arm).
        data: Held-out left-arm poses.

    Returns:
        Median / 95th percentile position error in [mm] and orientation error in [deg], full-pose input,
        and median position error in [mm] with the orientation hidden.
    """
    out: dict[str, float] = {}
    for name, rot in (("pose", data.rot), ("position", None)):
        cand = network.predict(data.pos, rot)
        _, pos_err, rot_err = rank_hypotheses(cand, data.pos, rot)
        out[f"{name}_pos_mm_median"] = float(np.median(pos_err[:, 0]) * 1e3)
        out[f"{name}_pos_mm_p95"] = float(np.percentile(pos_err[:, 0], 95) * 1e3)
        if rot is not None:
            out[f"{name}_rot_deg_median"] = float(np.degrees(np.median(rot_err[:, 0])))
            out[f"{name}_rot_deg_p95"] = float(np.degrees(np.percentile(rot_err[:, 0], 95)))
    return out


def train_network(
    config: TrainConfig = TrainConfig(),
    net_config: NetConfig = NetConfig(),
    dataset: ikdata.IKDataset | None = None,
    progress: bool = True,
):
    """Train a left-arm IK network.

    Loss per sample: for each head, the squared error of its (sin, cos) pairs against those of the sampled
    joint angles, summed over joints; the loss is the smallest head error plus ``wta_mix`` times the mean,
    so each head specialises on the solution branch it is closest to instead of averaging branches.

    Args:
        config: Training settings (seeded: the same config gives the same weights on the same machine).
        net_config: Network shape.
        dataset: Left-arm training data; None samples ``config.n_samples`` with ``config.seed``.
        progress: Show a tqdm progress bar.

    Returns:
        ``(module, network, meta)``: the torch module, its numpy inference copy and a JSON-like record of the
        run (settings, timing, validation errors).
    """
    import torch
    from tqdm import tqdm

    t0 = time.perf_counter()
    seeds = np.random.SeedSequence(config.seed).spawn(3)
    if dataset is None:
        dataset = ikdata.sample_dataset(
            config.n_samples, np.random.default_rng(seeds[0]), "left", config.gesture_fraction, config.seed
        )
    if dataset.arm != "left":
        raise InvalidInputError(f"the IK network is trained on the left arm, got a {dataset.arm!r} dataset")
    n = len(dataset)
    x_all = torch.from_numpy(encode_pose(dataset.pos, dataset.rot, net_config))
    y_all = torch.from_numpy(np.stack([np.sin(dataset.q), np.cos(dataset.q)], -1).astype(np.float32))
    t_data = time.perf_counter() - t0

    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    gen = torch.Generator().manual_seed(int(seeds[1].generate_state(1)[0]))
    with torch.random.fork_rng():  # seed the initialisation without touching the caller's global state
        torch.manual_seed(int(seeds[2].generate_state(1)[0]))
        module = build_module(net_config)
    opt = torch.optim.Adam(module.parameters(), lr=config.lr / 10)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=config.lr, total_steps=config.steps)
    heads = net_config.heads
    losses = []
    try:
        bar = tqdm(range(config.steps), desc="train-ik", unit="step", disable=not progress, mininterval=1.0)
        for step in bar:
            idx = torch.randint(0, n, (config.batch,), generator=gen)
            x, y = x_all[idx], y_all[idx]
            hide = torch.rand(config.batch, generator=gen) < config.position_only_fraction
            x[hide, 3:] = 0.0  # indexing copied x: the stored features stay intact
            err = ((module(x).view(-1, heads, 6, 2) - y[:, None]) ** 2).sum((-1, -2))
            loss = (err.min(dim=1).values + config.wta_mix * err.mean(dim=1)).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            losses.append(loss.item())
            if step % 200 == 0:
                bar.set_postfix(loss=f"{np.mean(losses[-200:]):.4f}")
    finally:
        torch.set_num_threads(threads)
    t_train = time.perf_counter() - t0 - t_data

    state = module.state_dict()
    weights = [
        (state[f"{2 * i}.weight"].numpy().copy(), state[f"{2 * i}.bias"].numpy().copy())
        for i in range(net_config.layers + 1)
    ]
    meta = {
        "train": asdict(config),
        "arm": "left",
        "limits_left": robot.arm_limits("left").tolist(),
        "dh": [list(asdict(r).values()) for r in robot.DH_TABLE],
        "final_loss": float(np.mean(losses[-200:])),
        "data_seconds": round(t_data, 1),
        "train_seconds": round(t_train, 1),
    }
    network = IKNetwork(weights, net_config, meta)
    val = ikdata.sample_dataset(config.n_val, np.random.default_rng(config.seed + 10_007), "left", 0.5)
    meta["validation"] = evaluate_network(network, val)
    log.info("IK network trained in %.0f s (+%.0f s data): %s", t_train, t_data, meta["validation"])
    return module, network, meta
