# Two entry points (see README): `make run` reproduces the study, `make test` runs the tests.
# Each first creates .venv from environment.lock if it is missing or stale.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
JOBS    ?= 2
STAMP   := $(VENV)/.hoplib-installed

.PHONY: run test smoke lint setup report examples docs
run: $(STAMP)
	$(BIN)/snakemake --profile workflow/profiles/default -j$(JOBS)

test: $(STAMP)
	$(BIN)/python -m pytest -q

smoke: $(STAMP)
	$(BIN)/snakemake --profile workflow/profiles/default -j$(JOBS) --configfile config/smoke.yaml

# The run (a no-op when it is complete), then the self-contained report of every table and figure:
# results/report.zip.  For the smoke campaign: make report SMK="--configfile config/smoke.yaml"
SMK     ?=
report: $(STAMP)
	$(BIN)/snakemake --profile workflow/profiles/default -j$(JOBS) $(SMK)
	$(BIN)/snakemake --profile workflow/profiles/default $(SMK) --report results/report.zip

# The examples (examples/*.py), each writing into examples/out/; the Eros one needs the NEAR shape file
# (HOPLIB_DATA_DIR, else the PDS archive).  tests/test_examples.py runs the same scripts.
EXAMPLES := obj_hop sweep_pareto tour eros_hop
examples: $(STAMP)
	set -e; for e in $(EXAMPLES); do echo "== examples/$$e.py"; $(BIN)/python examples/$$e.py examples/out; done

# The documentation site (mkdocs.yml, docs/): built into site/ in strict mode, so a broken reference fails.
docs: $(STAMP)
	$(BIN)/mkdocs build --strict --site-dir site

lint: $(STAMP)
	$(BIN)/ruff check src tests workflow/scripts examples
	$(BIN)/snakemake --lint

setup: $(STAMP)

$(STAMP): environment.lock pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r environment.lock
	$(BIN)/python -m pip install -q --no-deps -e .
	touch $@
