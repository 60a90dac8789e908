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

# The application in process (tests/app/test_app.c: app.c, params.c,
# signing, trajectory, the CAN link and the core, on tests/fuzz/fake_hal.c),
# and the CAN and trajectory tests again, built with clang under ASan and
# UBSan with float-cast-overflow (GCC's -fsanitize=undefined lacks it), the
# firmware's precision and sizes. In C_CHECKS.
APP_SAN_CC    ?= clang-14
APP_SAN       := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -g -O1
APP_SAN_FLAGS  = -std=c99 -Wall -Wextra -Werror -Wno-unused-function -DAUVMPC_SINGLE_PRECISION $(FW_SIZES) \
                 -DMAVLINK_USE_MESSAGE_INFO -Ifirmware/include -Ifirmware/app -Itests/fuzz \
                 -isystem $(FW_PROTO_DIR)/c/auvmpc $(APP_SAN)
APP_SAN_BINS  := $(BUILD)/tests/app-san/test_app $(BUILD)/tests/app-san/test_can_robust \
                 $(BUILD)/tests/app-san/test_trajectory
APP_SAN_DEPS   = $(wildcard firmware/app/*.[ch]) $(wildcard tests/fuzz/*.[ch]) $(CORE_SRC) $(CORE_HDR) \
                 $(wildcard firmware/src/*.h) $(FW_MAVLINK_H)

$(BUILD)/tests/app-san/test_app: tests/app/test_app.c $(APP_SAN_DEPS) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(APP_SAN_CC) $(APP_SAN_FLAGS) $< tests/fuzz/fake_hal.c firmware/app/guided_target.c firmware/app/params.c firmware/app/std_modes.c firmware/app/trajectory.c \
	  firmware/app/can_link.c firmware/app/dronecan.c firmware/app/slcan.c $(CORE_SRC) -lcmocka -lm -o $@
$(BUILD)/tests/app-san/test_can_robust: tests/app/test_can_robust.c $(APP_SAN_DEPS) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(APP_SAN_CC) $(APP_SAN_FLAGS) $< firmware/app/dronecan.c firmware/app/slcan.c firmware/src/util.c -lcmocka -lm -o $@
$(BUILD)/tests/app-san/test_trajectory: tests/app/test_trajectory.c $(APP_SAN_DEPS) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(APP_SAN_CC) $(APP_SAN_FLAGS) $< firmware/app/trajectory.c $(CORE_SRC) -lcmocka -lm -o $@

.PHONY: app-san-tests
app-san-tests: $(APP_SAN_BINS)
	@set -e; for t in $^; do echo "== $$t"; ASAN_OPTIONS=detect_leaks=1 $$t; done

C_CHECKS += app-san-tests

# The POSIX firmware under clang's ASan and UBSan (float-cast-overflow, no
# recovery: a finding aborts it), for tests/python/test_fw_sanitized.py,
# which runs the black-box firmware tests against it. Built on demand by
# that test (make -s san-fw), not in C_CHECKS.
SAN_FW := $(BUILD)/san/auvmpc-fw
$(SAN_FW): $(APP_SAN_DEPS) $(FW_POSIX_SRC) $(wildcard firmware/ports/posix/*.h) | $(STAMPS)/sysdeps $(STAMPS)/sysdeps-clang
	@mkdir -p $(@D)
	$(APP_SAN_CC) -std=c99 -Wall -Wextra -Werror -DAUVMPC_SINGLE_PRECISION $(FW_SIZES) $(FW_INC) -Ifirmware/ports/posix \
	  $(APP_SAN) $(FW_APP_SRC) $(FW_POSIX_SRC) $(CORE_SRC) -lm -o $@
.PHONY: san-fw
san-fw: $(SAN_FW)
