# Two commands for a fresh machine: `make demo` and `make test` (both create the virtualenv).
# DDS stays on this machine: every rclpy process started from here inherits LOCALHOST discovery.
export ROS_AUTOMATIC_DISCOVERY_RANGE = LOCALHOST

PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed
# pytest-xdist workers: one per usable core and one more (taskset -c 0: 2), for the ROS tests'
# real-time waits, the extra one at a low priority (test/conftest.py ROS_CHAINS)
TEST_WORKERS ?= $(shell $(PYTHON) -c 'import os; print(len(os.sched_getaffinity(0)) + 1 if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1) + 1)')
LINT_STAMP = $(VENV)/.installed-lint
DOCS_STAMP = $(VENV)/.installed-docs

.PHONY: demo run test check bench venv clean lint docs

venv: $(STAMP)

$(STAMP): pyproject.toml setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[ros,test]'
	touch $(STAMP)

demo: venv
	mkdir -p out bags
	$(VENV)/bin/tractor-sim launch config/scenarios/plough_1d.yaml --bag --json out/plough_1d.json --timeseries out/plough_1d.csv --plots out/plots

run: venv
	mkdir -p out
	$(VENV)/bin/tractor-sim run config/scenarios/plough_1d.yaml --json out/plough_1d_inprocess.json --plots out/plots_inprocess

# the static gate (.ci/run, before the docs and the tests): every step runs and is reported, the
# target fails if any failed. To mend what it finds: `ruff check --fix .` then `ruff format .` (in that order: a
# formatted multi-line import no longer carries a one-line noqa)
$(LINT_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[ros,test,lint]'
	touch $(LINT_STAMP)

lint: $(LINT_STAMP)
	@status=0; \
	echo "== ruff check"; $(VENV)/bin/ruff check --output-format concise . || status=1; \
	echo "== ruff format --check"; $(VENV)/bin/ruff format --check --output-format concise . || status=1; \
	echo "== mypy --strict (pyproject.toml [tool.mypy]: tractor_sim_ros/cosim and the package root)"; $(VENV)/bin/mypy || status=1; \
	echo "== import layers (test/test_layers.py)"; $(PY) -m pytest -q -p no:cacheprovider test/test_layers.py || status=1; \
	if [ $$status -ne 0 ]; then echo "make lint: FAILED (see the steps above)"; fi; exit $$status

# the documentation site (Sphinx + MyST, docs/), warnings are errors; no ROS needed
$(DOCS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[ros,test,docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(VENV)/bin/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

# the full suite on two workers: the ROS tests in groups, each one after another on one worker
# and its DDS domain (fault tests with their orphan and stale-file checks in one), the longest
# groups first (test/conftest.py, xdist_group_of)
test: venv
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup test

# the quick tier: every layer touched, under two minutes
check: venv
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup -m check test

bench: venv
	$(PY) bench/bench_inprocess.py
	$(PY) bench/bench_lockstep.py
	$(PY) bench/bench_inprocess.py --scenario config/scenarios/plough_3d.yaml
	$(PY) bench/bench_inprocess.py --scenario config/scenarios/plough_3d.yaml --breakdown
	$(PY) bench/bench_lockstep.py --scenario config/scenarios/plough_3d.yaml

clean:
	rm -rf $(VENV) out build *.egg-info docs/_build
