"""The native vector env (envs.vector): Gymnasium's VectorEnv API, autoreset as SyncVectorEnv, bit-identical games."""

from __future__ import annotations

import os
import signal

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import envs
from envs.physics import CpuPhysics, control_start_times
from envs.vector import GuessingGameJointVectorEnv, GuessingGameVectorEnv

_GAME = "Seamless/GuessingGame-v0"
_JOINT = "Seamless/GuessingGameJoint-v0"
_SHORT = envs.GameConfig(max_game_time=3.0)  # 6 steps of 0.5 s: several autoresets in a short test


def same(x, y) -> bool:
    """Exact equality of nested observations / infos (NaN equals NaN, dtypes must agree)."""
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)):
        return type(x) is type(y) and len(x) == len(y) and all(same(a, b) for a, b in zip(x, y, strict=True))
    if isinstance(x, np.ndarray):
        if not (isinstance(y, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape):
            return False
        if x.dtype.kind == "f":
            return bool(np.array_equal(x, y, equal_nan=True))
        if x.dtype == object:
            return all(same(a, b) for a, b in zip(x.ravel(), y.ravel(), strict=True))
        return bool(np.array_equal(x, y))
    if isinstance(x, float) and np.isnan(x):
        return isinstance(y, float) and np.isnan(y)
    return type(x) is type(y) and x == y


def same_as_sub_env(batched: dict, i: int, single: dict) -> bool:
    """Sub-env ``i``'s entries of a batched observation equal a single env's observation exactly."""
    return batched.keys() == single.keys() and all(
        np.array_equal(np.asarray(batched[k][i]), np.asarray(single[k])) for k in single
    )


def _actions(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    # Mostly hover moves; now and then a release, so that some games terminate and others truncate.
    return rng.integers(0, 3, n) if k % 4 == 3 else rng.integers(0, 2, n)


@pytest.mark.parametrize("env_id, cls", [(_GAME, GuessingGameVectorEnv), (_JOINT, GuessingGameJointVectorEnv)])
def test_make_vec_builds_the_native_env(env_id, cls):
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", face_images=False)
    try:
        assert type(venv) is cls
        assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        single = gym.make(env_id, face_images=False)
        assert venv.single_observation_space == single.observation_space
        assert venv.single_action_space == single.action_space
        assert venv.observation_space == batch_space(single.observation_space, 2)
        assert venv.action_space == batch_space(single.action_space, 2)
        assert venv.max_episode_steps == single.spec.max_episode_steps
        single.close()
    finally:
        venv.close()


@pytest.mark.parametrize("mode, n_workers, context", [
    (AutoresetMode.NEXT_STEP, 1, "spawn"), (AutoresetMode.SAME_STEP, 1, "spawn"),
    (AutoresetMode.NEXT_STEP, 2, "spawn"), (AutoresetMode.SAME_STEP, 3, "forkserver"),
])  # fmt: skip
def test_matches_sync_vector_env(mode, n_workers, context):
    """Same seeds, same actions: the native env returns exactly what SyncVectorEnv of gym.make envs returns.

    With worker processes too (both start methods that are safe with torch): the games of each shard run in
    their own process, the results are the same.
    """
    kw = {"face_images": False, "config": _SHORT}
    native = gym.make_vec(_GAME, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                          n_workers=n_workers, worker_context=context, **kw)  # fmt: skip
    sync = gym.make_vec(_GAME, num_envs=3, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kw)
    try:
        assert same(native.reset(seed=11), sync.reset(seed=11))
        rng = np.random.default_rng(0)
        ended = 0
        for k in range(16):
            a = _actions(rng, 3, k)
            out_n, out_s = native.step(a), sync.step(a)
            assert same(out_n, out_s), f"step {k}"
            ended += int((out_n[2] | out_n[3]).sum())
        assert ended >= 3  # autoresets happened
    finally:
        native.close()
        sync.close()


@pytest.mark.parametrize("n_workers", [1, 2])
def test_joint_env_matches_sync_vector_env(n_workers):
    kw = {"face_images": False, "config": envs.GameConfig(decision_period=0.1, max_game_time=0.6)}
    native = gym.make_vec(_JOINT, num_envs=2, vectorization_mode="vector_entry_point", n_workers=n_workers, **kw)
    sync = gym.make_vec(_JOINT, num_envs=2, vectorization_mode="sync", **kw)
    try:
        assert same(native.reset(seed=3), sync.reset(seed=3))
        rng = np.random.default_rng(1)
        for k in range(9):
            a = rng.uniform(-1, 1, (2, 15)).astype(np.float32)
            assert same(native.step(a), sync.step(a)), f"step {k}"
    finally:
        native.close()
        sync.close()


@pytest.mark.parametrize("n_workers", [1, 2])
def test_episode_i_equals_the_single_env_with_the_face_cnn(n_workers):
    """Sub-env i seeded with s + i plays gym.make's episode of seed s + i bit for bit (face images, CNN on).

    Also with the games in worker processes (one game per worker).
    """
    cfg = envs.GameConfig(max_game_time=4.0)
    native = gym.make_vec(_GAME, num_envs=2, vectorization_mode="vector_entry_point", config=cfg,
                          n_workers=n_workers)  # fmt: skip
    singles = [gym.make(_GAME, config=cfg) for _ in range(2)]
    try:
        out_n = native.reset(seed=20)
        outs = [e.reset(seed=20 + i) for i, e in enumerate(singles)]
        for i in range(2):
            assert same_as_sub_env(out_n[0], i, outs[i][0])
        for k in range(8):
            a = np.array([k // 3 % 2, (k // 2 + 1) % 2])
            obs, rew, term, trunc, _ = native.step(a)
            for i, e in enumerate(singles):
                o, r, te, tr, _ = e.step(int(a[i]))
                assert same_as_sub_env(obs, i, o), f"step {k}, env {i}"
                assert (rew[i], term[i], trunc[i]) == (r, te, tr)
        assert trunc.all()  # the whole episode was compared
        assert singles[0].unwrapped.estimator.n_steps > 10  # the face CNN was used for decided steps
    finally:
        native.close()
        for e in singles:
            e.close()


def test_batched_face_cnn_stays_close_to_per_env_calls():
    cfg = envs.GameConfig(max_game_time=4.0)
    runs = {}
    for batching in ("per_env", "batched"):
        venv = gym.make_vec(_GAME, num_envs=2, vectorization_mode="vector_entry_point", config=cfg,
                            face_batching=batching)  # fmt: skip
        venv.reset(seed=5)
        p = []
        for _ in range(8):
            obs, *_ = venv.step(np.array([0, 1]))
            assert venv.observation_space.contains(obs)
            p.append(obs["p_positive"].copy())
        venv.close()
        runs[batching] = np.array(p)
    np.testing.assert_allclose(runs["batched"], runs["per_env"], atol=1e-4)


def test_disabled_autoreset_and_reset_mask():
    venv = gym.make_vec(_GAME, num_envs=2, vectorization_mode="vector_entry_point", face_images=False,
                        config=envs.GameConfig(max_game_time=1.0), autoreset_mode="Disabled")  # fmt: skip
    try:
        venv.reset(seed=0)
        venv.step(np.array([0, 1]))
        *_, trunc, _ = venv.step(np.array([0, 1]))
        assert trunc.all()
        with pytest.raises(RuntimeError, match="reset_mask"):
            venv.step(np.array([0, 1]))
        obs, info = venv.reset(seed=[7, None], options={"reset_mask": np.array([True, False])})
        assert info["_preferred_box"].tolist() == [True, False]
        single = gym.make(_GAME, face_images=False, config=envs.GameConfig(max_game_time=1.0))
        o, _ = single.reset(seed=7)
        assert same_as_sub_env(obs, 0, o)
        single.close()
        with pytest.raises(RuntimeError, match="reset_mask"):
            venv.step(np.array([0, 1]))  # sub-env 1 still ended
    finally:
        venv.close()


def test_seeding_spaces_and_returned_data_not_reused():
    venv = gym.make_vec(_GAME, num_envs=2, vectorization_mode="vector_entry_point", face_images=False)
    try:
        obs1, _ = venv.reset(seed=9)
        assert venv.observation_space.contains(obs1)
        step1 = venv.step(np.array([0, 1]))
        obs1_again, _ = venv.reset(seed=9)
        assert same(obs1, obs1_again)
        assert same(step1, venv.step(np.array([0, 1])))
        obs2, *_ = venv.step(np.array([1, 0]))
        before = {k: v.copy() for k, v in obs2.items()}
        venv.step(np.array([0, 0]))
        assert same(obs2, before)  # a later step does not overwrite what an earlier step returned
    finally:
        venv.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"num_envs": 0}, "num_envs"),
    ({"num_envs": 2, "face_batching": "all"}, "face_batching"),
    ({"num_envs": 2, "autoreset_mode": "sometimes"}, "autoreset_mode"),
    ({"num_envs": 2, "n_threads": 0}, "n_threads"),
    ({"num_envs": 2, "n_workers": 3}, "n_workers"),
    ({"num_envs": 2, "n_workers": 0}, "n_workers"),
    ({"num_envs": 2, "n_workers": 2, "worker_context": "thread"}, "worker_context"),
    ({"num_envs": 2, "render_mode": "human"}, "render_mode"),
])  # fmt: skip
def test_bad_arguments_raise_one_line(kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        GuessingGameVectorEnv(face_images=False, **kwargs)
    assert "\n" not in str(err.value)


def test_step_before_reset_and_wrong_action_count_raise():
    venv = GuessingGameVectorEnv(2, face_images=False)
    try:
        with pytest.raises(RuntimeError, match="reset"):
            venv.step(np.array([0, 0]))
        venv.reset(seed=0)
        with pytest.raises(ValueError, match="action"):
            venv.step(np.array([0, 5]))
    finally:
        venv.close()


def test_next_step_autoreset_ignores_the_action():
    venv = GuessingGameVectorEnv(2, face_images=False, config=envs.GameConfig(max_game_time=0.5))
    try:
        venv.reset(seed=0)
        *_, trunc, _ = venv.step(np.array([0, 1]))
        assert trunc.all()
        obs, rew, term, trunc, info = venv.step(np.array([7, 7]))  # ignored: both sub-envs reset now
        assert not (term | trunc).any() and (rew == 0).all() and (obs["time"] == 0).all()
        with pytest.raises(ValueError, match="sub-env 0"):
            venv.step(np.array([7, 0]))
    finally:
        venv.close()


def test_threads_do_not_change_results():
    kw = {"face_images": False, "config": _SHORT}
    runs = []
    for n_threads in (1, 2):
        venv = GuessingGameVectorEnv(3, n_threads=n_threads, **kw)
        out = [venv.reset(seed=1)]
        for k in range(4):
            out.append(venv.step(np.array([k % 2, 1, 0])))
        venv.close()
        runs.append(out)
    assert same(runs[0], runs[1])


def test_control_start_times_follow_mujoco_time():
    m = mujoco.MjModel.from_xml_string("<mujoco><option timestep='0.002'/><worldbody><body><freejoint/>"
                                       "<geom size='0.1'/></body></worldbody></mujoco>")  # fmt: skip
    d = mujoco.MjData(m)
    d.time = 1.234
    times = control_start_times(d.time, m.opt.timestep, 5, 7)
    physics = CpuPhysics([(m, d)], 5)
    for t in times:
        assert t == d.time
        physics.step(np.zeros((1, 1, m.nu)))


def test_rollout_native_mode_gives_the_serial_episodes():
    from envs.rollout import EpisodeSpec, run_episodes

    specs = [EpisodeSpec(seed=s, env_kwargs={"face_images": False}) for s in (40, 41, 42)]
    serial = run_episodes(specs, mode="serial", progress=False)
    native = run_episodes(specs, mode="native", workers=2, progress=False)
    assert native == serial
    assert run_episodes(specs, mode="native", workers=3, processes=2, progress=False) == serial
    with pytest.raises(ValueError, match="mode='native'"):
        run_episodes(specs, mode="serial", processes=2, progress=False)


def test_mj_forward_leaves_the_warm_start_alone():
    """Why CpuPhysics may skip Twin.step's mj_forward between control periods: it changes no integrated state."""
    from seamless_sim import motions
    from seamless_sim.twin import Twin

    twin = Twin(timestep=0.002)
    twin.set_state(motions.gripped_state(0.09, 0.002))
    m, d = twin.model, twin.data
    mujoco.mj_step(m, d, nstep=50)
    before = twin.get_state()
    mujoco.mj_forward(m, d)
    assert np.array_equal(twin.get_state(), before)  # mjSTATE_INTEGRATION includes qacc_warmstart


def test_render_gives_one_frame_per_game():
    venv = gym.make_vec(_GAME, num_envs=2, vectorization_mode="vector_entry_point", face_images=False,
                        render_mode="rgb_array", width=32, height=24)  # fmt: skip
    try:
        venv.reset(seed=0)
        frames = venv.render()
        assert len(frames) == 2 and all(f.shape == (24, 32, 3) and f.dtype == np.uint8 for f in frames)
    finally:
        venv.close()


# ---------------------------------------------------------------------------------------------- worker processes


def test_workers_check_every_action_before_any_game_moves():
    """A refused action in the second worker's shard leaves the first worker's games where they were."""
    kw = {"face_images": False, "config": _SHORT}
    ref = GuessingGameVectorEnv(4, **kw)
    venv = GuessingGameVectorEnv(4, n_workers=2, **kw)
    try:
        ref.reset(seed=2)
        venv.reset(seed=2)
        with pytest.raises(ValueError, match="sub-env 3") as err:
            venv.step(np.array([0, 1, 0, 9]))
        assert "\n" not in str(err.value)
        for k in range(3):
            a = np.array([k % 2, 1, 0, 1])
            assert same(venv.step(a), ref.step(a)), f"step {k}"
    finally:
        venv.close()
        ref.close()


def test_workers_with_disabled_autoreset_and_a_reset_mask():
    cfg = envs.GameConfig(max_game_time=1.0)
    venv = GuessingGameVectorEnv(3, n_workers=2, face_images=False, config=cfg, autoreset_mode="Disabled")
    try:
        venv.reset(seed=0)
        venv.step(np.array([0, 1, 0]))
        *_, trunc, _ = venv.step(np.array([0, 1, 0]))
        assert trunc.all()
        with pytest.raises(RuntimeError, match="sub-env 0 has ended"):
            venv.step(np.array([0, 1, 0]))
        obs, info = venv.reset(seed=[None, None, 7], options={"reset_mask": np.array([False, False, True])})
        assert info["_preferred_box"].tolist() == [False, False, True]
        single = gym.make(_GAME, face_images=False, config=cfg)
        assert same_as_sub_env(obs, 2, single.reset(seed=7)[0])
        single.close()
        with pytest.raises(RuntimeError, match="sub-env 0 has ended"):
            venv.step(np.array([0, 1, 0]))
    finally:
        venv.close()


def test_worker_errors_are_clear():
    with pytest.raises(ValueError, match="obs_mode"):  # the env's own error, raised in the worker
        GuessingGameVectorEnv(2, n_workers=2, face_images=False, obs_mode="everything")
    venv = GuessingGameVectorEnv(2, n_workers=2, face_images=False, render_mode="rgb_array", width=32, height=24)
    try:
        with pytest.raises(AttributeError, match="worker processes"):
            venv.envs  # noqa: B018
        venv.reset(seed=0)
        frames = venv.render()
        assert len(frames) == 2 and all(f.shape == (24, 32, 3) for f in frames)
        os.kill(venv._games.pool._procs[1].pid, signal.SIGKILL)  # a worker dies (OOM killer, a crash)
        with pytest.raises(ValueError, match=r"worker 1 \(pid \d+\) died"):
            venv.step(np.array([0, 1]))
    finally:
        venv.close()  # still closes the live worker
    assert venv.closed


def test_an_interrupted_call_leaves_the_workers_refusing_further_calls(monkeypatch):
    """Ctrl-C while the workers step: their answers would arrive in the next call, so the env refuses it."""
    from envs.shards import WorkerPool

    venv = GuessingGameVectorEnv(2, n_workers=2, face_images=False)
    try:
        venv.reset(seed=0)
        real = WorkerPool._receive

        def interrupted(self, j, conn):
            raise KeyboardInterrupt

        monkeypatch.setattr(WorkerPool, "_receive", interrupted)
        with pytest.raises(KeyboardInterrupt):
            venv.step(np.array([0, 1]))
        monkeypatch.setattr(WorkerPool, "_receive", real)
        with pytest.raises(ValueError, match="interrupted"):
            venv.step(np.array([0, 1]))
    finally:
        venv.close()
    assert venv.closed


@pytest.mark.parametrize("actions", [0, None, 1.5])
def test_scalar_or_none_actions_raise_env_error(actions):
    venv = gym.make_vec("Seamless/GuessingGame-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        face_images=False)
    venv.reset(seed=0)
    with pytest.raises(envs.EnvError, match="num_envs=2 actions") as info:
        venv.step(actions)
    assert "\n" not in str(info.value)
    venv.step(np.array([0, 1]))  # nothing moved: the env still steps
    venv.close()


@pytest.mark.parametrize("seed", [-1, 1.5])
def test_vector_reset_refuses_bad_seeds(seed):
    venv = gym.make_vec("Seamless/GuessingGame-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        face_images=False)
    with pytest.raises(envs.EnvError, match="seed"):
        venv.reset(seed=seed)
    venv.close()


class _GreyClassifier:
    """A face classifier whose score row depends on its image alone (so batching cannot change a bit)."""

    def __init__(self):
        self.calls = 0

    def predict_proba(self, images):
        self.calls += 1
        g = images.reshape(len(images), -1).mean(axis=1) / 255.0
        p = np.full((len(images), 7), 0.05)
        p[:, 3] = 2.0 * g  # brighter cartoons read as happier
        p[:, 4] = 1.0 - g
        return p / p.sum(axis=1, keepdims=True)


def test_face_classifier_argument_and_one_batched_call_per_step():
    # A user's classifier replaces the shipped CNN in every game; batched, the vector env makes one call per
    # step for all games, and since this classifier scores each image on its own the episodes equal per-env ones.
    runs = {}
    for batching in ("per_env", "batched"):
        clf = _GreyClassifier()
        venv = gym.make_vec("Seamless/GuessingGame-v0", num_envs=3, vectorization_mode="vector_entry_point",
                            face_batching=batching, face_classifier=clf)  # fmt: skip
        assert all(e.face_classifier is clf and e.estimator is None for e in venv.unwrapped.envs)
        obs, _ = venv.reset(seed=7)
        rec = []
        for _ in range(12):
            obs, r, te, tr, _ = venv.step(np.array([0, 1, 0]))
            rec.append((obs["p_positive"].copy(), obs["body_state"].copy(), r.copy()))
        runs[batching] = (rec, clf.calls)
        venv.close()
    (a, calls_per_env), (b, calls_batched) = runs["per_env"], runs["batched"]
    assert calls_batched == 12 and calls_per_env > calls_batched
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            assert np.array_equal(u, v)
    assert any((x[0] != 0.5).any() for x in a)  # the faces were read
    with pytest.raises(envs.EnvError, match="predict_proba"):
        gym.make("Seamless/GuessingGame-v0", face_classifier=object())
