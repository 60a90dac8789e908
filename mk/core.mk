# Core library (firmware/include, firmware/src): built once per configuration
# into build/core/<config>/libauvmpc.a, which the cmocka tests, the cffi
# binding, the benchmarks and the firmware link; its cmocka tests under
# ASan/UBSan, the embedded checks (no heap/stdio symbols, cppcheck).
#
# Objects of every configuration live in build/obj/<config>/<source path>.o
# (one pattern rule per configuration, for core, app, port, test and bench
# sources alike), each with its .d (DEPFLAGS); the objects also depend on the
# Makefile and this fragment, where their flags are written.

CORE_SRC   := $(sort $(wildcard firmware/src/*.c))
# The core's parts (docs/design.md has the map): the controller (settings,
# the two loops, the inner model, the current, the constraints, the
# condensing), the QP solver, the references. The fuzz coverage reports and
# the QP harness take their sources from here.
CORE_MPC_SRC := $(addprefix firmware/src/,settings.c controller.c mpc_solve.c mpc_util.c attitude.c outer.c inner_model.c inner.c \
                current.c constraints.c condense.c condense_tail.c)
CORE_QP_SRC  := $(sort $(wildcard firmware/src/qp*.c)) firmware/src/linalg.c firmware/src/linalg_rot.c
CORE_REF_SRC := $(sort $(wildcard firmware/src/ref*.c))
CORE_HDR   := $(sort $(wildcard firmware/include/auvmpc/*.h))
CORE_INC   := -Ifirmware/include
CORE_TESTS := $(sort $(wildcard tests/c/test_*.c))

SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -g -O1

# The cffi extension modules: the flags the Python build of the extension
# used to compile the core with (this Python's CFLAGS, -fPIC, then
# build_ffi.py's -std=c99 -O2 -fno-fast-math; the last -O wins), plus the
# project's warnings, which do not change the code.
NATIVE_CFLAGS := -DNDEBUG -g -fwrapv -O3 -fPIC $(WARN) -O2 -fno-fast-math

# The stack and call-graph reports that the M4F footprint tool reads; -g only
# adds debug sections: the code is the same.
ARM_REPORT := -g -fstack-usage -fcallgraph-info=su

# Configurations: compiler and code-generation flags.
#   host-*      the host library (core-nm, QP harness)
#   fw-*        the firmware's sizes on the host (POSIX firmware: float; its double twin for HIL)
#   arm-float   the Cortex-M4F (the firmware ELF links this library)
#   san-*       cmocka tests under ASan/UBSan; san-fw-* the same with the firmware's sizes
#   native-*    the cffi binding (position independent)
CFG_host-double   := $(HOST_CC) $(WARN) $(OPT)
CFG_host-float    := $(HOST_CC) $(WARN) $(OPT) -DAUVMPC_SINGLE_PRECISION
CFG_fw-double     := $(HOST_CC) $(WARN) $(OPT) $(FW_SIZES)
CFG_fw-float      := $(HOST_CC) $(WARN) $(OPT) -DAUVMPC_SINGLE_PRECISION $(FW_SIZES)
CFG_arm-float     := $(ARM_CC) $(ARM_CFLAGS) $(ARM_REPORT)
CFG_san-double    := $(HOST_CC) $(WARN) $(SAN)
CFG_san-float     := $(HOST_CC) $(WARN) $(SAN) -DAUVMPC_SINGLE_PRECISION
CFG_san-fw-double := $(HOST_CC) $(WARN) $(SAN) $(FW_SIZES)
CFG_san-fw-float  := $(HOST_CC) $(WARN) $(SAN) -DAUVMPC_SINGLE_PRECISION $(FW_SIZES)
CFG_native-double := $(HOST_CC) $(NATIVE_CFLAGS)
CFG_native-float  := $(HOST_CC) $(NATIVE_CFLAGS) -DAUVMPC_SINGLE_PRECISION
CONFIGS := host-double host-float fw-double fw-float arm-float san-double san-float san-fw-double san-fw-float \
           native-double native-float

cfg_ar = $(if $(filter arm-%,$(1)),$(ARM_AR),ar)

# Include directories by the source's directory (expanded at recipe time:
# FW_INC is set by mk/fw.mk).
obj_inc = $(strip $(if $(filter firmware/src/% bench/%,$(1)),$(CORE_INC), \
          $(if $(filter tests/c/%,$(1)),$(CORE_INC) -Itests/c, \
          $(if $(filter tests/app/%,$(1)),$(CORE_INC) -Ifirmware/app, \
          $(FW_INC)$(if $(filter firmware/ports/posix/%,$(1)), -Ifirmware/ports/posix)))))

# obj_of(config, sources): their objects in that configuration.
obj_of = $(patsubst %.c,$(BUILD)/obj/$(1)/%.o,$(2))

# ARM_HOT_SRC: core sources compiled with ARM_HOT_OPT on the Cortex-M4F
# (the rest keeps -Os for flash). The last -O wins; -std=c99 keeps
# -ffp-contract=off (and VMLA rounds its product), so no level fuses or
# reorders float operations: the same bits at any level. Measured per file
# (docs/firmware-m4.md, "Cost of a controller step"): only the dense
# kernels (the Cholesky factor, the dot products) are faster at -O2; the
# condensing's written-out kernels, the inner loop and the QP's other files
# are slower or gain too little for their flash. linalg_rot.c (the norms,
# L^-T and the rotations: the QP's main path, not the steady step's fast
# path) stays at -Os: 764 B less flash.
ARM_HOT_SRC ?= firmware/src/linalg.c
ARM_HOT_OPT ?= -O2
obj_hot = $(if $(filter arm-%,$(1)),$(if $(filter $(2),$(ARM_HOT_SRC)),$(ARM_HOT_OPT)))

define obj_config
$(BUILD)/obj/$(1)/%.o: %.c Makefile mk/core.mk | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$$(CFG_$(1)) $$(call obj_hot,$(1),$$<) $$(call obj_inc,$$<) $(DEPFLAGS) -c $$< -o $$@
$(BUILD)/core/$(1)/libauvmpc.a: $(call obj_of,$(1),$(CORE_SRC))
	@mkdir -p $$(@D) && rm -f $$@
	$(call cfg_ar,$(1)) rcs $$@ $$^
endef
$(foreach c,$(CONFIGS),$(eval $(call obj_config,$(c))))

# core_lib(config): the core library of that configuration.
core_lib = $(BUILD)/core/$(1)/libauvmpc.a

CORE_VARIANTS := host-double host-float arm-float
CORE_LIBS := $(foreach v,$(CORE_VARIANTS),$(call core_lib,$(v)))

.PHONY: core core-tests core-nm core-cppcheck core-size native
core: $(CORE_LIBS)

# cmocka tests: each tests/c/test_X.c is compiled once per precision and
# linked with the core library of that precision (san-double, san-float).
define core_test
$(BUILD)/tests/$(2)/$(notdir $(basename $(1))): $(call obj_of,san-$(2),$(1)) $(call core_lib,san-$(2))
	@mkdir -p $$(@D)
	$(HOST_CC) $(SAN) $$^ -lcmocka -lm -o $$@
CORE_TEST_BINS += $(BUILD)/tests/$(2)/$(notdir $(basename $(1)))
endef
$(foreach t,$(CORE_TESTS),$(eval $(call core_test,$(t),double)))
$(foreach t,$(CORE_TESTS),$(eval $(call core_test,$(t),float)))

core-tests: $(CORE_TEST_BINS)
	@set -e; for t in $(CORE_TEST_BINS); do echo "== $$t"; ASAN_OPTIONS=detect_leaks=1 $$t; done

# No heap and no stdio in the core or the firmware application: checked on the
# objects the compiler produced, not by reading sources.
FORBIDDEN_SYMS := malloc calloc realloc free printf fprintf sprintf snprintf puts fopen fwrite
core-nm: $(CORE_LIBS)
	@bash tools/check_symbols.sh $(CORE_LIBS) -- $(FORBIDDEN_SYMS)

core-cppcheck: | $(STAMPS)/sysdeps
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	  --std=c99 --inline-suppr $(CORE_INC) firmware/src

core-size: $(call core_lib,arm-float)
	$(ARM_SIZE) -t $<

# Size limits: no file above 700 lines, no function above 100
# (tools/check_size.py) over the core and the firmware application.
SIZE_CHECK_DIRS ?= firmware/src firmware/app
SIZE_FILE_MAX   := 700
SIZE_FUNC_MAX   := 100
.PHONY: size-check
size-check:
	@python3 tools/check_size.py --file-max $(SIZE_FILE_MAX) --func-max $(SIZE_FUNC_MAX) $(SIZE_CHECK_DIRS)

C_CHECKS += core core-tests core-nm core-cppcheck size-check

# cffi binding (API mode): one extension module per precision, linked with
# the native-double / native-float core library; its cdef comes from the
# public headers (a header's change rebuilds it).
NATIVE_LIBS  := $(call core_lib,native-double) $(call core_lib,native-float)
NATIVE_STAMP := $(STAMPS)/native
native: $(NATIVE_STAMP)
$(NATIVE_STAMP): $(NATIVE_LIBS) $(CORE_HDR) host/auvmpc/native/build_ffi.py | $(STAMPS)/venv
	$(PY) host/auvmpc/native/build_ffi.py --lib double=$(call core_lib,native-double) \
	  --lib float=$(call core_lib,native-float)
	@touch $@

# Old names, kept for fragments written against them (mk/*.mk of other
# work); not used by the listed fragments. New rules should link
# $(call core_lib,<config>) instead of compiling CORE_SRC again.
core_cc_host-double := $(CFG_host-double) $(CORE_INC)
core_cc_host-float  := $(CFG_host-float) $(CORE_INC)
core_cc_arm-float   := $(ARM_CC) $(ARM_CFLAGS) $(CORE_INC)
