# propcover: `make run` and `make test` each set everything up on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: setup run test test-all bench results configs lock clean help
help:
	@echo "make run       set up, then run the main job on the embedded default scene"
	@echo "make test      set up, then run the test suite (slow end-to-end cases excluded)"
	@echo "make test-all  the whole suite, slow cases included"
	@echo "make bench     benchmark scripts (bench/bench_*.py), printing tables"
	@echo "make results   the paper's sweeps (Test 1a, 1b, 2; hours) into runs/, then docs/results.md"
	@echo "make configs   write configs/<family>/<plugin>.yaml from the params dataclasses"
	@echo "make lock      re-pin constraints.txt from the current venv"

$(STAMP): pyproject.toml setup.py constraints.txt scripts/setup_system.sh
	bash scripts/setup_system.sh
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "propcover needs Python >= 3.11")'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

run: setup
	$(VENV)/bin/propcover run

test: setup
	$(PY) -m pytest -m "not slow" -q

test-all: setup
	$(PY) -m pytest -q

# Every benchmark runs; one that misses its target (exit 1) is listed at the end, and make fails.
bench: setup
	@failed=""; for f in bench/bench_*.py; do echo "## $$f"; $(PY) $$f || failed="$$failed $$f"; echo; done; \
	if [ -n "$$failed" ]; then echo "missed their targets:$$failed"; exit 1; fi

# The paper's experiments: 10 rudder angles each, then Table I, ratios, checks and figures.
# A failed job does not stop the others; the report lists it and does not count it.
SWEEPS := test1a test1b test2
results: setup
	@for e in $(SWEEPS); do $(VENV)/bin/propcover run -m +experiment=$$e hydra.sweep.dir=runs/$$e \
	  || echo "some jobs of runs/$$e failed (the report lists them)"; done
	$(VENV)/bin/propcover report $(addprefix runs/,$(SWEEPS)) --out docs/results --markdown docs/results.md

configs: setup
	$(PY) -m propcover.core.configgen

lock:
	$(PY) -m pip freeze --exclude-editable --exclude propcover > constraints.txt

clean:
	rm -rf $(VENV) build *.egg-info
