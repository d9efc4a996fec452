# Entry points for developers and CI. Nothing needs to be sourced or exported first.
#   make venv       create .venv and install requirements.txt (a no-op when nothing changed)
#   make test       ruff, then pytest
#   make run        default closed-loop run
#   make bench      every benchmarks/bench_*.py
#   make lint       ruff only
#   make clean      build outputs and caches (make distclean also removes .venv)

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python

# ament_index_python (share/ lookups) finds packages through AMENT_PREFIX_PATH: the venv
# prefix holds the ROS wheels and both packages of this repository. ROS logs stay in the tree.
ROS_ENV := AMENT_PREFIX_PATH=$(abspath $(VENV)) \
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
	ROS_LOG_DIR=$(abspath log/ros)

LINT_PATHS = $(wildcard src tests benchmarks)

INTERFACE_FILES := $(wildcard msg_defs/edt_interfaces/package.xml \
	msg_defs/edt_interfaces/CMakeLists.txt msg_defs/edt_interfaces/pyproject.toml \
	msg_defs/edt_interfaces/msg/*.msg msg_defs/edt_interfaces/srv/*.srv \
	msg_defs/edt_interfaces/action/*.action)
# The Python code is installed in editable mode: only packaging and installed data need a reinstall.
EDT_FILES := $(wildcard src/edt_tether/setup.py src/edt_tether/setup.cfg \
	src/edt_tether/package.xml src/edt_tether/edt_tether/config/*.yaml \
	launch_scripts/*.py launch_scripts/*.yaml src/edt_tether/launch/*.py src/edt_tether/scenarios/*.yaml \
	src/edt_tether/rviz/*.rviz src/edt_tether/foxglove/*.json)

# pip rebuilds a local package on every install, so each part of the venv has its own stamp and
# .venv/.installed says that all of requirements.txt is in.
STAMP := $(VENV)/.installed
STAMP_PINNED := $(VENV)/.installed-pinned
STAMP_INTERFACES := $(VENV)/.installed-edt_interfaces
STAMP_EDT := $(VENV)/.installed-edt_tether

.PHONY: venv test run bench lint clean distclean

venv: $(STAMP)

# A fresh Debian machine may lack python3-venv, the Python headers, cmake or g++: the
# script installs them with apt-get when run as root, or names them and stops.
$(VPY):
	./.ci/system-deps.sh $(PYTHON)
	$(PYTHON) -m venv $(VENV)

# Everything but the two local lines. COLCON_IGNORE keeps colcon from taking the wheels'
# share/*/package.xml for packages of a workspace that contains .venv.
$(STAMP_PINNED): requirements.txt | $(VPY)
	grep -v -E '^(\./|-e )' requirements.txt > $(VENV)/requirements-pinned.txt
	$(VPY) -m pip install -r $(VENV)/requirements-pinned.txt
	touch $(VENV)/COLCON_IGNORE $@

# Built against the venv itself (its build tools come from requirements.txt): twice as fast as
# pip's isolated build, and the generated C extension is compiled against the runtime numpy.
# AMENT_PREFIX_PATH and CMAKE_PREFIX_PATH are cleared so that a sourced ROS install cannot leak
# in; msg_defs/edt_interfaces/CMakeLists.txt then uses the prefix of the venv.
$(STAMP_INTERFACES): $(STAMP_PINNED) $(INTERFACE_FILES)
	env -u AMENT_PREFIX_PATH -u CMAKE_PREFIX_PATH -u _ROS_WHEELS_BOOTSTRAP_COMPLETE \
		$(VPY) -m pip install --no-build-isolation --no-deps ./msg_defs/edt_interfaces
	touch $@

# compat: a plain path in a .pth file instead of setuptools' import-hook finder, which every
# interpreter start would import (twice: the ROS wheels' bootstrapper re-executes Python).
# compileall: the tree's bytecode, read even where PYTHONDONTWRITEBYTECODE is set.
$(STAMP_EDT): $(STAMP_PINNED) $(EDT_FILES)
	$(VPY) -m pip install --no-deps -e ./src/edt_tether --config-settings editable_mode=compat
	$(VPY) -m compileall -q src/edt_tether/edt_tether > /dev/null
	touch $@

$(STAMP): $(STAMP_PINNED) $(STAMP_INTERFACES) $(STAMP_EDT)
	touch $@

lint: venv
	$(VENV)/bin/ruff check $(LINT_PATHS)

# pytest's exit code 5 (no test collected) fails the target like any other non-zero code.
# Every test on three pytest-xdist workers, one test file per worker at a time (TEST_WORKERS=0:
# one process), the ROS system tests too. Three on two cores because two left the machine 16-17 %
# idle (the tests' waits: discovery, join gates, lifecycle round trips); measured 2026-12-20 in
# the working tree, the xdist part: 2 workers 273 s (17 % idle) and 250 s (17 %), 3 workers 247,
# 221 and 233 s (5-6 % idle), all passing; 4 workers 237 s, and the supervision test's scheduled
# kill then came too late to leave a gap (the launcher starved). Each system test leases a ROS
# domain of its own, and the launcher's observer waits for every sample the nodes report written,
# so tests side by side neither share a graph nor lose steps (issue 12). The runs of marker
# `serial` (three realtime control runs: wall-clock deadlines every 10 ms; the supervision test
# whose scheduled kill the launcher must see on time) run first, one at a time, while numba
# compiles the batch kernel's entry point run_table beside them (43-54 s alone on a fresh clone,
# 63-66 s beside them, under 1 s from the cache). The second entry point, polish_rest_point (the
# equilibria of each prepared case, 17 s), is compiled by the first xdist test that needs it,
# under the same file lock (edt_tether.batch._compile_lock): the others wait instead of each
# compiling it, as two Dask workers of test_campaign and a worker did at once before 2026-12-20.
# Compiling it here too made this phase 78 s on a fresh clone, for no gain measured beside the
# host's noise (./.ci/run 5 min 38 s). They leave a core mostly idle: a fresh clone saves ~20 s,
# and the realtime runs passed beside the compile (44.8 and 46.4 s against 42-44 s alone). Beside
# the xdist workers the compile gained nothing (312 s against 54 s + 260 s one after the other),
# nor did starting them while the compile's last ~12 s ran (fresh clones: 5 min 14 s against 5 min
# 8 s for this order). Measured and not adopted (2026-12-20): test_install_tree's clean colcon
# build (44 s of an xdist worker on a fresh clone) made ahead beside the realtime runs, with the
# compile, both at nice 19: a fresh clone's ./.ci/run took 5 min 32 s (the compile 76 s beside the
# build instead of ~60 s; before, 5 min 8 s and 5 min 43 s), and with the compile at nice 10 a
# realtime maneuver missed its target (both cores busy: the realtime runs need one free).
TEST_WORKERS ?= 3
test: venv
	$(VENV)/bin/ruff check $(LINT_PATHS)
	mkdir -p log
	$(VPY) -c "import time; from edt_tether.batch import compiled_run_table as c; t = time.perf_counter(); c(); print(f'numba run_table ready in {time.perf_counter() - t:.0f} s')" \
		> log/numba-warm.txt 2>&1 & warm=$$!; \
	$(ROS_ENV) $(VPY) -m pytest -q -m serial tests/system; status=$$?; \
	wait $$warm || status=1; cat log/numba-warm.txt; exit $$status
	$(ROS_ENV) $(VPY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not serial" \
		tests/system tests/unit tests/integration

# The paper's Fig. 8 maneuver on the three ROS 2 nodes (lockstep): plot and JSON summary in run_output/.
run: venv
	mkdir -p run_output
	$(ROS_ENV) $(VENV)/bin/edt launch --mode lockstep --plot run_output/fig8.png \
		--summary run_output/summary.json

bench: venv
	@set -e; for f in $(sort $(wildcard benchmarks/bench_*.py)); do \
		echo "== $$f"; $(ROS_ENV) $(VPY) $$f; done

clean:
	rm -rf build install log .pytest_cache .ruff_cache
	find . -path ./$(VENV) -prune -o \( -name __pycache__ -o -name '*.egg-info' \) -type d -print \
		| xargs rm -rf

distclean: clean
	rm -rf $(VENV)
