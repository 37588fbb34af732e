# The two commands of the README (INTERFACES.md section 0), and helpers.
# `make setup` is a fast no-op once .venv is built (scripts/bootstrap.sh keeps stamps).
VENV ?= .venv
PY := $(VENV)/bin/python
PYTEST_ARGS ?=

.PHONY: setup demo test bench lock clean

setup:
	@bash scripts/bootstrap.sh

demo: setup
	$(VENV)/bin/turnout-twin demo

test: setup
	$(PY) -m pytest $(PYTEST_ARGS)

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# Re-pin requirements.lock from requirements.in in a scratch venv (needs the package index).
lock:
	rm -rf /tmp/turnout-twin-lock && python3.11 -m venv /tmp/turnout-twin-lock
	/tmp/turnout-twin-lock/bin/pip install -q -r requirements.in
	/tmp/turnout-twin-lock/bin/python scripts/freeze_lock.py > requirements.lock

clean:
	rm -rf $(VENV) out build
