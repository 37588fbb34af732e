# The two commands of the README (INTERFACES.md section 0), and helpers.
# `make setup` is a fast no-op once .venv is built (scripts/bootstrap.sh keeps stamps).
VENV ?= .venv
PY := $(VENV)/bin/python
PYTEST_ARGS ?=

.PHONY: setup demo test bench lock clean screenshots

setup:
	@bash scripts/bootstrap.sh

demo: setup
	$(VENV)/bin/turnout-twin demo

test: setup
	$(PY) -m pytest $(PYTEST_ARGS)

# Each tab of a recording in rerun's web viewer (headless Debian chromium), and report.html, as PNGs
# in out/screenshots/ (the demo is run first if its recording is missing).
SHOT_RRD ?= out/demo/twin.rrd
screenshots: setup
	@test -f $(SHOT_RRD) || $(MAKE) demo
	$(PY) scripts/screenshots.py $(SHOT_RRD) --out out/screenshots

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# Re-pin requirements.lock from requirements.in in a scratch venv (needs the package index).
lock:
	rm -rf /tmp/turnout-twin-lock && python3.11 -m venv /tmp/turnout-twin-lock
	/tmp/turnout-twin-lock/bin/pip install -q -r requirements.in
	/tmp/turnout-twin-lock/bin/python scripts/freeze_lock.py > requirements.lock

clean:
	rm -rf $(VENV) out build
