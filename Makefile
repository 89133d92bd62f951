# Entry points for a fresh clone; all build .venv from pyproject.toml first.
#   make demo            set everything up and run the demo
#   make test            lint, unit tests and the notebooks (smoke mode)
#   make lint            ruff, mypy (zero errors) and the import-layer contract (lint-imports)
#   make install-check   pip install . (not editable) into a fresh venv, run the demo elsewhere
#   make lock            refresh constraints.txt, the tested versions setup and CI install
#   make studies         regenerate every committed result under data/results, each with its
#                        manifest.json, printing each one's wall time (about 3 h 10 min on 2 cores;
#                        scripts/studies.py --list shows what runs)
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
CHECK_VENV ?= $(or $(TMPDIR),/tmp)/reorient-install-check

.PHONY: setup demo test lint notebooks install-check lock studies clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml constraints.txt
	@echo "setup: creating $(VENV) and installing reorient[dev,ray] from pyproject.toml (1-4 minutes)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[dev,ray]"
	@echo "setup: done"
	touch $@

demo: setup
	$(BIN)/python -m reorient demo

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check reorient tests scripts
	$(BIN)/mypy reorient
	$(BIN)/lint-imports

test: lint
	REORIENT_SMOKE=1 MPLBACKEND=Agg $(BIN)/python -m pytest

# Every committed study, benchmark and sweep, one after another (scripts/studies.py: the table of
# names, outputs and commands); each lands in place only once it has finished.
studies: setup
	$(BIN)/python scripts/studies.py

# JupyterLab refuses to run as root unless told (containers often run as root).
notebooks: setup
	$(BIN)/jupyter lab notebooks $(if $(filter 0,$(shell id -u)),--allow-root)

# The wheel must carry what the code needs (robot model, bottle): install it as a user would and
# run the demo from an empty folder outside the checkout.
install-check:
	rm -rf $(CHECK_VENV)
	$(PYTHON) -m venv $(CHECK_VENV)
	$(CHECK_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(CHECK_VENV)/bin/python -m pip install --quiet -c constraints.txt .
	cd $$(mktemp -d) && MPLBACKEND=Agg $(CHECK_VENV)/bin/python -m reorient demo \
		--objects cuboid,cylinder,bottle --rrd demo.rrd && test -s demo_slip.rrd \
		&& test -s demo_rigid.rrd && $(CHECK_VENV)/bin/python -c \
		"from reorient.geometry import YCB_KINDS, ObjectSpec; assert len(YCB_KINDS) == 6; \
		[ObjectSpec.scan(k).mass for k in YCB_KINDS]"
	rm -rf $(CHECK_VENV)

# Newest versions pyproject.toml allows, installed into a scratch venv and frozen.
lock:
	rm -rf $(CHECK_VENV)
	$(PYTHON) -m venv $(CHECK_VENV)
	$(CHECK_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(CHECK_VENV)/bin/python -m pip install --quiet ".[dev,ray]"
	head -2 constraints.txt > constraints.new
	$(CHECK_VENV)/bin/python -m pip freeze --exclude-editable | grep -v '^reorient' >> constraints.new
	mv constraints.new constraints.txt
	rm -rf $(CHECK_VENV)

clean:
	rm -rf $(VENV) runs .pytest_cache .mypy_cache build
