# cmocka tests of application code that runs without the MAVLink/CAN stack
# (tests/app/test_X.c listed here, linked with firmware/app/X.c and the core; the
# CAN test has its own rule in can.mk), in double
# and in float, under AddressSanitizer and UBSan. In C_CHECKS.

APP_TESTS := tests/app/test_trajectory.c

define app_test
$(BUILD)/tests/app-$(2)/$(notdir $(basename $(1))): $(call obj_of,san-fw-$(2),$(1) firmware/app/$(patsubst test_%,%,$(notdir $(1)))) $(call core_lib,san-fw-$(2))
	@mkdir -p $$(@D)
	$(HOST_CC) $(SAN) $$^ -lcmocka -lm -o $$@
APP_TEST_BINS += $(BUILD)/tests/app-$(2)/$(notdir $(basename $(1)))
endef
$(foreach t,$(APP_TESTS),$(eval $(call app_test,$(t),double)))
$(foreach t,$(APP_TESTS),$(eval $(call app_test,$(t),float)))

.PHONY: app-tests
app-tests: $(APP_TEST_BINS)
	@set -e; for t in $^; do echo "== $$t"; $$t; done

C_CHECKS += app-tests
