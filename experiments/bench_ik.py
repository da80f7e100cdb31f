"""Benchmark of the neural IK: accuracy and speed of network, refinement and ikpy on held-out poses."""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import time
from pathlib import Path

import numpy as np

from seamless_sim import kinematics, robot
from seamless_sim.ik import data as ikdata
from seamless_sim.ik.model import default_weights_path
from seamless_sim.ik.solver import Solver, rank_hypotheses

log = logging.getLogger("bench_ik")


def ikpy_chain():
    """An ikpy chain of the left arm from the same modified-DH table (benchmark-only dependency)."""
    from ikpy.chain import Chain
    from ikpy.link import DHLink, OriginLink, URDFLink

    lim = robot.arm_limits("left")
    links = [OriginLink()]
    for i, row in enumerate(robot.DH_TABLE[:6]):
        links.append(DHLink(f"q{i + 1}", d=row.d, a=row.a, alpha=row.alpha, theta=row.theta_offset,
                            bounds=tuple(lim[i]), convention="modified"))
    hand = robot.DH_TABLE[6]
    links.append(URDFLink("hand", origin_translation=[hand.a, 0.0, 0.0], origin_orientation=[0.0, 0.0, 0.0],
                          joint_type="fixed"))
    return Chain(links, active_links_mask=[False] + [True] * 6 + [False], name="seamless_left")


def stats(pos_err: np.ndarray, rot_err: np.ndarray | None) -> dict[str, float]:
    """Median / 95th / max position error in [mm] and orientation error in [deg], share within 1 mm/1 deg."""
    out = {
        "pos_mm_median": float(np.median(pos_err) * 1e3),
        "pos_mm_p95": float(np.percentile(pos_err, 95) * 1e3),
        "pos_mm_max": float(pos_err.max() * 1e3),
    }
    ok = pos_err <= 1e-3
    if rot_err is not None:
        out |= {
            "rot_deg_median": float(np.degrees(np.median(rot_err))),
            "rot_deg_p95": float(np.degrees(np.percentile(rot_err, 95))),
            "rot_deg_max": float(np.degrees(rot_err.max())),
        }
        ok &= rot_err <= math.radians(1.0)
    out["within_1mm_1deg_pct"] = float(ok.mean() * 100)
    return out


def fmt(name: str, s: dict[str, float]) -> str:
    """One table row."""
    rot = (
        f"{s['rot_deg_median']:10.2e} {s['rot_deg_p95']:10.2e} {s['rot_deg_max']:10.3g}"
        if "rot_deg_median" in s else f"{'-':>10} {'-':>10} {'-':>10}"
    )
    return (f"{name:<34} {s['pos_mm_median']:10.2e} {s['pos_mm_p95']:10.2e} {s['pos_mm_max']:10.3g} {rot} "
            f"{s['within_1mm_1deg_pct']:8.2f}")


