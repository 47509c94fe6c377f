# Set-up and the main jobs. `make run` and `make test` create .venv on first use.
# Every process started from here keeps DDS traffic on loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: run test bench soak venv clean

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

# The tests run on one pytest worker per core (pytest-xdist); each worker claims its own ROS_DOMAIN_ID.
TEST_WORKERS ?= auto

test: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist worksteal test

# Benchmarks print tables of ratios and figures measured side by side in one run (about 17 minutes).
bench: $(STAMP)
	$(PY) bench/bench_startup.py
	$(PY) bench/bench_node.py
	$(PY) bench/bench_bags.py
	$(PY) bench/bench_calibration.py
	$(PY) bench/bench_long.py
	$(PY) bench/bench_study.py
	$(PY) bench/bench_recordings.py
	$(PY) bench/soak.py --minutes 2 --switch-every-s 30 --bad-every-s 45

# The node for an hour at 1 kHz: memory, drops, latency per minute (docs/benchmarks.md has the figures).
soak: $(STAMP)
	$(PY) bench/soak.py --minutes 60

clean:
	rm -rf $(VENV) $(OUT) build install log .pytest_cache
