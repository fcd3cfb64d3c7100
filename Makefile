# Two commands on a fresh Debian 12 machine, as root:  make demo  |  make test
# Both bootstrap .venv (apt + pip) when it is missing.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.bootstrapped
BENCH_STAMP := $(VENV)/.bench-deps
PYTHON ?= python3

# DDS stays on this machine; each entry point picks its own domain.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
HPP_LIB = $(shell $(PY) -c 'import sysconfig,os;print(os.path.join(sysconfig.get_paths()["purelib"],"cmeel.prefix","lib"))' 2>/dev/null)

.PHONY: all venv test demo bench clean

all: test

venv: $(STAMP)

$(STAMP): requirements.txt requirements-colcon.txt setup.py package.xml
	@if ! dpkg -s libcdd-dev libgmp-dev python3-venv python3-dev build-essential >/dev/null 2>&1; then \
	  echo "== apt: libcdd-dev libgmp-dev python3-dev build-essential (pycddlib is built from source)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    libcdd-dev libgmp-dev python3-venv python3-dev build-essential >/dev/null; fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip setuptools wheel
	$(PIP) install -q -r requirements.txt
	$(PIP) install -q -r requirements-colcon.txt
	$(PIP) install -q -e .
	@touch $@

$(BENCH_STAMP): $(STAMP) requirements-bench.txt
	$(PIP) install -q -r requirements-bench.txt
	@touch $@

# Whole modules on TEST_WORKERS pytest-xdist workers (a module's fixtures, processes and
# ROS domains stay in one worker; each worker claims its own block of domains).
TEST_WORKERS ?= 2

test: $(STAMP)
	ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-61} $(PY) -m pytest -q test -n $(TEST_WORKERS) --dist loadfile

# The core demo (when present), then the ROS node: started in the background with
# config/params.yaml, driven by the demo client, stopped with SIGINT (also on failure).
demo: $(STAMP)
	@export ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-62}; \
	if [ -f robust_equilibrium_ros/demo.py ]; then $(PY) -m robust_equilibrium_ros.demo || exit $$?; fi; \
	mkdir -p log; \
	echo "== equilibrium_node --ros-args --params-file config/params.yaml (log: log/demo_node.log)"; \
	$(VENV)/bin/equilibrium_node --ros-args --params-file config/params.yaml >log/demo_node.log 2>&1 & \
	node=$$!; trap 'kill -INT $$node 2>/dev/null; wait $$node' EXIT; \
	$(VENV)/bin/equilibrium_demo_client; status=$$?; \
	kill -INT $$node; wait $$node; node_status=$$?; trap - EXIT; \
	echo "== node stopped (exit $$node_status)"; \
	if [ $$status -ne 0 ] || [ $$node_status -ne 0 ]; then tail -20 log/demo_node.log; exit 1; fi

bench: $(BENCH_STAMP)
	ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-63} LD_LIBRARY_PATH=$(HPP_LIB):$$LD_LIBRARY_PATH \
	  $(PY) -m benchmarks.run_all

clean:
	rm -rf $(VENV) build install log *.egg-info .pytest_cache
