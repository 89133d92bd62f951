# Two entry points for a fresh clone; both build .venv from pyproject.toml first.
#   make demo   set everything up and run the demo
#   make test   lint, unit tests and the notebooks (smoke mode)
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: setup demo test lint notebooks clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $@

demo: setup
	$(BIN)/python -m reorient demo

lint: setup
	$(BIN)/ruff check .

test: lint
	REORIENT_SMOKE=1 MPLBACKEND=Agg $(BIN)/python -m pytest

notebooks: setup
	$(BIN)/jupyter lab notebooks

clean:
	rm -rf $(VENV) runs .pytest_cache
