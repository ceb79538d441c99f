# Set-up and the two commands of the README (make demo, make test); both create .venv when
# it is missing. make test-fast runs the fast tiers alone (docs/testing.md).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-fast test-slow warm-kernels clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(VENV)/.installed $@

demo: $(VENV)/.installed
	$(BIN)/ionoheal demo --out out/demo

# One pytest process per core (pytest-xdist), each test file on one of them, so that a file's
# shared fixtures are built once; a fresh clone's kernel compilation, one core's work, then
# runs on every core (docs/testing.md).
PYTEST_PARALLEL := -n auto --dist loadfile

# the fast tiers (tests/unit, tests/integration): pytest's default selection
test-fast: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/pytest -q $(PYTEST_PARALLEL)

# Every Numba kernel compiled into the cache once before the tests, the SPH solver's on one
# core and the FE model's and material point's on the other: a fresh clone's test processes
# and the Dask workers of their fits and sweeps then load them instead of each compiling
# them (docs/testing.md). A kernel the warm-ups miss is compiled where it is first called.
warm-kernels: $(VENV)/.installed-test
	$(BIN)/python -m sph_impact.warmup & sph=$$!; $(BIN)/python -m fem_tensile.warmup && wait $$sph

# everything, the acceptance tier (tests/acceptance, marked slow) included: what CI runs
test: $(VENV)/.installed-test warm-kernels
	$(BIN)/ruff check .
	$(BIN)/pytest -q $(PYTEST_PARALLEL) -m "slow or not slow"

test-slow: $(VENV)/.installed-test
	$(BIN)/pytest -q $(PYTEST_PARALLEL) -m slow

clean:
	rm -rf $(VENV) out .pytest_cache build
