# One-command entry points for a fresh machine (Python 3.11 + pip only).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup test reproduce lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

## make test: set everything up, lint, type-check and run the test suite (CI runs this).
test: $(STAMP)
	$(BIN)/ruff check optseek tests
	$(BIN)/ruff format --check optseek tests
	$(BIN)/mypy optseek
	$(BIN)/python -m pytest -q

## make reproduce: set everything up and reproduce Table I and the figures into figures/.
reproduce: $(STAMP)
	$(BIN)/optseek reproduce --plots figures

lint: $(STAMP)
	$(BIN)/ruff check optseek tests
	$(BIN)/mypy optseek

clean:
	rm -rf $(VENV) figures .pytest_cache .ruff_cache .mypy_cache .hypothesis
