# CAN thruster link of the firmware application (firmware/app/dronecan.*,
# slcan.*): warning-free builds on the host and the Cortex-M4F, no heap or
# stdio symbols, cppcheck, a cmocka robustness test under ASan/UBSan, and the
# cffi test module that tests/python/test_dronecan.py and test_slcan.py load
# (they rebuild it themselves when it is stale; `make can-ffi` does it ahead).

# CAN_SRC (the sources) is in the Makefile: the app, this library and the
# tests share it. The library is the app objects of CAN_SRC (mk/core.mk's
# configurations host-double and arm-float).
CAN_INC := -Ifirmware/include -Ifirmware/app
can_lib  = $(BUILD)/can/$(1)/libauvmpc_can.a
define can_config
$(call can_lib,$(1)): $(call obj_of,$(1),$(CAN_SRC))
	@mkdir -p $$(@D) && rm -f $$@
	$(call cfg_ar,$(1)) rcs $$@ $$^
endef
$(foreach c,host-double arm-float,$(eval $(call can_config,$(c))))

CAN_LIBS := $(call can_lib,host-double) $(call can_lib,arm-float)

# The robustness test under ASan/UBSan: the CAN objects and util.c (from the
# core library) of the san-double configuration.
CAN_TEST_BIN := $(BUILD)/tests/app/test_can_robust
$(CAN_TEST_BIN): $(call obj_of,san-double,tests/app/test_can_robust.c $(CAN_SRC)) $(call core_lib,san-double)
	@mkdir -p $(@D)
	$(HOST_CC) $(SAN) $^ -lcmocka -lm -o $@

.PHONY: can can-tests can-nm can-cppcheck can-ffi can-check
can: $(CAN_LIBS)

can-tests: $(CAN_TEST_BIN)
	ASAN_OPTIONS=detect_leaks=1 $(CAN_TEST_BIN)

can-nm: $(CAN_LIBS)
	@bash tools/check_symbols.sh $(CAN_LIBS) -- $(FORBIDDEN_SYMS)

can-cppcheck: | $(STAMPS)/sysdeps
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	  --std=c99 --inline-suppr $(CAN_INC) $(CAN_SRC)

can-ffi: $(STAMPS)/venv
	$(PY) tests/app/can_ffi.py

can-check: can can-tests can-nm can-cppcheck

C_CHECKS += can-check
