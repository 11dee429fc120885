# Entry points for a fresh machine: `make install` (setup only), `make demo` (the main job) and
# `make test`. Each creates .venv and installs the project into it when needed.
VENV   ?= .venv
PYTHON ?= python3
BIN    := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: install demo render test lint bench sysdeps clean

$(BIN)/.installed: pyproject.toml
	@./scripts/ensure-system-deps.sh
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $@

install: $(BIN)/.installed

# A first look (one question of each category, the three methods) and its tables, then the rest
# of builtin:mini into the same folder: the first look's rows are kept, Ctrl-C stops at any
# point, and rerunning `make demo` resumes.
demo: $(BIN)/.installed
	$(BIN)/pw-ray bench --config configs/bench/first-look.yaml --out runs/mini
	@echo "make demo: that was the first look (6 questions x Passive, Active, ParallelWorld). Now the rest of"
	@echo "make demo: builtin:mini (228 rows in all); Ctrl-C stops, make demo resumes:"
	@echo "make demo:   $(BIN)/pw-ray bench --config configs/bench/mini.yaml --out runs/mini"
	$(BIN)/pw-ray bench --config configs/bench/mini.yaml --out runs/mini

render: $(BIN)/.installed
	$(BIN)/pw-ray render --scene tabletop --out runs/render

lint: $(BIN)/.installed
	$(BIN)/ruff check pw_ray tests benchmarks
	$(BIN)/ruff format --check pw_ray tests benchmarks
	$(BIN)/mypy

# The tests without Ray on both cores, then the Ray tests alone: those share one 2-CPU cluster
# and time failovers and rate limits, which a second busy worker would skew. Plain `pytest`
# runs everything in one process, as before.
test: lint
	@./scripts/ensure-system-deps.sh --test
	$(BIN)/pytest -m "not ray" -n 2
	$(BIN)/pytest -m ray

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/world_bench.py
	$(BIN)/python benchmarks/pool_bench.py --two-node
	$(BIN)/python benchmarks/latency_bench.py
	$(BIN)/python benchmarks/vlm_bench.py

sysdeps:
	./scripts/ensure-system-deps.sh --test

clean:
	rm -rf $(VENV) runs .pytest_cache .mypy_cache .ruff_cache
