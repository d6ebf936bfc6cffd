# Two commands do all the set-up on a fresh Debian machine with Python 3.11:
#   make run    set up, then calibrate the bundled synthetic cohort (writes out/calibration/)
#   make test   set up, then run the test suite
# `make bench` prints the speed figures.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup run run-cca test bench fmus clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@# gcc compiles the FMUs' C sources; ecospy (the "other tool" that runs our FMUs in the
	@# tests) needs Intel TBB at run time
	@{ command -v gcc >/dev/null && dpkg -s libtbb12 >/dev/null 2>&1; } || { \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq gcc libtbb12 >/dev/null; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	$(BIN)/cosim build-fmus
	touch $(STAMP)

fmus: setup
	$(BIN)/cosim build-fmus

run: setup
	$(BIN)/cosim calibrate data/cohort/synthetic_cohort.csv --out out/calibration

run-cca: setup
	$(BIN)/cosim run scenarios/single_artery_cca.yaml --out out/cca

test: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/cosim benchmark

clean:
	rm -rf $(VENV) out .pytest_cache
