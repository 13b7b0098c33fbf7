# Every target that needs Python builds its own virtual environment first, so a fresh
# clone needs nothing but python3 (with venv) and make.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-fast slow bench lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The full suite, slow checks included (CI runs this through .ci/run).
test: $(STAMP)
	$(PY) -m pytest -q

# Everything but the long-time checks.
test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

slow: $(STAMP)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(PY) benchmarks/bench_core.py --output benchmarks/results.json --readme README.md

lint: $(STAMP)
	$(PY) -m ruff check sphswe_cli tests benchmarks experiments

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
