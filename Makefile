# dcm_walking -- two commands: `make walk` and `make test` (both create .venv if needed).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python

.PHONY: venv walk test test-all bench clean tf2_msgs

$(VENV)/.installed: requirements.txt requirements.lock setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt -c requirements.lock
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	touch $@

venv: $(VENV)/.installed

# Optional: live /tf for RViz / Foxglove (tf2_msgs is not on the package index). Builds it from its
# .msg files with the rosidl toolchain wheels; needs gcc, g++, make, Python headers; 1-3 min.
# Without it, the bags still carry /tf (the recorder writes it from the states).
tf2_msgs: venv
	scripts/build_tf2_msgs.sh $(VENV)

# Default walk: iCub straight at 0.3 m/s (the issue's default), instantaneous DCM law,
# position-controlled (paper's best row); 14 s of walking, then stop and stand.
walk: venv
	$(PY) scripts/walk.py --speed 0.3 --duration 20 --stop-before-end 5

# Default test suite (slow tests excluded). pytest's exit code 5 ("no tests ran") is a failure.
test: venv
	$(PY) -m pytest -q -p no:cacheprovider; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: pytest collected no tests"; exit 1; fi; exit $$rc

test-all: venv
	$(PY) -m pytest -q -p no:cacheprovider -m "" ; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: pytest collected no tests"; exit 1; fi; exit $$rc

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
