# The README's two set-up commands: `make demo` and `make test`.
# Both create .venv when it is missing and install the project into it (editable, with the test extra).

PYTHON ?= python3
VENV ?= .venv
# The CPU build of torch (a bare `torch` would pull a multi-GB CUDA build on machines without a local wheel).
TORCH_SPEC ?= torch==2.13.0
# Two workers (pytest-xdist): the suite passes in about 10 min on 2 shared cores this way (585 tests).
PYTEST_ARGS ?= -n 2
OUT ?= out/demo

BIN := $(VENV)/bin
STAMP := $(VENV)/.seamless-installed
# `make test-min`: a second venv with the lowest allowed version of every direct dependency.
VENV_MIN ?= .venv-min
MIN_STAMP := $(VENV_MIN)/.seamless-min-installed
# The extras whose floors test-min also proves; setuptools is left to the resolver (the local torch wheel needs a
# newer one than our floor), and torch is the local CPU build (see below).
MIN_EXTRAS ?= test,rl
MIN_PINS = --extra test --extra rl --skip torch --skip setuptools

export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= $(MUJOCO_GL)

.PHONY: demo test test-fast test-extras test-min docs bench assets install clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -c "import torch" 2>/dev/null || $(BIN)/python -m pip install --quiet "$(TORCH_SPEC)"
	$(BIN)/python -m pip install --quiet -e ".[test]"
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/seamless-sim demo --out $(OUT)

test: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

# The tests of the optional extras (Ray backend, Stable-Baselines3 policies); `make test` skips them when the
# extras are absent.
test-extras: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,ray,rl]"
	$(BIN)/python -m pytest -m extras

# The smoke tests (both envs, demo, perceive, rollout, train-ppo) on the lowest allowed versions: the floors in
# pyproject.toml are measured, not guessed. torch is the exception: its floor (2.3, the first release built for
# numpy 2) cannot be installed here without downloading a multi-GB CUDA build, so this venv gets the same local
# CPU build as .venv ($(TORCH_SPEC)), pinned so that the resolver cannot swap it for another.
$(MIN_STAMP): pyproject.toml tools/min_constraints.py
	@test -x $(VENV_MIN)/bin/python || $(PYTHON) -m venv $(VENV_MIN)
	$(VENV_MIN)/bin/python -m pip install --quiet --upgrade pip
	$(VENV_MIN)/bin/python -c "import torch" 2>/dev/null || $(VENV_MIN)/bin/python -m pip install --quiet "$(TORCH_SPEC)"
	$(VENV_MIN)/bin/python tools/min_constraints.py $(MIN_PINS) --out $(VENV_MIN)/constraints.txt
	echo "$(TORCH_SPEC)" >> $(VENV_MIN)/constraints.txt
	$(VENV_MIN)/bin/python -m pip install --quiet -e ".[$(MIN_EXTRAS)]" -c $(VENV_MIN)/constraints.txt
	@touch $(MIN_STAMP)

test-min: $(MIN_STAMP)
	$(VENV_MIN)/bin/python tools/min_constraints.py $(MIN_PINS) --verify
	$(VENV_MIN)/bin/python -c "import torch; print('torch', torch.__version__, '(local CPU build; declared floor 2.3.0)')"
	$(VENV_MIN)/bin/python -m pytest -m smoke -n 0 -p no:cacheprovider

# The API reference site (MkDocs + mkdocstrings) into site/, warnings as errors.
docs: $(STAMP)
	$(BIN)/python -c "import mkdocs, mkdocstrings" 2>/dev/null || $(BIN)/python -m pip install --quiet -e ".[test,docs]"
	$(BIN)/python -m mkdocs build --strict --site-dir site

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python experiments/bench_sim.py

assets: $(STAMP)
	$(BIN)/seamless-sim build-assets

clean:
	rm -rf $(VENV) $(VENV_MIN) out build site *.egg-info
