# Two commands do all the set-up on a fresh Debian machine with Python 3.11:
#   make run    set up what running needs, then calibrate the bundled synthetic cohort
#               (writes out/calibration/)
#   make test   set up that and the test toolchain, then run the test suite
# `make bench` prints the speed figures.
#
# The set-up is in two parts, each with its stamp in the venv, so that `make test` after
# `make run` installs only the second part:
#   setup-run   Debian's libgomp1 (numba's threads run on GNU OpenMP), the venv, cosim and its
#               dependencies (pip install -e .), the solver's kernels compiled. No C compiler:
#               the FMUs are committed, built, in fmus/.
#   setup       setup-run, and what the tests and the FMU build need: gcc, Intel TBB (libtbb12,
#               for ecospy, the "other tool" that runs our FMUs in the tests), the cross compilers
#               of the FMUs' Windows and aarch64 binaries with wine64 and qemu-user to run them,
#               cmake and g++ (the test of fmpy's source build), and the test extra of
#               pyproject.toml (pytest, ecospy, import-linter...).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
RUN_STAMP  := $(VENV)/.installed-run
TEST_STAMP := $(VENV)/.installed-test
KERNELS := $(VENV)/.kernels
KERNEL_SOURCES := $(wildcard cosim/physics/*.py cosim/numerics/*.py) cosim/core/jit.py
RUN_PKGS   := libgomp1
# gcc is installed with its recommended packages (libc6-dev: the C library's headers); it also
# brings libatomic1, which libcosimpy (libcosim in the tests) needs; libtbb12 is for ecospy (Ecos)
CC_PKGS    := gcc libtbb12
CROSS_PKGS := gcc-mingw-w64-x86-64 gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user wine64 \
              cmake g++

# apt-get install the Debian packages $(1) unless all are installed (as root, else with sudo);
# $(2): extra options of apt-get install
define apt_install
@dpkg -s $(1) >/dev/null 2>&1 || { \
  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq \
    $(2) $(1) >/dev/null; }
endef

.PHONY: setup setup-run run run-cca test bench fmus clean

setup-run: $(RUN_STAMP) $(KERNELS)

setup: setup-run $(TEST_STAMP)

$(RUN_STAMP): pyproject.toml
	$(call apt_install,$(RUN_PKGS),--no-install-recommends)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e .
	touch $(RUN_STAMP)

# about 2.5 min of apt-get on a fresh machine
$(TEST_STAMP): $(RUN_STAMP)
	$(call apt_install,$(CC_PKGS))
	$(call apt_install,$(CROSS_PKGS),--no-install-recommends)
	$(BIN)/pip install -q -e '.[test]'
	touch $(TEST_STAMP)

# the solver's kernels: compiled here (and cached by numba), once per change of their sources,
# so that no run waits for them
$(KERNELS): $(RUN_STAMP) $(KERNEL_SOURCES)
	$(BIN)/python -m cosim.app.warmup
	touch $(KERNELS)

# rebuild fmus/ from modelica/ (cross compilers: the test set-up)
fmus: setup
	$(BIN)/cosim build-fmus

run: setup-run
	$(BIN)/cosim calibrate data/cohort/synthetic_cohort.csv --out out/calibration

run-cca: setup-run
	$(BIN)/cosim run scenarios/single_artery_cca.yaml --out out/cca

test: setup
	$(BIN)/python -m pytest -q -n auto   # one worker per core (pytest-xdist)

# the coupling benchmark compiles a C driver (gcc: the test set-up)
bench: setup
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) out .pytest_cache
