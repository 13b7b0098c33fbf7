# Every target that needs Python builds its own virtual environment first, so a fresh
# clone needs nothing but python3 (with venv) and make.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-fast slow fuzz bench bench-sweep precision lint format docs demo tradeoff predicted clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,dev]'
	touch $(STAMP)

# The suite without the long checks (marked slow), one worker per core: under 10 minutes
# on two cores. CI (.ci/run) runs it, then make slow.
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadfile -m "not slow"

# The inner loop: the unit tests and the CLI's parse and plan tests.
test-fast: $(STAMP)
	$(PY) -m pytest -q -n auto -m "not slow" tests/unit tests/cli/test_plan.py \
		tests/cli/test_bad_input.py tests/cli/test_input_culprits.py

# The long checks: long-time conservation and accuracy, a sweep's killed worker, the
# widest mass solve.
slow: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadfile -m slow

# The fuzz tests with ten times the examples (drawn afresh each time; about 5 minutes).
# make test runs them at scale 1, reproducibly.
fuzz: $(STAMP)
	SPHSWE_FUZZ_SCALE=10 $(PY) -m pytest -q tests/fuzz -p no:cacheprovider

bench: $(STAMP)
	$(PY) benchmarks/bench_core.py --output benchmarks/results.json --readme docs/performance.md

# What a sweep of 1,000 short runs costs beyond the runs (about 8 minutes on 2 cores):
# benchmarks/sweep_results.json and the table in docs/sweeps.md.
bench-sweep: $(STAMP)
	$(PY) benchmarks/bench_sweep.py --runs 1000 --workers 2 --docs docs/sweeps.md

# What precision: float32 costs in accuracy and gains in speed (about 70 s):
# the table in experiments/precision/results.md and docs/performance.md.
precision: $(STAMP)
	$(PY) experiments/precision/measure.py --readme docs/performance.md

# The main job on the demo scenario (a balanced vortex with a circulation loop): run it,
# analyse it against its exact solution, print where the output is.
DEMO_SCENARIO ?= experiments/demo.yaml
DEMO_RUN ?= runs/demo
demo: $(STAMP)
	@mkdir -p $(dir $(DEMO_RUN))
	$(VENV)/bin/sphswe run $(DEMO_SCENARIO) -o $(DEMO_RUN) --overwrite
	$(VENV)/bin/sphswe analyze $(DEMO_RUN) --reference analytic --plot $(DEMO_RUN)-plots
	@echo "demo output: $(DEMO_RUN)/ (trajectories.nc, grid.nc, diagnostics.nc, loops.nc), figures in $(DEMO_RUN)-plots/"
	@echo "open first: $(DEMO_RUN)-plots/$(notdir $(DEMO_RUN))_pv.png (PV at t = 0, at the end, and its error)"

# The speed-accuracy experiments (about 70 minutes on 2 cores): runs into runs/tradeoff/,
# CSV and figures into experiments/tradeoff/results/, docs/accuracy.md ("Choosing speed
# or accuracy", "The long horizon") and docs/model.md §10 and §11 regenerated.
TRADEOFF_OUT ?= runs/tradeoff
tradeoff: $(STAMP)
	bash experiments/tradeoff/kernels.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/orders.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/analytic.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/compositions.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/threads.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/longhorizon.sh $(TRADEOFF_OUT)
	bash experiments/tradeoff/remesh.sh $(TRADEOFF_OUT)
	mkdir -p experiments/tradeoff/results
	cp $(TRADEOFF_OUT)/*.csv experiments/tradeoff/results/
	$(PY) experiments/tradeoff/plot.py $(TRADEOFF_OUT) --figures experiments/tradeoff/results --readme docs/accuracy.md
	$(PY) experiments/tradeoff/longhorizon.py $(TRADEOFF_OUT) --figures experiments/tradeoff/results --docs docs/model.md --readme docs/accuracy.md
	$(PY) experiments/tradeoff/remesh.py $(TRADEOFF_OUT) --figures experiments/tradeoff/results --docs docs/model.md
	$(PY) experiments/tradeoff/predicted.py --docs docs/accuracy.md --csv experiments/tradeoff/results/predicted.csv
	$(PY) experiments/tradeoff/targets.py $(TRADEOFF_OUT)/targets --docs docs/accuracy.md
	cp $(TRADEOFF_OUT)/targets/targets*.csv experiments/tradeoff/results/

# The predicted error beside the measured one on every case of make tradeoff (about 75 s;
# plans only, from the CSVs in experiments/tradeoff/results/): the table in docs/accuracy.md.
predicted: $(STAMP)
	$(PY) experiments/tradeoff/predicted.py --docs docs/accuracy.md --csv experiments/tradeoff/results/predicted.csv

# Regenerate the scenario reference page from the schema.
docs: $(STAMP)
	$(VENV)/bin/sphswe reference > docs/scenario.md

# Lint and the formatter's check (ruff); make format applies the formatter.
LINTED := sphswe_cli tests benchmarks experiments
lint: $(STAMP)
	$(PY) -m ruff check $(LINTED)
	$(PY) -m ruff format --check $(LINTED)

format: $(STAMP)
	$(PY) -m ruff format $(LINTED)

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
