# The README's two quick-start commands: `make run` (the main job) and `make test` (the test suite).
# `make run` writes only under results/ (ignored by git); `make report` regenerates the committed docs/results.md.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Seeds per controller for Case 3 and Case 1 with noise: `make run` (quick look) and `make report` (the committed
# report's statistics).
SEEDS ?= 6
REPORT_SEEDS ?= 10

.PHONY: run report studies test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/vsadmit paper --seeds $(SEEDS) --out results --report results/results.md

report: $(STAMP)
	$(BIN)/vsadmit paper --seeds $(REPORT_SEEDS) --out results/report --report docs/results.md

studies: $(STAMP)
	$(BIN)/vsadmit studies --out results/studies --doc docs/studies.md

# The suite on two worker processes (pytest-xdist; a file's tests stay on one worker, so its module fixtures are
# built once), then the two-process LCM tests alone (they run against the wall clock, so nothing else competes with
# them for the cores), then the regression runs again on the numpy references (the path of an install without a C
# compiler): both kernel paths must give the recorded signals.
LCM_PROCESS_TESTS := tests/running/test_lcm_processes.py
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --ignore=$(LCM_PROCESS_TESTS)
	$(BIN)/python -m pytest -q $(LCM_PROCESS_TESTS)
	DRAKE_VSADMIT_KERNELS=reference $(BIN)/python -m pytest -q tests/running/test_regression.py

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m benchmarks.bench

clean:
	rm -rf $(VENV) results .pytest_cache
