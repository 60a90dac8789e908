# The compiler matrix and the unit tests' line coverage (part of `make test`).
#
#   make matrix           core + app compiled with -Werror (the project's WARN flags, the C
#                         standard of the cell) in every cell of gcc, clang x -O0, -Os x C99,
#                         C11, plus a 32-bit host build (gcc -m32) when Debian's gcc-multilib
#                         installs; C99 cells in float with the firmware's sizes, C11 cells in
#                         double with the header defaults. Compile only.
#   make matrix-tests     the core's cmocka tests built and run in one non-default cell
#                         (clang -Os C11, double)
#   make coverage         line coverage of the core's cmocka tests over firmware/src (gcov),
#                         failing below COVERAGE_FLOOR percent
#
# Objects: build/matrix/<cell>/<source path>.o (with their .d).

MATRIX_SRC   := $(CORE_SRC) $(FW_APP_SRC)
MATRIX_WARN  := $(filter-out -std=c99,$(WARN))
MATRIX_CC_gcc   := $(HOST_CC)
MATRIX_CC_clang := clang-14
MATRIX_CC_gcc32 := $(HOST_CC) -m32
MATRIX_STD_c99  := -std=c99 -DAUVMPC_SINGLE_PRECISION $(FW_SIZES)
MATRIX_STD_c11  := -std=c11

# Debian's multilib for the 32-bit cell: installed once through tools/sysdeps.sh; where it
# cannot be installed the cell is skipped with a message (the stamp records the answer).
MATRIX_M32 := $(STAMPS)/matrix-m32
$(MATRIX_M32): tools/sysdeps.sh | $(STAMPS)/sysdeps
	@if bash tools/sysdeps.sh gcc-multilib >/dev/null 2>&1 && echo 'int x;' | $(HOST_CC) -m32 -x c -c - -o /dev/null; \
	  then echo yes > $@; else echo no > $@; \
	  echo "matrix: gcc-multilib cannot be installed here: the 32-bit cell is skipped"; fi

MATRIX_CELLS := $(foreach c,gcc clang,$(foreach o,O0 Os,$(foreach s,c99 c11,$(c)-$(o)-$(s))))
MATRIX_CELLS_M32 := gcc32-Os-c99 gcc32-O0-c11

# matrix_cell(cell, compiler, opt, std)
define matrix_cell
$(BUILD)/matrix/$(1)/%.o: %.c Makefile mk/matrix.mk | $(STAMPS)/sysdeps $(FW_MAVLINK_H)
	@mkdir -p $$(@D)
	@$(MATRIX_CC_$(2)) $(MATRIX_WARN) $(MATRIX_STD_$(4)) -$(3) $$(call obj_inc,$$<) $(DEPFLAGS) -c $$< -o $$@
MATRIX_OBJS_$(1) := $(patsubst %.c,$(BUILD)/matrix/$(1)/%.o,$(MATRIX_SRC))
endef
$(foreach cell,$(MATRIX_CELLS) $(MATRIX_CELLS_M32),$(eval $(call matrix_cell,$(cell),$(word 1,$(subst -, ,$(cell))),$(word 2,$(subst -, ,$(cell))),$(word 3,$(subst -, ,$(cell))))))

.PHONY: matrix matrix-m32 matrix-tests coverage
matrix: $(foreach cell,$(MATRIX_CELLS),$(MATRIX_OBJS_$(cell))) matrix-m32
	@echo "matrix: core + app ($(words $(MATRIX_SRC)) files) warning-free in $(words $(MATRIX_CELLS)) cells: $(MATRIX_CELLS)"

# The 32-bit cells, built by a second make when the multilib is there.
matrix-m32: $(MATRIX_M32)
	@if [ "$$(cat $(MATRIX_M32))" = yes ]; then \
	  $(MAKE) --no-print-directory $(foreach cell,$(MATRIX_CELLS_M32),$(MATRIX_OBJS_$(cell))) && \
	  echo "matrix: 32-bit host (gcc -m32) warning-free: $(MATRIX_CELLS_M32)"; \
	else echo "matrix: 32-bit cells skipped (no gcc-multilib)"; fi

# The core's own cmocka tests: those of CORE_TESTS that link the core alone (the drivers'
# tests of mk/stm32drv.mk, read after this fragment, link more: expanded when needed).
# (the drivers' tests and the boards' run-time helpers' test link sources
# beyond the core: mk/stm32drv.mk, mk/rt.mk run them under the sanitizers)
MATRIX_CORE_TESTS = $(filter-out $(patsubst %,tests/c/test_%.c,$(STM32DRV_TESTS)) tests/c/test_rt_helpers.c,$(CORE_TESTS))

