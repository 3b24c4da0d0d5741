# AStarLab: two commands for a fresh machine.
#   make demo  -- install and run the main job (the quick evaluation suite)
#   make paper -- reproduce the paper's Tables 1-3 (results/paper/TABLES.md)
#   make test  -- install with the dev extras and run the test suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
# torch is pinned to the CPU wheel first so stable-baselines3 does not pull a CUDA build.
TORCH  ?= torch==2.13.0

.PHONY: demo paper test install install-dev lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "$(TORCH)"
	$(PIP) install -q -e ".[rl]"
	touch $@

$(VENV)/.installed-dev: $(VENV)/.installed
	$(PIP) install -q -e ".[rl,zoo,video,ray,dev,notebooks]"
	touch $@

install: $(VENV)/.installed
install-dev: $(VENV)/.installed-dev

demo: install
	$(PY) evaluate.py --suite quick --workers 2

test: install-dev
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -n 2 -q

paper: install
	$(PY) evaluate.py --suite paper --workers 2

bench: install-dev
	$(PY) benchmarks/planners.py
	$(PY) benchmarks/env.py
	$(PY) benchmarks/agents.py

lint: install-dev
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info results .pytest_cache .ruff_cache
	find . -path ./.venv -prune -o \( -name "*.nbi" -o -name "*.nbc" \) -print -delete
