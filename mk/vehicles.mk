# Vehicle presets and failed thrusters: the application binding (mk/hil.mk)
# also carries the failed-thruster detector that SIL runs, so it is rebuilt
# when the detector changes.
$(HIL_APP_STAMP): firmware/app/thruster_health.c firmware/app/thruster_health.h

# The thruster link's harness links can_link.c on its own (mk/fuzz.mk): the
# detector it calls goes with it (the recipe links every prerequisite).
$(FUZZ_DIR)/can_link: $(FUZZ_DIR)/obj-san/firmware/app/thruster_health.o
$(FUZZ_DIR)/cov/can_link: $(FUZZ_DIR)/obj-cov/firmware/app/thruster_health.o

# The operator's thruster command (app_command.c) acts on the thruster link's
# health, so the harnesses that link the whole application (MAVLink, storage)
# link the link and its DroneCAN layers too.
FUZZ_APP_CAN := firmware/app/can_link.c firmware/app/can_slcan.c $(CAN_SRC)
$(FUZZ_DIR)/mavlink $(FUZZ_DIR)/storage: $(patsubst %.c,$(FUZZ_DIR)/obj-san/%.o,$(FUZZ_APP_CAN))
$(FUZZ_DIR)/cov/mavlink $(FUZZ_DIR)/cov/storage: $(patsubst %.c,$(FUZZ_DIR)/obj-cov/%.o,$(FUZZ_APP_CAN))

# The allocation's roll row (firmware/app/roll_alloc.c): the thruster link calls it, and the
# host's thruster chain (auvmpc.thrusters) runs the same code through the core modules of both
# precisions (host/auvmpc/native/build_ffi.py compiles it into them).
$(FUZZ_DIR)/can_link: $(FUZZ_DIR)/obj-san/firmware/app/roll_alloc.o
$(FUZZ_DIR)/cov/can_link: $(FUZZ_DIR)/obj-cov/firmware/app/roll_alloc.o
$(NATIVE_STAMP): firmware/app/roll_alloc.c firmware/app/roll_alloc.h