# The core's cmocka tests in a non-default cell: clang -Os C11 (double).
MATRIX_TEST_CELL := clang-Os-c11
MATRIX_TEST_LIB  := $(BUILD)/matrix/$(MATRIX_TEST_CELL)/libauvmpc.a
$(MATRIX_TEST_LIB): $(patsubst %.c,$(BUILD)/matrix/$(MATRIX_TEST_CELL)/%.o,$(CORE_SRC))
	@rm -f $@ && ar rcs $@ $^
MATRIX_TEST_BINS = $(patsubst tests/c/%.c,$(BUILD)/matrix/$(MATRIX_TEST_CELL)/bin/%,$(MATRIX_CORE_TESTS))
$(BUILD)/matrix/$(MATRIX_TEST_CELL)/bin/%: $(BUILD)/matrix/$(MATRIX_TEST_CELL)/tests/c/%.o $(MATRIX_TEST_LIB)
	@mkdir -p $(@D)
	@$(MATRIX_CC_clang) $^ -lcmocka -lm -o $@
.SECONDEXPANSION:
matrix-tests: $$(MATRIX_TEST_BINS)
	@set -e; for t in $(MATRIX_TEST_BINS); do $$t >/dev/null 2>$$t.log || { cat $$t.log; exit 1; }; done; \
	  echo "matrix-tests: $(words $(MATRIX_TEST_BINS)) core test programs pass built with clang -Os -std=c11"

# Line coverage of the core's cmocka tests and the application's trajectory test (double,
# gcc -O0 --coverage): every test program runs, then gcov counts the lines of firmware/src
# they executed (tools/coverage.py). Measured 88.5 % (3393 of 3833 lines; the core's tests
# alone 76.7 %, under the 77.2 % floor of before, once the path's settled rows and the QP's
# rotated kernels came in: the path code, ref_*.c, is driven from the application's side;
# build_info.c, most of the spiral and the error names are not unit tested): the floor sits
# just under it, so that a change that leaves code untested fails.
COVERAGE_FLOOR ?= 88.3
COV_DIR  := $(BUILD)/cov
COV_OBJS := $(patsubst %.c,$(COV_DIR)/%.o,$(CORE_SRC))
$(COV_DIR)/%.o: %.c Makefile mk/matrix.mk | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	@$(HOST_CC) $(WARN) -O0 --coverage $(call obj_inc,$<) $(DEPFLAGS) -c $< -o $@
COV_BINS = $(patsubst tests/c/%.c,$(COV_DIR)/bin/%,$(MATRIX_CORE_TESTS))
$(COV_DIR)/bin/%: $(COV_DIR)/tests/c/%.o $(COV_OBJS)
	@mkdir -p $(@D)
	@$(HOST_CC) --coverage $^ -lcmocka -lm -o $@
# The application's trajectory test counts too: it drives the core's path code (ref_*.c)
# through firmware/app/trajectory.c, the only caller of most of it.
COV_APP_BINS = $(COV_DIR)/bin/app_test_trajectory
$(COV_DIR)/bin/app_test_trajectory: $(COV_DIR)/tests/app/test_trajectory.o $(COV_DIR)/firmware/app/trajectory.o $(COV_OBJS)
	@mkdir -p $(@D)
	@$(HOST_CC) --coverage $^ -lcmocka -lm -o $@
coverage: $$(COV_BINS) $$(COV_APP_BINS)
	@find $(COV_DIR) -name '*.gcda' -delete
	@set -e; for t in $(COV_BINS) $(COV_APP_BINS); do $$t >/dev/null 2>$$t.log || { cat $$t.log; exit 1; }; done
	@set -o pipefail; python3 tools/coverage.py --objdir $(COV_DIR) --floor $(COVERAGE_FLOOR) $(CORE_SRC) | tail -n 1

# The objects are kept (make would delete them as intermediates of the test programs, and
# gcov needs the coverage objects' notes).
.SECONDARY: $(patsubst tests/c/%.c,$(BUILD)/matrix/$(MATRIX_TEST_CELL)/tests/c/%.o,$(CORE_TESTS)) \
            $(patsubst tests/c/%.c,$(COV_DIR)/tests/c/%.o,$(CORE_TESTS)) $(COV_OBJS)

C_CHECKS += matrix matrix-tests coverage
