# auvmpc top-level build. `make sil` and `make test` set up everything they need
# on a fresh Debian machine (apt packages, .venv); a second run skips what is done.
# Each part of the project keeps its rules in mk/<part>.mk.

SHELL := /bin/bash
.DEFAULT_GOAL := help
.DELETE_ON_ERROR:

VENV      := .venv
PY        := $(VENV)/bin/python
BUILD     := build
OUT       := out
STAMPS    := $(BUILD)/stamps

HOST_CC   ?= gcc
ARM_CC    ?= arm-none-eabi-gcc
ARM_AR    ?= arm-none-eabi-ar
ARM_SIZE  ?= arm-none-eabi-size
ARM_FLAGS := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard

# The project's warning flags (C99, warnings as errors), for every C compile
# of project code.
WARN      := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror
OPT       := -O2

# Compile-time maxima of the firmware build (the paper's sizes); the host
# build keeps the header defaults (Np <= 60, Nc <= 10).
FW_SIZES  := -DAUVMPC_NP_MAX=40 -DAUVMPC_NC_MAX=4 -DAUVMPC_SOFT_STEPS_MAX=8

# Code generation of every Cortex-M4F compile (core, app, port, checks), in
# one place: float32 on the FPv4-SP, -Os, one section per function and datum.
# -DAUVMPC_INNER_FAST_ONLY: the inner model's fast kernels alone (docs/model.md), for flash.
ARM_CFLAGS := $(ARM_FLAGS) $(WARN) -Os -ffunction-sections -fdata-sections -DAUVMPC_SINGLE_PRECISION $(FW_SIZES) \
              -DAUVMPC_INNER_FAST_ONLY

# Every C compile writes its header dependencies next to its object (.d,
# included at the end of this file), so touching a header rebuilds exactly
# the objects that include it.
DEPFLAGS  := -MMD -MP

# The DroneCAN/SLCAN thruster link's sources (firmware/app: DroneCAN transport
# and reassembly, its message codecs, SLCAN): the one list the app, the CAN
# library and its tests use.
CAN_SRC   := firmware/app/dronecan.c firmware/app/dronecan_msg.c firmware/app/slcan.c

# The firmware application (firmware/app). The parameter table, the spiral
# and the thruster link (APP_PARTS) and the DroneCAN layers (CAN_SRC) are
# tested on their own; every other source there is the MAVLink application
# (APP_SRC: app.c, the API of app.h; the modules of its context, app_*.c and
# app_ctx.h; the MAVLink library's helpers compiled once, mavlink_lib.c): the
# one list the in-process app tests (mk/tests-app.mk) and the fuzz harnesses
# (mk/fuzz.mk) link, so that a new module file is in all of them.
APP_PARTS := firmware/app/params.c firmware/app/trajectory.c firmware/app/can_link.c firmware/app/can_slcan.c
APP_SRC   := $(filter-out $(CAN_SRC) $(APP_PARTS),$(sort $(wildcard firmware/app/*.c)))

# Debian packages needed by `make test` and `make sil`.
APT_PKGS  := gcc make gcc-arm-none-eabi libnewlib-arm-none-eabi libcmocka-dev cppcheck qemu-system-arm python3-venv clang-14 libclang-rt-14-dev libfuzzer-14-dev llvm-14

# Targets that `make test` runs before pytest; parts append to it.
C_CHECKS  :=

.PHONY: help setup sysdeps venv test test-fast typecheck sil bench firmware hil pil clean

help:
	@echo "make sil       paper scenarios x 3 controllers: tables, plots in out/sil/"
	@echo "make test      every test (C unit tests, embedded checks, mypy, pytest)"
	@echo "make test-fast the unit tests alone (pytest -m unit: host package and C core in process)"
	@echo "make bench     QP and controller benchmarks into out/bench/"
	@echo "make firmware  Cortex-M4F firmware build/mps2-an386/auvmpc-fw.elf"
	@echo "make posix-fw  POSIX firmware build/posix/auvmpc-fw"
	@echo "make hil       paper-current through the POSIX firmware"
	@echo "make pil       paper-current through the Cortex-M4F firmware under QEMU"

$(STAMPS):
	@mkdir -p $@

# Debian packages: installed with apt-get only when one is missing.
sysdeps: $(STAMPS)/sysdeps
$(STAMPS)/sysdeps: tools/sysdeps.sh | $(STAMPS)
	@bash tools/sysdeps.sh $(APT_PKGS)
	@touch $@

# Python virtual environment, refilled when a requirements file changes.
venv: $(STAMPS)/venv
$(STAMPS)/venv: requirements.txt requirements-dev.txt pyproject.toml | $(STAMPS)/sysdeps $(STAMPS)
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements-dev.txt
	@# The packages are used from the work tree: host/ (auvmpc) and . (hil_sim) on sys.path.
	@$(PY) -c 'import site,os; open(os.path.join(site.getsitepackages()[0],"auvmpc-worktree.pth"),"w").write(os.path.abspath("host")+"\n"+os.path.abspath(".")+"\n")'
	@touch $@

setup: $(STAMPS)/venv

# The parts, in this order (later fragments use earlier ones' variables):
MK_ORDER := core can fw hil board m4 mpc pil host bench readme tests-app
include $(patsubst %,mk/%.mk,$(MK_ORDER))
# Fragments not in the list (new parts) come after it, in alphabetical order.
include $(filter-out $(patsubst %,mk/%.mk,$(MK_ORDER)),$(sort $(wildcard mk/*.mk)))

# Pytest runs last, after the C checks every part registered in C_CHECKS and
# the type check, on PYTEST_JOBS workers (pytest-xdist; a test module stays on
# one worker, so its fixtures are shared as before; the makes that tests start
# run one at a time, tests/python/conftest.py). Much of the suite waits on
# emulators, sockets and lockstep peers, so two workers on two cores take
# about half the time of one. PYTEST_JOBS=0 runs it in this process. The 25
# slowest tests are listed at the end, so a run's log shows where its time went.
PYTEST_JOBS ?= 2
test: $(STAMPS)/venv $(C_CHECKS) native typecheck
	$(PY) -m pytest -q --durations=25 $(if $(filter-out 0,$(PYTEST_JOBS)),-n $(PYTEST_JOBS) --dist loadfile) tests/python

# The unit tests alone (markers: tests/python/conftest.py), under a minute.
test-fast: $(STAMPS)/venv native
	$(PY) -m pytest -q -m unit tests/python

# mypy over host/ and hil_sim/ (configuration in pyproject.toml).
typecheck: $(STAMPS)/venv
	$(PY) -m mypy

clean:
	rm -rf $(BUILD) $(OUT) host/auvmpc/native/_auvmpc_*.so host/auvmpc/native/_auvmpc_*.c

# Benchmarks: every part appends its targets to BENCH_TARGETS.
bench: $(STAMPS)/venv $(BENCH_TARGETS)

# The compiler-generated header dependencies of every object built so far.
-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
