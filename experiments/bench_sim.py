"""Simulation speed of the twin: bare arm model, full twin with servos, batched rollouts on all cores.

Prints steps/second and the real-time factor of
  (a) the robot model with plain torque motors and no servo logic, replaying the torques (b) produced,
  (b) the same model with the PID servos (MuJoCo dcmotor controllers, native stepping), single thread,
  (b') the whole scene (robot + table, boxes, ball) with servos,
  (r) reference: model (a) with the PID loop in Python around every mj_step,
  (c) N copies of the scene stepped by mujoco.rollout with 1 thread and with all cores,
and the ratios (b)/(a) and (c, all cores)/(c, 1 thread). Results also go to --out as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from seamless_sim import assets, model, servo, tuning


def _commands(m: mujoco.MjModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth random joint targets (n, nu) in the middle 60 % of each joint's range."""
    jnt = m.actuator_trnid[:, 0]
    lo, hi = m.jnt_range[jnt, 0], m.jnt_range[jnt, 1]
    lo, hi = lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo)
    knots = rng.uniform(lo, hi, size=(n // 500 + 2, m.nu))
    t = np.arange(n) / 500.0
    k = t.astype(int)
    s = (t - k)[:, None]
    return knots[k] * (1 - s) + knots[k + 1] * s


def time_loop(m: mujoco.MjModel, ctrl: np.ndarray, substeps: int, python_pid: bool = False) -> float:
    """Steps per second of a single MjData driven at 1 / substeps of the physics rate."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    n = ctrl.shape[0]
    if python_pid:  # the STM32 loop written in Python: what native stepping avoids
        g = tuning.tuned_gains()
        cls = [servo.servo_class(m.actuator(a).name) for a in range(m.nu)]
        kp = np.array([g[c].kp for c in cls])
        ki = np.array([g[c].ki for c in cls])
        kd = np.array([g[c].kd for c in cls])
        imax = np.array([g[c].imax for c in cls])
        lim = m.actuator_forcerange[:, 1]
        qadr = m.jnt_qposadr[m.actuator_trnid[:, 0]]
        dadr = m.jnt_dofadr[m.actuator_trnid[:, 0]]
        integral = np.zeros(m.nu)
        dt = m.opt.timestep
        t0 = time.perf_counter()
        for i in range(n):
            target = ctrl[i // substeps * substeps]
            err = target - d.qpos[qadr]
            integral = np.clip(integral + err * dt, -imax, imax)
            d.ctrl[:] = np.clip(kp * err + ki * integral - kd * d.qvel[dadr], -lim, lim)
            mujoco.mj_step(m, d)
        return n / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    for i in range(0, n, substeps):
        d.ctrl[:] = ctrl[i]
        mujoco.mj_step(m, d, nstep=substeps)
    return n / (time.perf_counter() - t0)


def servo_torques(m_servo: mujoco.MjModel, targets: np.ndarray, substeps: int) -> np.ndarray:
    """Mean actuator torque per control period while the servo model tracks ``targets`` (replayed by (a))."""
    d = mujoco.MjData(m_servo)
    mujoco.mj_resetDataKeyframe(m_servo, d, 0)
    out = np.zeros_like(targets)
    for i in range(0, targets.shape[0], substeps):
        d.ctrl[:] = targets[i]
        acc = np.zeros(m_servo.nu)
        for _ in range(substeps):
            mujoco.mj_step(m_servo, d)
            acc += d.actuator_force
        out[i : i + substeps] = acc / substeps
    return out


def time_rollout(m: mujoco.MjModel, n_copies: int, n_steps: int, nthread: int, rng: np.random.Generator) -> float:
    """Total steps per second of ``n_copies`` scenes stepped by mujoco.rollout."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    x0 = np.tile(x0, (n_copies, 1))
    ctrl = np.stack([_commands(m, n_steps, rng) for _ in range(n_copies)])
    datas = [mujoco.MjData(m) for _ in range(max(nthread, 1))]
    with rollout.Rollout(nthread=nthread) as r:
        r.rollout([m] * n_copies, datas, x0, ctrl)  # warm-up
        t0 = time.perf_counter()
        r.rollout([m] * n_copies, datas, x0, ctrl)
        return n_copies * n_steps / (time.perf_counter() - t0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000, help="physics steps per single-thread measurement")
    parser.add_argument("--copies", type=int, default=32, help="scenes in the batched rollout")
    parser.add_argument("--rollout-steps", type=int, default=2000, help="steps per copy in the batched rollout")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "bench_sim.json")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    bare = mujoco.MjModel.from_xml_string(model.robot_mjcf(servos=False))
    twin = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
    scene = mujoco.MjModel.from_xml_path(str(assets.SCENE_XML))
    dt = twin.opt.timestep
    substeps = 10  # 100 Hz host commands over the 1 kHz servo loop
    targets = _commands(twin, args.steps, rng)
    torque = servo_torques(twin, targets, substeps)  # (a) moves like (b), without the servo logic
    scene_targets = _commands(scene, args.steps, rng)

    def best(fn):
        return max(fn() for _ in range(args.repeats))

    res = {
        "a_bare_steps_per_s": best(lambda: time_loop(bare, torque, substeps)),
        "b_twin_steps_per_s": best(lambda: time_loop(twin, targets, substeps)),
        "b_scene_steps_per_s": best(lambda: time_loop(scene, scene_targets, substeps)),
        "r_python_pid_steps_per_s": best(lambda: time_loop(bare, targets, substeps, python_pid=True)),
    }
    cores = os.cpu_count() or 1
    res["c_rollout_1_thread_steps_per_s"] = best(lambda: time_rollout(scene, args.copies, args.rollout_steps, 1, rng))
    res[f"c_rollout_{cores}_threads_steps_per_s"] = best(
        lambda: time_rollout(scene, args.copies, args.rollout_steps, cores, rng)
    )
    res["ratio_b_over_a"] = res["b_twin_steps_per_s"] / res["a_bare_steps_per_s"]
    res["ratio_python_pid_over_a"] = res["r_python_pid_steps_per_s"] / res["a_bare_steps_per_s"]
    res["ratio_rollout_all_cores_over_1"] = (
        res[f"c_rollout_{cores}_threads_steps_per_s"] / res["c_rollout_1_thread_steps_per_s"]
    )
    print(f"machine: {platform.processor() or platform.machine()}, {cores} cores, mujoco {mujoco.__version__}")
    print(f"physics timestep {dt * 1e3:.1f} ms (servo loop {1 / dt:.0f} Hz), host commands every {substeps} steps")
    for key, label in (
        ("a_bare_steps_per_s", "(a)  bare arm model, torque motors, no servos"),
        ("b_twin_steps_per_s", "(b)  twin with PID servos (native), 1 thread"),
        ("b_scene_steps_per_s", "(b') full scene with servos, 1 thread"),
        ("r_python_pid_steps_per_s", "(r)  reference: PID in Python per step"),
        ("c_rollout_1_thread_steps_per_s", f"(c)  rollout of {args.copies} scenes, 1 thread"),
        (f"c_rollout_{cores}_threads_steps_per_s", f"(c)  rollout of {args.copies} scenes, {cores} threads"),
    ):
        print(f"{label:<50} {res[key]:>11,.0f} steps/s   real-time x{res[key] * dt:>7.1f}")
    print(f"ratio (b)/(a) servo overhead:          {res['ratio_b_over_a']:.3f}   (target >= 0.8)")
    print(f"ratio (r)/(a) Python PID:              {res['ratio_python_pid_over_a']:.3f}")
    print(f"ratio (c) {cores} threads / 1 thread:       {res['ratio_rollout_all_cores_over_1']:.3f}   (target >= 1.6)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    res["config"] = {**{k: str(v) for k, v in vars(args).items()}, "cores": cores, "mujoco": mujoco.__version__}
    args.out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
