# Set-up and the main jobs. `make run` and `make test` create .venv on first use.
# Every process started from here keeps DDS traffic on loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: run test bench venv clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-test.txt setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-test.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

run: $(STAMP)
	mkdir -p $(OUT)
	$(PY) -m wc_vibration.cli transmissibility --cushion all --plot $(OUT)/transmissibility.png
	$(PY) -m wc_vibration.demo

test: $(STAMP)
	$(PY) -m pytest -q test

# Benchmarks print tables of ratios and figures measured side by side in one run (about 5 minutes).
bench: $(STAMP)
	$(PY) bench/bench_node.py
	$(PY) bench/bench_bags.py

clean:
	rm -rf $(VENV) $(OUT) build install log .pytest_cache
