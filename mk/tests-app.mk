# (Named so that it is included after core.mk, whose variables it uses.)
# cmocka tests of application code that runs without the MAVLink/CAN stack
# (tests/app/test_X.c listed here, linked with firmware/app/X.c and the core; the
# CAN test has its own rule in can.mk), in double
# and in float, under AddressSanitizer and UBSan. In C_CHECKS.

APP_TESTS := tests/app/test_trajectory.c

define app_test
$(BUILD)/tests/app-$(2)/$(notdir $(basename $(1))): $(1) firmware/app/$(patsubst test_%,%,$(notdir $(1))) $(wildcard firmware/app/*.h) $(CORE_SRC) $(CORE_HDR) | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$(HOST_CC) $(WARN) $(SAN) $(CORE_INC) -Ifirmware/app $(FW_SIZES) $(3) $(1) firmware/app/$(patsubst test_%,%,$(notdir $(1))) $(CORE_SRC) -lcmocka -lm -o $$@
APP_TEST_BINS += $(BUILD)/tests/app-$(2)/$(notdir $(basename $(1)))
endef
$(foreach t,$(APP_TESTS),$(eval $(call app_test,$(t),double,)))
$(foreach t,$(APP_TESTS),$(eval $(call app_test,$(t),float,-DAUVMPC_SINGLE_PRECISION)))

.PHONY: app-tests
app-tests: $(APP_TEST_BINS)
	@set -e; for t in $^; do echo "== $$t"; $$t; done

C_CHECKS += app-tests
