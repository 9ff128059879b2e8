# The two commands of the README: `make run` (the node demo) and `make test` (the whole suite).
# Each first brings .venv up to date: created if missing, packages added if setup.py or the
# requirements changed since the last install (stamp file). An existing venv is kept and only
# completed, never deleted.
PYTHON3 ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.wing_sim-installed
DEPS    := setup.py setup.cfg package.xml requirements-ros.txt

# One ROS domain per `make` invocation (1..101, never 0: the default domain other ROS users share);
# TEST_ROS_DOMAIN_ID overrides. Discovery stays on this machine.
DOMAIN  := $(or $(TEST_ROS_DOMAIN_ID),$(shell echo $$(( $$$$ % 101 + 1 ))))
ROS_ENV := ROS_DOMAIN_ID=$(DOMAIN) ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST

.PHONY: all venv lint test run bench
all: test

venv: $(STAMP)

$(STAMP): $(DEPS)
	@if [ ! -x $(PY) ]; then echo "creating $(VENV)"; $(PYTHON3) -m venv $(VENV); fi
	$(PY) -m pip install --quiet -r requirements-ros.txt
	$(PY) -m pip install --quiet -e '.[test]'
	@touch $@

lint: $(STAMP)
	$(VENV)/bin/ruff check .

test: $(STAMP) lint
	CI=1 $(ROS_ENV) $(PY) -m pytest test -q

run: $(STAMP)
	$(ROS_ENV) $(PY) -m wing_sim.ros.demo $(ARGS)

bench: $(STAMP)
	CI=1 $(ROS_ENV) $(PY) bench/node_timing.py $(ARGS)
