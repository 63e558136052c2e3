# chatter_monitor: set-up, test and demo targets. `make test` works from a fresh clone.

VENV ?= .venv
PYTHON3 ?= python3
PY = $(VENV)/bin/python
VENV_ABS := $(abspath $(VENV))

# ROS 2 environment for every recipe. DDS discovery stays on loopback and in a domain of its
# own, so nothing reaches the machine's network interfaces or other people's ROS graphs.
export ROS_AUTOMATIC_DISCOVERY_RANGE = LOCALHOST
ROS_DOMAIN_ID ?= 61
export ROS_DOMAIN_ID
export RMW_IMPLEMENTATION = rmw_fastrtps_cpp
# The venv is the ament prefix: ament_index_python finds the package (and its executables under
# lib/chatter_monitor/) there, as `ros2 run` would in a colcon install space.
export AMENT_PREFIX_PATH := $(VENV_ABS)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))
# The ROS wheels re-exec Python once to set LD_LIBRARY_PATH, guarded by this variable; never
# inherit the guard from a caller that ran another environment's Python.
unexport _ROS_WHEELS_BOOTSTRAP_COMPLETE

STAMP = $(VENV)/.installed
LAYOUT_STAMP = $(VENV)/.ament_layout
CONFIG_FILES := $(shell find config -type f 2>/dev/null)

.PHONY: venv demo test lint bench soak figures accuracy bags clean distclean

venv: $(STAMP) $(LAYOUT_STAMP)

# Editable install: code edits take effect without re-running this.
$(STAMP): setup.py setup.cfg package.xml requirements.txt tools/install_ament_layout.py
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -r requirements.txt
	$(PY) -m pip install -e .
	$(PY) tools/install_ament_layout.py
	touch $@ && touch -r $@ $(LAYOUT_STAMP)

# Re-lay the ament symlinks (cheap) when config files come or go, without a pip reinstall.
$(LAYOUT_STAMP): $(STAMP) $(wildcard config) $(CONFIG_FILES)
	$(PY) tools/install_ament_layout.py
	touch $@

# The one-point report at both ends of the reference region; then the chatter session
# analysed offline (report in out/demo/braking_turn_chatter) and its first 5 s replayed, at half
# speed, through a live chatter_monitor_node running on sim time, which is ended after it.
demo: venv
	$(VENV)/bin/chatter_analyze --operating-point examples/operating_points/region_start.yaml
	$(VENV)/bin/chatter_analyze --operating-point examples/operating_points/region_end.yaml
	$(VENV)/bin/chatter_analyze bags/braking_turn_chatter --out out/demo/braking_turn_chatter
	$(PY) -m chatter_monitor.bag.demo out/demo/braking_turn_chatter --duration 5 --rate 0.5

test: venv
	$(PY) -m ruff check .
	$(PY) -m pytest -q test

lint: venv
	$(PY) -m ruff check .

# The performance figures, each beside its floor in the same run: the table, then one JSON line.
# About 10 minutes on this machine (the 30-minute session's analysis and 60 s of load on
# the live node); the first run also tiles the long sessions into out/bench/bags/ (cached).
bench: venv
	$(PY) -m bench

# The live node under the 4 x 1 kHz load for 10 minutes (RSS growth, lost messages, missed
# cycles), beside the bare subscribers (60 s each). About 13 minutes.
soak: venv
	$(PY) -m bench --parts node --node-seconds 600

figures: venv
	$(PY) -m validation

# The observed-mode estimator against the truth (docs/observed_mode.md): held operating
# points ridden on the bundled road, the table printed, the figure drawn. About 25 minutes
# the first time; the rides are kept in out/observed_mode_accuracy/.
accuracy: venv
	$(PY) -m validation.observed_mode_accuracy

# The bundled sessions (bags/README.md), regenerated bit for bit from the manoeuvre files and
# their seeds: braking_turn with the chatter setup and with the stabilising change, and
# straight_braking, on the manoeuvre files' road. About 8 minutes (the road's sums of cosines).
bags: venv
	$(VENV)/bin/chatter_simulate config/manoeuvres/braking_turn.yaml \
	    --out bags/braking_turn_chatter --force
	$(VENV)/bin/chatter_simulate config/manoeuvres/braking_turn.yaml --change c_s=1000 \
	    --out bags/braking_turn_stable --force
	$(VENV)/bin/chatter_simulate config/manoeuvres/straight_braking.yaml \
	    --out bags/straight_braking --force

clean:
	rm -rf build install log *.egg-info .pytest_cache .ruff_cache .hypothesis
	find $(CURDIR) -path $(VENV_ABS) -prune -o -type d -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) out
