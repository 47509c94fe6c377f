# Set-up and the main jobs. `make run` and `make test` create .venv on first use.
# Every process started from here keeps DDS traffic on loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: run test bench soak venv clean browser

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

# The tests run on one pytest worker per core and one more (pytest-xdist); each worker claims its own
# ROS_DOMAIN_ID. Most node tests wait on streams paced in real time rather than compute: on 2 cores the suite
# took 8:15 on 2 workers and 7:03 on 3 (2026-12-22), every test passing on both.
TEST_WORKERS ?= $(shell echo $$(( $$(nproc) + 1 )))

# Bytecode is written during the tests even where PYTHONDONTWRITEBYTECODE is set (as in this machine's shells):
# each of the ~100 processes the suite starts would otherwise compile the package again, and each pytest worker
# would rewrite every test module's asserts again (4 s a worker).
test: $(STAMP) browser
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -q -n $(TEST_WORKERS) --dist worksteal test

# The report's print test drives Debian's Chromium and poppler-utils (pdfinfo, pdftoppm, pdfimages): installed
# here where they are missing and apt-get can (as root); elsewhere make says so and that test reports a skip.
BROWSER_PACKAGES := chromium poppler-utils
browser:
	@if ! command -v chromium >/dev/null 2>&1 || ! command -v pdfimages >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "make: installing $(BROWSER_PACKAGES) (Debian) for the report's browser test"; \
	    apt-get install -y -q $(BROWSER_PACKAGES) >/dev/null 2>&1 || \
	      { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q $(BROWSER_PACKAGES) >/dev/null 2>&1; } || \
	      echo "make: $(BROWSER_PACKAGES) could not be installed: the report's browser test will skip"; \
	  else \
	    echo "make: $(BROWSER_PACKAGES) missing (install them as root): the report's browser test will skip"; \
	  fi; \
	fi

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
