"""Ray backend of the episode runner: local runner's results, streaming, errors that name the episode."""

import json
import sys
from dataclasses import asdict

import pytest

from envs.rollout import EpisodeSpec, run_episodes
from seamless_sim import cli
from seamless_sim.errors import InvalidInputError

_FAST = {"face_images": False}  # face scores given: the episodes are the same game, without the CNN's cost


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray cluster of 2 CPUs, shared by this module's tests."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.extras
def test_ray_results_equal_the_local_runner(ray_cluster):
    specs = [EpisodeSpec(seed=s, env_kwargs=_FAST) for s in (3, 4, 5)]
    # Another policy and other env kwargs in the same call.
    specs.append(EpisodeSpec(seed=6, policy="random", env_kwargs={**_FAST, "use_body": False}))
    local = [run_episodes([s], mode="serial", progress=False)[0] for s in specs]
    seen: list[int] = []
    remote = run_episodes(specs, mode="ray", workers=2, progress=False, on_result=lambda i, r: seen.append(i))
    assert [asdict(r) for r in remote] == [asdict(r) for r in local]
    assert sorted(seen) == list(range(len(specs)))
    assert ray_cluster.is_initialized()  # a cluster the caller started stays up


@pytest.mark.extras
def test_ray_worker_error_names_the_episode(ray_cluster):
    from envs.distributed import RayEpisodeError, run_episodes_ray

    bad = EpisodeSpec(seed=11, env_kwargs={"no_such_argument": 1})
    with pytest.raises(RayEpisodeError, match="seed 11"):
        run_episodes_ray([bad], workers=1, progress=False)


@pytest.mark.extras
def test_rollout_cli_on_ray_resumes(ray_cluster, tmp_path):
    out = tmp_path / "run"
    args = ["rollout", "--episodes", "2", "--seed", "20", "--face-scores", "--mode", "ray", "--workers", "2",
            "--quiet", "--out", str(out)]  # fmt: skip
    assert cli.main(args) == 0
    first = json.loads((out / "summary.json").read_text())
    assert first["run"]["mode"] == "ray" and first["episodes"] == 2
    log = (out / "episodes.jsonl").read_text().splitlines()
    (out / "episodes.jsonl").write_text(log[0] + "\n")  # as if the run had died after one episode
    assert cli.main([*args[:-2], "--resume", "--out", str(out)]) == 0
    again = json.loads((out / "summary.json").read_text())
    assert again["success_rate"] == first["success_rate"]
    assert again["decision_time_mean_s"] == first["decision_time_mean_s"]


def test_address_needs_ray_mode(tmp_path, capsys):
    code = cli.main(["rollout", "--episodes", "1", "--address", "auto", "--out", str(tmp_path / "x")])
    assert code != 0
    assert "--mode ray" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_missing_ray_says_how_to_install(monkeypatch):
    from envs.distributed import run_episodes_ray

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(InvalidInputError, match=r"seamless-sim\[ray\]"):
        run_episodes_ray([EpisodeSpec(seed=0)], progress=False)
