# Coverage-guided fuzzing (tests/fuzz/, docs/fuzzing.md): clang's libFuzzer
# with AddressSanitizer and UBSan (float-cast-overflow included), the
# firmware's precision and sizes (float, FW_SIZES).
#
#   make fuzz [FUZZ_S=N]   every harness for N seconds (default 60) on a copy
#                          of its committed seeds: executions/s, total
#                          executions, line coverage of its target (llvm-cov)
#                          -> out/fuzz/report.txt; a benchmark, never pass/fail
#                          beyond a finding (a crash or a broken invariant)
#   make fuzz-smoke        each harness for FUZZ_SMOKE_S seconds (in make test)
#   make fuzz-build        the harnesses only
#
# A finding leaves its input in build/fuzz/findings/NAME/ (crash-*, ...);
# `build/fuzz/NAME FILE` replays it.

# The clang packages are in APT_PKGS too; this stamp also installs them on a
# machine whose $(STAMPS)/sysdeps predates them.
FUZZ_APT     := clang-14 libclang-rt-14-dev libfuzzer-14-dev llvm-14
$(STAMPS)/sysdeps-clang: tools/sysdeps.sh | $(STAMPS)
	@bash tools/sysdeps.sh $(FUZZ_APT)
	@touch $@

FUZZ_CC      ?= clang-14
FUZZ_PROFDATA ?= llvm-profdata-14
FUZZ_COV     ?= llvm-cov-14
FUZZ_S       ?= 60
FUZZ_SMOKE_S ?= 4
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_NAMES   := mavlink storage slcan dronecan can_link qp controller

FUZZ_SAN     := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
FUZZ_DEFS    := -DAUVMPC_SINGLE_PRECISION $(FW_SIZES)
FUZZ_INC      = -Ifirmware/include -Ifirmware/app -Itests/fuzz -isystem $(FW_PROTO_DIR)/c/auvmpc
# Project code compiles warning-free under clang too; -Wno-unused-function:
# the harnesses' shared helpers (app_harness.h) are not all called by each.
FUZZ_CFLAGS   = -std=c99 -g -O1 -fno-omit-frame-pointer -Wall -Wextra -Werror -Wno-unused-function $(FUZZ_DEFS) $(FUZZ_INC)

# What each harness links besides its own file (the app's modules, APP_SRC,
# for the mavlink and storage harnesses, which reach the app's context
# through app_harness.h).
FUZZ_APP_LIB  := $(APP_SRC) firmware/app/params.c firmware/app/trajectory.c tests/fuzz/fake_hal.c $(CORE_SRC)
fuzz_src_mavlink    := $(FUZZ_APP_LIB)
fuzz_src_storage    := $(FUZZ_APP_LIB) firmware/ports/posix/store_copies.c
fuzz_src_slcan      := firmware/app/slcan.c firmware/src/util.c
fuzz_src_dronecan   := firmware/app/dronecan.c firmware/app/dronecan_msg.c firmware/src/util.c
fuzz_src_can_link   := firmware/app/can_link.c firmware/app/can_slcan.c $(CAN_SRC) tests/fuzz/fake_hal.c $(CORE_SRC)
fuzz_src_qp         := $(CORE_SRC)
fuzz_src_controller := firmware/app/params.c $(CORE_SRC)
# The files whose line coverage each harness reports.
fuzz_cov_mavlink    := $(filter-out %/mavlink_lib.c,$(APP_SRC))
fuzz_cov_storage    := firmware/app/params.c firmware/app/app_store.c firmware/ports/posix/store_copies.c
fuzz_fn_storage     := app_store_load app_apply_settings
fuzz_cov_slcan      := firmware/app/slcan.c
fuzz_cov_dronecan   := firmware/app/dronecan.c firmware/app/dronecan_msg.c
fuzz_cov_can_link   := firmware/app/can_link.c
fuzz_cov_qp         := $(filter-out firmware/src/linalg%.c,$(CORE_QP_SRC))
fuzz_cov_controller := $(CORE_MPC_SRC)

# (mk/fw.mk, which makes the mavgen headers, is read after this file: their
# path is written out here so that a fresh clone generates them first.)
FUZZ_DEPS := $(wildcard tests/fuzz/*.h) $(wildcard firmware/app/*.[ch]) $(wildcard firmware/ports/posix/store_copies.[ch]) \
             $(CORE_SRC) $(CORE_HDR) \
             $(wildcard firmware/src/*.h) $(BUILD)/protocol/c/auvmpc/mavlink.h mk/fuzz.mk

# Objects per flavour: san (libFuzzer + sanitizers) and cov (libFuzzer's
# driver + source-based coverage, no sanitizers), so that a source shared by
# several harnesses is compiled once.
fuzz_flags_san := $(FUZZ_SAN) -fsanitize=fuzzer-no-link
fuzz_flags_cov := -fprofile-instr-generate -fcoverage-mapping -fsanitize=fuzzer-no-link
$(FUZZ_DIR)/obj-san/%.o: %.c $(FUZZ_DEPS) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(fuzz_flags_san) -c $< -o $@
$(FUZZ_DIR)/obj-cov/%.o: %.c $(FUZZ_DEPS) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(fuzz_flags_cov) -c $< -o $@

define fuzz_harness
$(FUZZ_DIR)/$(1): $(FUZZ_DIR)/obj-san/tests/fuzz/fuzz_$(1).o $(patsubst %.c,$(FUZZ_DIR)/obj-san/%.o,$(fuzz_src_$(1)))
	$(FUZZ_CC) $(FUZZ_SAN) -fsanitize=fuzzer $$^ -lm -o $$@
$(FUZZ_DIR)/cov/$(1): $(FUZZ_DIR)/obj-cov/tests/fuzz/fuzz_$(1).o $(patsubst %.c,$(FUZZ_DIR)/obj-cov/%.o,$(fuzz_src_$(1)))
	@mkdir -p $$(@D)
	$(FUZZ_CC) -fprofile-instr-generate -fcoverage-mapping -fsanitize=fuzzer $$^ -lm -o $$@
endef
$(foreach h,$(FUZZ_NAMES),$(eval $(call fuzz_harness,$(h))))

FUZZ_BINS := $(addprefix $(FUZZ_DIR)/,$(FUZZ_NAMES))

.PHONY: fuzz fuzz-build fuzz-smoke
fuzz-build: $(FUZZ_BINS)

# Smoke run (part of make test): every harness a few seconds on a scratch
# copy of its seeds; a crash or broken invariant fails the target.
fuzz-smoke: $(FUZZ_BINS)
	@bash tests/fuzz/run.sh smoke $(FUZZ_SMOKE_S) $(FUZZ_DIR) $(FUZZ_NAMES)

# Campaign: longer runs, then the line coverage of each harness's corpus.
fuzz: $(FUZZ_BINS) $(addprefix $(FUZZ_DIR)/cov/,$(FUZZ_NAMES))
	@mkdir -p $(OUT)/fuzz
	@FUZZ_PROFDATA=$(FUZZ_PROFDATA) FUZZ_COV=$(FUZZ_COV) \
	  $(foreach h,$(FUZZ_NAMES),FUZZ_COV_$(h)="$(fuzz_cov_$(h))" FUZZ_FN_$(h)="$(fuzz_fn_$(h))") \
	  bash tests/fuzz/run.sh campaign $(FUZZ_S) $(FUZZ_DIR) $(FUZZ_NAMES) | tee $(OUT)/fuzz/report.txt

C_CHECKS += fuzz-smoke
