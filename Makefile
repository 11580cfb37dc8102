PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TESTSTAMP := $(VENV)/.installed-test
# test processes (pytest-xdist); each test file runs in one of them, so its fixtures are built once
TEST_WORKERS ?= 2

.PHONY: demo test test-slow layers install bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(TESTSTAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,dask]'
	touch $@

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/concavehull demo -o out/

test: $(TESTSTAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

test-slow: $(TESTSTAMP)
	$(BIN)/python -m pytest -q -m slow -n $(TEST_WORKERS) --dist loadfile

layers: $(STAMP)
	$(BIN)/python tools/check_layers.py

bench: $(TESTSTAMP)
	$(BIN)/python benchmarks/evaluate.py
	$(BIN)/python benchmarks/antipodal_vs_occt.py

clean:
	rm -rf out build *.egg-info .pytest_cache
