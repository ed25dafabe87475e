# One command each on a fresh machine: `make demo`, `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test bench lint objects clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/regrasp demo --out runs/demo --scale small

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sim.py
	$(BIN)/python benchmarks/bench_collect.py
	$(BIN)/python benchmarks/bench_branching.py
	$(BIN)/python benchmarks/bench_model.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_teacher.py
	$(BIN)/regrasp plan-bench

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks experiments
	$(BIN)/ruff format --check src tests benchmarks experiments

# Regenerate the built-in object sets (YAML + meshes) and the rule-book objects (regrasp.sim.catalog).
objects: $(STAMP)
	$(BIN)/python -m regrasp.sim.catalog

clean:
	rm -rf $(VENV) runs .pytest_cache
