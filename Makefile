# slung — one-command set-up, build, demo and test (README.md).
# `make demo` and `make test` each bootstrap what is missing: .venv, ROS 2 wheels, colcon build.
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
PYTHON ?= python3
VENV := .venv
VENV_STAMP := $(VENV)/.slung-installed
BUILD_STAMP := install/.slung-built
# Run a command in the workspace environment (venv + ROS prefix + install overlay).
IN_ENV := source tools/env.sh &&
# A sourced /opt/ros/jazzy takes the place of the PyPI wheels (docs/setup.md).
# It has its own tf2_msgs too; the wheels have none, so the workspace builds src/tf2_msgs.
ifeq ($(ROS_DISTRO),jazzy)
ROS_REQUIREMENTS :=
COLCON_SKIP := --packages-skip tf2_msgs
else
ROS_REQUIREMENTS := requirements/ros-wheels.txt
COLCON_SKIP :=
endif
SRC_FILES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc' 2>/dev/null)
PYTEST_ARGS ?=
# The suite runs on a pytest-xdist worker per core, a test file to a worker (its module fixtures
# built once), the heaviest files first (conftest.py); each worker's graphs get their own ROS
# domains (conftest.py).
TEST_WORKERS ?= $(shell nproc)
# The tests write bags of tens of MB each: on a RAM disk where there is one, so that a slow disk
# does not set the pace of the suite.
TEST_TMP := $(shell test -d /dev/shm -a -w /dev/shm && echo /dev/shm/slung-pytest-$$(id -u))

.PHONY: help setup build demo test bench lint clean distclean

help:
	@echo "make demo   # set up, build, and run the demo (see README.md)"
	@echo "make test   # set up, build, and run every test"
	@echo "make build | setup | bench | lint | clean | distclean"

setup: $(VENV_STAMP)

$(VENV_STAMP): requirements/python.txt requirements/test.txt requirements/radar.txt $(ROS_REQUIREMENTS)
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -r requirements/python.txt -r requirements/test.txt -r requirements/radar.txt $(addprefix -r ,$(ROS_REQUIREMENTS))
	$(if $(ROS_REQUIREMENTS),$(VENV)/bin/python tools/fix_wheel_cmake.py $(VENV))
	touch $@

build: $(BUILD_STAMP)

$(BUILD_STAMP): $(VENV_STAMP) $(SRC_FILES) colcon.meta
	SLUNG_SKIP_OVERLAY=1 $(IN_ENV) colcon --log-base log build --base-paths src --metas colcon.meta $(COLCON_SKIP) \
	  --event-handlers console_cohesion+ summary+ --cmake-args -DBUILD_TESTING=OFF -Wno-dev
	$(IN_ENV) python tools/warm_kernels.py
	touch $@

DEMO_OUT ?= bags/demo

demo: $(BUILD_STAMP)
	./slung run thesis_step --set controller.mode=io --out $(DEMO_OUT)/thesis_step-io --force
	./slung run thesis_step --set controller.mode=fo --out $(DEMO_OUT)/thesis_step-fo --force
	./slung approx --out $(DEMO_OUT)/approx > /dev/null
	$(IN_ENV) python tools/demo.py $(DEMO_OUT)/pendulum_rig
	@echo
	@echo "demo outputs:"
	@echo "  $(DEMO_OUT)/thesis_step-io/{bag,summary.json,report.md,*.png}   IO controller, thesis_step"
	@echo "  $(DEMO_OUT)/thesis_step-fo/{bag,summary.json,report.md,*.png}   FO controller, thesis_step"
	@echo "  $(DEMO_OUT)/approx/approx.md                                    Oustaloup / CFE / Matsuda Bode comparison"
	@echo "  $(DEMO_OUT)/pendulum_rig/                                       the plant alone: fixed-drone rig swing"

test: $(BUILD_STAMP)
	$(IN_ENV) python -m pytest -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder $(if $(TEST_TMP),--basetemp=$(TEST_TMP)) $(PYTEST_ARGS)

bench: $(BUILD_STAMP)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -r requirements/bench.txt
	$(IN_ENV) python bench/plant.py
	$(IN_ENV) python bench/control.py
	$(IN_ENV) python bench/lidar.py
	$(IN_ENV) python bench/ekf.py
	$(IN_ENV) python bench/tune.py
	$(IN_ENV) python bench/transport.py
	$(IN_ENV) python bench/graph.py
	$(IN_ENV) python bench/live.py

lint: $(VENV_STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf build install log

distclean: clean
	rm -rf $(VENV)
