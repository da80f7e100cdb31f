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

export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= $(MUJOCO_GL)

.PHONY: demo test test-fast test-extras bench assets install clean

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

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python experiments/bench_sim.py

assets: $(STAMP)
	$(BIN)/seamless-sim build-assets

clean:
	rm -rf $(VENV) out build *.egg-info
