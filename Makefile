# Set-up and the two commands of the README (make demo, make test); both create .venv when
# it is missing. make test-fast runs the fast tiers alone (docs/testing.md).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-fast test-slow clean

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

# the fast tiers (tests/unit, tests/integration): pytest's default selection
test-fast: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/pytest -q

# everything, the acceptance tier (tests/acceptance, marked slow) included: what CI runs
test: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/pytest -q -m "slow or not slow"

test-slow: $(VENV)/.installed-test
	$(BIN)/pytest -q -m slow

clean:
	rm -rf $(VENV) out .pytest_cache build
