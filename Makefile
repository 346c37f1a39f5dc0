# Two entry points: `make train` (set up, run the main job) and `make test` (set up, lint, test).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup train demo test lint wheel-check bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first, pinned: the CPU build on this disk (a bare `torch` would pull CUDA)
	$(BIN)/pip install --quiet -c constraints.txt torch==2.13.0
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev,sbx,docs]'
	# compile the numba kernels once, into the cache the first runs and the tests read
	$(BIN)/python -m drill_env compile
	touch $(STAMP)

setup: $(STAMP)

# The main job: train the default agent (PPO on DrillString-v0), then compare it with
# every classical baseline on the same fixed evaluation episodes. On JAX (sbx) by default:
# the same success as PyTorch, and faster (docs/agents_benchmark.md, "PPO on JAX");
# LIBRARY=sb3 trains on PyTorch.
LIBRARY ?= sbx
train: $(STAMP)
	$(BIN)/python train.py --algo ppo --library $(LIBRARY) --seed 0 --out runs/ppo-default
	$(BIN)/python -m agents.compare --runs runs/ppo-default --episodes 20 --json runs/ppo-default/compare.json

demo: $(STAMP)
	$(BIN)/python -m drill_env simulate --preset field --wob 30000 --t-end 300 \
		--json out/field_30kN.json --plot out/field_30kN.png --csv out/field_30kN.csv

lint: $(STAMP)
	$(BIN)/ruff check drill_env agents tests train.py docs/gen_reference.py docs/results_age.py docs/gen_tables.py
	$(BIN)/ruff format --check drill_env agents tests train.py docs/gen_reference.py docs/results_age.py docs/gen_tables.py

test: $(STAMP) lint
	# a cache compiled from older sources is dropped and rebuilt (numba keys it on one file only)
	$(BIN)/python -m drill_env compile --quiet
	$(BIN)/python -m pytest -n 2 -q --durations=10
	bash .ci/wheel-check

# Install as users do: the wheel, into a fresh venv, run outside the tree (part of `make test`).
wheel-check: $(STAMP)
	bash .ci/wheel-check

bench: $(STAMP)
	$(BIN)/python -m drill_env bench --json out/bench.json

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