def timed(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls in [s]."""
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def plot_workspace(path: Path, pos_robot: np.ndarray, err_net: np.ndarray,
                   err_ref: np.ndarray, ok: np.ndarray) -> None:
    """Plot the position error per workspace cell (robot frame), side and top views.

    Network alone: median per cell; network + refinement: worst per cell, so that slow corners show.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), constrained_layout=True)
    panels = [(err_net, "network alone", (-1, 2), np.median, "median"),
              (err_ref, "network + refinement", (-8, 0), np.max, "max")]
    views = [(0, 2, "x forward [m]", "z up [m]"), (0, 1, "x forward [m]", "y left [m]")]
    for col, (err, title, (vmin, vmax), reduce, rname) in enumerate(panels):
        c = np.log10(np.maximum(err * 1e3, 1e-9))
        for row, (i, j, xl, yl) in enumerate(views):
            ax = axes[row, col]
            hb = ax.hexbin(pos_robot[:, i], pos_robot[:, j], C=c, reduce_C_function=reduce, gridsize=28,
                           cmap="viridis", vmin=vmin, vmax=vmax, mincnt=1)
            if col and (~ok).any():
                ax.scatter(pos_robot[~ok, i], pos_robot[~ok, j], s=30, facecolors="none", edgecolors="r",
                           label=f"not within 1 mm / 1 deg ({(~ok).sum()})")
                ax.legend(loc="lower right", fontsize=8)
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
            ax.set_aspect("equal")
            ax.set_title(f"left hand targets: {title}")
            fig.colorbar(hb, ax=ax, label=f"{rname} per cell of log10 position error [mm]")
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main() -> int:
    """Run the benchmark and write results.json and ik_error_workspace.png to --out."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=4242, help="seed of the held-out targets (training: 0)")
    parser.add_argument("--n", type=int, default=10_000, help="held-out reachable targets")
    parser.add_argument("--n-ikpy", type=int, default=200, help="targets also solved by ikpy (slow)")
    parser.add_argument("--n-batch1", type=int, default=300, help="targets solved one at a time for timing")
    parser.add_argument("--batch", type=int, default=4096, help="batch size for the batched timing")
    parser.add_argument("--repeat", type=int, default=3, help="timing repeats (best is reported)")
    parser.add_argument("--gesture-fraction", type=float, default=0.5,
                        help="share of targets in front of the chest")
    parser.add_argument("--weights", default=str(default_weights_path("left")), help="IK checkpoint")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_ik"),
                        help="output folder")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    solver = Solver(args.weights)
    rng = np.random.default_rng(args.seed)
    data = ikdata.sample_dataset(args.n, rng, "left", args.gesture_fraction, args.seed)
    pos, rot = data.pos, data.rot
    res: dict = {
        "config": vars(args),
        "train_meta": solver.network.meta.get("train", {}),
        "machine": {"cpu_count": os.cpu_count(), "load_average_at_start": os.getloadavg()},
    }

    # --- accuracy ---------------------------------------------------------------------------------------
    cand = solver.network.predict(pos, rot)
    order, pe_net, re_net = rank_hypotheses(cand, pos, rot)
    res["network_alone"] = stats(pe_net[:, 0], re_net[:, 0])
    res["network_alone_head_usage"] = np.bincount(order[:, 0], minlength=cand.shape[1]).tolist()
    full = solver.solve("left", pos, rot)
    res["network_refined"] = stats(full.pos_err, full.rot_err)
    res["network_refined"]["starts_histogram"] = np.bincount(full.n_starts).tolist()
    res["network_refined"]["reached_pct"] = float(full.reached.mean() * 100)
    nonet = Solver(network=False)
    plain = nonet.solve("left", pos, rot)
    res["refinement_without_network"] = stats(plain.pos_err, plain.rot_err)
    res["refinement_without_network"]["starts_histogram"] = np.bincount(plain.n_starts).tolist()
    cand_p = solver.network.predict(pos, None)
    _, pe_netp, _ = rank_hypotheses(cand_p, pos, None)
    res["position_network_alone"] = stats(pe_netp[:, 0], None)
    posonly = solver.solve("left", pos)
    res["position_refined"] = stats(posonly.pos_err, None)
    # Gesture use: position targets with the previous configuration as seed (about 0.1 rad away).
    rng = np.random.default_rng(args.seed + 1)
    lim = robot.arm_limits("left")
    seeds = np.clip(data.q + rng.normal(scale=0.1, size=data.q.shape), lim[:, 0], lim[:, 1])
    seeded = solver.solve("left", pos, q_seed=seeds)
    res["position_refined_seeded"] = stats(seeded.pos_err, None)
    res["position_refined_seeded"]["mean_joint_move_from_seed_rad"] = float(
        np.linalg.norm(seeded.q - seeds, axis=1).mean())

    # --- ikpy on a subset ---------------------------------------------------------------------------------
    chain = ikpy_chain()
    k = min(args.n_ikpy, args.n)
    q_chk = np.concatenate([[0.0], data.q[0], [0.0]])
    assert np.allclose(chain.forward_kinematics(q_chk), kinematics.fk("left", data.q[0]), atol=1e-12)
    q_ikpy = np.zeros((k, 6))
    t = time.perf_counter()
    for i in range(k):
        target = np.eye(4)
        target[:3, :3], target[:3, 3] = rot[i], pos[i]
        q_ikpy[i] = chain.inverse_kinematics_frame(target, orientation_mode="all")[1:7]
    t_ikpy = time.perf_counter() - t
    T = kinematics.fk("left", q_ikpy)
    res["ikpy_subset"] = stats(np.linalg.norm(T[:, :3, 3] - pos[:k], axis=1),
                               kinematics.rotation_error(T[:, :3, :3], rot[:k]))
    res["ours_subset"] = stats(full.pos_err[:k], full.rot_err[:k])
    res["ikpy_solves_per_s"] = k / t_ikpy

    # --- speed ----------------------------------------------------------------------------------------------
    nb = min(args.n_batch1, args.n)
    t1 = timed(lambda: [solver.solve("left", pos[i], rot[i]) for i in range(nb)], 1)
    t1p = timed(lambda: [solver.solve("left", pos[i], q_seed=seeds[i]) for i in range(nb)], 1)
    B = min(args.batch, args.n)
    tb = timed(lambda: solver.solve("left", pos[:B], rot[:B]), args.repeat)
    tbp = timed(lambda: solver.solve("left", pos[:B], q_seed=seeds[:B]), args.repeat)
    tnet = timed(lambda: solver.network.predict(pos[:B], rot[:B]), args.repeat)
    tplain = timed(lambda: nonet.solve("left", pos[:B], rot[:B]), args.repeat)
    res["speed"] = {
        "full_batch1_per_s": nb / t1,
        f"full_batch{B}_per_s": B / tb,
        "position_seeded_batch1_per_s": nb / t1p,
        f"position_seeded_batch{B}_per_s": B / tbp,
        f"network_forward_batch{B}_per_s": B / tnet,
        f"full_no_network_batch{B}_per_s": B / tplain,
        "ikpy_per_s": res["ikpy_solves_per_s"],
        f"ratio_full_batch{B}_vs_ikpy": (B / tb) / res["ikpy_solves_per_s"],
        "ratio_full_batch1_vs_ikpy": (nb / t1) / res["ikpy_solves_per_s"],
    }

    # --- report -------------------------------------------------------------------------------------------
    head = (f"{'':<34} {'pos med':>10} {'pos p95':>10} {'pos max':>10} {'rot med':>10} {'rot p95':>10} "
            f"{'rot max':>10} {'<=1mm,1d':>8}\n{'':<34} {'[mm]':>10} {'[mm]':>10} {'[mm]':>10} {'[deg]':>10} "
            f"{'[deg]':>10} {'[deg]':>10} {'[%]':>8}")
    lines = [
        f"IK benchmark: {args.n} held-out reachable left-arm poses (seed {args.seed}, "
        f"{args.gesture_fraction:.0%} in the gesture workspace), weights {args.weights}",
        head,
        fmt("network alone (best head by FK)", res["network_alone"]),
        fmt("network + refinement", res["network_refined"]),
        fmt("refinement only (no network)", res["refinement_without_network"]),
        fmt("position-only: network alone", res["position_network_alone"]),
        fmt("position-only: + refinement", res["position_refined"]),
        fmt("position-only, seeded", res["position_refined_seeded"]),
        f"ikpy {chain.name} on the first {k} poses (orientation_mode='all', default start):",
        fmt(f"  ikpy ({k})", res["ikpy_subset"]),
        fmt(f"  ours ({k})", res["ours_subset"]),
        f"starts per target (network + refinement): {res['network_refined']['starts_histogram']}",
        f"starts per target (no network):           {res['refinement_without_network']['starts_histogram']}",
        f"speed [solves/s] ({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end; best of "
        f"{args.repeat}):",
        *(f"  {k_:<36} {v:10.4g}" for k_, v in res["speed"].items()),
    ]
    report = "\n".join(lines)
    print(report)
    (out / "report.txt").write_text(report + "\n")
    (out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    T_rb = robot.transform_base_to_robot("left")
    pos_robot = pos @ T_rb[:3, :3].T + T_rb[:3, 3]
    ok = (full.pos_err <= 1e-3) & (full.rot_err <= math.radians(1))
    plot_workspace(out / "ik_error_workspace.png", pos_robot, pe_net[:, 0], full.pos_err, ok)
    log.info("wrote %s", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
