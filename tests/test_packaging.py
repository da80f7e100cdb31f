"""Packaging: a built wheel works in a fresh venv outside the repository; metadata, floors, a light ``--help``."""

import ast
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

import seamless_sim
from seamless_sim import assets, cli

tomllib = pytest.importorskip("tomllib")

REPO = assets.REPO_ROOT
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
CODE = ("envs", "perception", "seamless_sim")
# Import name -> distribution, where they differ.
_DIST_OF = {"cv2": "opencv-python-headless", "rerun": "rerun-sdk", "imageio_ffmpeg": "imageio-ffmpeg",
            "stable_baselines3": "stable-baselines3"}  # fmt: skip
# Imported only inside the function that needs them, and declared in the named extra.
_OPTIONAL = {"stable_baselines3": "rl", "ray": "ray"}


def _requirement_names(reqs: list[str]) -> set[str]:
    import re

    return {re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0].lower() for r in reqs}


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.setdefault("MUJOCO_GL", "egl")
    return env


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return _build_wheel(tmp_path_factory.mktemp("wheel"))


def test_wheel_holds_every_package_and_every_asset(wheel):
    """Packages are discovered (setup.py): a new subpackage or assets/ file lands in the wheel by itself."""
    names = set(__import__("zipfile").ZipFile(wheel).namelist())
    packages = {p.parent.relative_to(REPO) for top in CODE for p in (REPO / top).rglob("__init__.py")}
    assert len(packages) >= 8 and {Path("perception/hmm"), Path("seamless_sim/commands")} <= packages
    missing = [str(p) for p in packages if f"{p.as_posix()}/__init__.py" not in names]
    # Data files next to the code (py.typed, JSON tables ...) ship too; READMEs of subfolders are for developers.
    for top in CODE:
        for path in (REPO / top).rglob("*"):
            rel = path.relative_to(REPO).as_posix()
            if path.is_file() and "__pycache__" not in rel and path.suffix not in (".py", ".pyc", ".md"):
                missing += [] if rel in names else [rel]
    assets = [p for p in (REPO / "assets").rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    assert len(assets) > 20
    missing += [str(p) for p in assets if "seamless_assets/" + p.relative_to(REPO / "assets").as_posix() not in names]
    assert not missing, f"not in the wheel: {sorted(missing)}"


def test_dependency_floors_and_declared_imports():
    deps = PYPROJECT["project"]["dependencies"]
    assert any(d.replace(" ", "").startswith("mujoco>=4.0") for d in deps), deps  # 3.3-3.6 reject <dcmotor>
    assert any(d.replace(" ", "").startswith("numpy>=2.0") for d in deps), deps  # rerun-sdk 0.41 needs numpy 2
    declared = _requirement_names(deps)
    stdlib = set(sys.stdlib_module_names)
    ours = set(CODE) | {"seamless_assets"}
    imported = set()
    for top in CODE:
        for path in (REPO / top).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    imported |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    imported.add(node.module.split(".")[0])
    third_party = {m for m in imported - stdlib - ours if m != "__future__"}
    extras = PYPROJECT["project"]["optional-dependencies"]
    for module, extra in _OPTIONAL.items():
        assert _DIST_OF.get(module, module) in _requirement_names(extras[extra]), (module, extra)
    missing = {m for m in third_party - set(_OPTIONAL) if _DIST_OF.get(m, m).lower() not in declared}
    assert not missing, f"imported but not declared in [project].dependencies: {sorted(missing)}"


def _min_constraints(*argv: str) -> subprocess.CompletedProcess:
    """Run ``tools/min_constraints.py`` (a script: run, never imported) with ``argv``."""
    return subprocess.run([sys.executable, str(REPO / "tools" / "min_constraints.py"), *argv],
                          capture_output=True, text=True, cwd=REPO, timeout=120, check=False)  # fmt: skip


def test_every_requirement_has_one_floor_for_make_test_min():
    """``tools/min_constraints.py`` pins each ``>=`` floor with ``==`` (so a floor must be a released version)."""
    project = PYPROJECT["project"]
    extras = project["optional-dependencies"]
    res = _min_constraints(*(a for name in extras for a in ("--extra", name)))
    assert res.returncode == 0, res.stderr
    pins = dict(line.split("==") for line in res.stdout.splitlines() if line and not line.startswith("#"))
    assert pins["numpy"] == "2.0.0" and pins["opencv-python-headless"] == "4.10.0.84"
    reqs = project["dependencies"] + [r for extra in extras.values() for r in extra]
    assert set(pins) == _requirement_names(reqs) - {"seamless-sim"}
    # Every pin is the requirement's own '>=' floor, written in full.
    for req in reqs:
        name = re.match(r"[A-Za-z0-9._-]+", req).group(0).lower()
        if name != "seamless-sim":
            assert f">={pins[name]}" in req.replace(" ", ""), (req, pins[name])
    # The old name of the RL extra stays an alias of it.
    assert extras["sb3"] == ["seamless-sim[rl]"]


def test_metadata():
    project = PYPROJECT["project"]
    assert project["license"] == "MIT" and (REPO / "LICENSE").is_file()  # an SPDX expression
    assert any(c.startswith("Programming Language :: Python :: 3.") for c in project["classifiers"])
    assert project["dynamic"] == ["version"] and seamless_sim.__version__


def test_version_and_python_m(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"seamless-sim {seamless_sim.__version__}"
    res = subprocess.run([sys.executable, "-m", "seamless_sim", "info", "--json"], capture_output=True, text=True)
    assert res.returncode == 0 and '"neck_roll"' in res.stdout


def test_help_imports_neither_gymnasium_mujoco_nor_torch():
    code = (
        "import sys\nfrom seamless_sim import cli\n"
        "try:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('gymnasium', 'mujoco', 'torch', 'cv2', 'envs') if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip().splitlines()[-1] == "[]", res.stdout


def _build_wheel(tmp: Path) -> Path:
    """Build the wheel from a copy of the working tree (the checkout stays free of build/ and egg-info)."""
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    for name in ("assets", *CODE):
        shutil.copytree(REPO / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    dist = tmp / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "--wheel-dir", str(dist), str(src)], check=True, env=_clean_env())  # fmt: skip
    (wheel,) = dist.glob("seamless_sim-*.whl")
    return wheel


def _fresh_venv(tmp: Path) -> Path:
    """A venv without pip that sees this venv's installed dependencies (torch, mujoco, ...) through a .pth.

    Its own site-packages comes first on ``sys.path``, so the wheel installed there shadows the checkout's
    editable install; a ``.pth`` line only adds a directory (the editable finder's own ``.pth`` in it is not run).
    """
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    (Path(purelib) / "_seamless_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python


@pytest.mark.render
def test_wheel_in_a_fresh_venv_outside_the_repo(tmp_path, wheel):
    names = set(__import__("zipfile").ZipFile(wheel).namelist())
    for shipped in ("seamless_assets/seamless/scene.xml", "seamless_assets/weights/ik_left.pt",
                    "seamless_assets/weights/face_cnn_synthetic.pt", "seamless_sim/__main__.py"):  # fmt: skip
        assert shipped in names
    python = _fresh_venv(tmp_path)
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, env=_clean_env())  # fmt: skip
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = _clean_env()
    script = python.parent / "seamless-sim"
    res = subprocess.run([str(script), "--version"], cwd=work, capture_output=True, text=True, env=env)
    assert res.returncode == 0 and res.stdout.strip() == f"seamless-sim {seamless_sim.__version__}", res.stderr
    res = subprocess.run([str(python), "-m", "seamless_sim", "--help"], cwd=work, capture_output=True, text=True,
                         env=env)  # fmt: skip
    assert res.returncode == 0 and "rollout" in res.stdout, res.stderr
    res = subprocess.run([str(python), str(REPO / "tests" / "wheel_smoke.py")], cwd=work, capture_output=True,
                         text=True, env=env, timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "wheel smoke test passed" in res.stdout
