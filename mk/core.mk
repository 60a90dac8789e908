# Core library (firmware/include, firmware/src): builds in double and float on
# the host and in float for the Cortex-M4F, its cmocka tests under ASan/UBSan,
# the embedded checks (no heap/stdio symbols, cppcheck) and the cffi binding.

CORE_SRC   := $(sort $(wildcard firmware/src/*.c))
CORE_HDR   := $(sort $(wildcard firmware/include/auvmpc/*.h))
CORE_INC   := -Ifirmware/include
CORE_TESTS := $(sort $(wildcard tests/c/test_*.c))

CORE_VARIANTS := host-double host-float arm-float
core_cc_host-double := $(HOST_CC) $(WARN) $(OPT) $(CORE_INC)
core_cc_host-float  := $(HOST_CC) $(WARN) $(OPT) $(CORE_INC) -DAUVMPC_SINGLE_PRECISION
core_cc_arm-float   := $(ARM_CC) $(ARM_FLAGS) $(WARN) -Os -ffunction-sections -fdata-sections $(CORE_INC) -DAUVMPC_SINGLE_PRECISION $(FW_SIZES)
core_ar_host-double := ar
core_ar_host-float  := ar
core_ar_arm-float   := arm-none-eabi-ar

define core_variant
$(BUILD)/core/$(1)/%.o: firmware/src/%.c $(CORE_HDR) | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$$(core_cc_$(1)) -c $$< -o $$@
$(BUILD)/core/$(1)/libauvmpc.a: $(patsubst firmware/src/%.c,$(BUILD)/core/$(1)/%.o,$(CORE_SRC))
	@rm -f $$@
	$$(core_ar_$(1)) rcs $$@ $$^
endef
$(foreach v,$(CORE_VARIANTS),$(eval $(call core_variant,$(v))))

CORE_LIBS := $(foreach v,$(CORE_VARIANTS),$(BUILD)/core/$(v)/libauvmpc.a)

.PHONY: core core-tests core-nm core-cppcheck core-size native
core: $(CORE_LIBS)

# cmocka tests: each tests/c/test_X.c is linked with the core sources, in
# double and in float, under AddressSanitizer and UBSan.
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -g -O1
define core_test
$(BUILD)/tests/$(2)/$(notdir $(basename $(1))): $(1) $(CORE_SRC) $(CORE_HDR) $(wildcard tests/c/*.h) | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$(HOST_CC) $(WARN) $(SAN) $(CORE_INC) -Itests/c $(3) $(1) $(CORE_SRC) -lcmocka -lm -o $$@
CORE_TEST_BINS += $(BUILD)/tests/$(2)/$(notdir $(basename $(1)))
endef
$(foreach t,$(CORE_TESTS),$(eval $(call core_test,$(t),double,)))
$(foreach t,$(CORE_TESTS),$(eval $(call core_test,$(t),float,-DAUVMPC_SINGLE_PRECISION)))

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

core-size: $(BUILD)/core/arm-float/libauvmpc.a
	$(ARM_SIZE) -t $<

C_CHECKS += core core-tests core-nm core-cppcheck

# cffi binding (API mode): one extension module per precision.
NATIVE_STAMP := $(STAMPS)/native
native: $(NATIVE_STAMP)
$(NATIVE_STAMP): $(CORE_SRC) $(CORE_HDR) host/auvmpc/native/build_ffi.py | $(STAMPS)/venv
	$(PY) host/auvmpc/native/build_ffi.py
	@touch $@
