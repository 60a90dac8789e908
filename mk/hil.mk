# Hardware-in-the-loop (hil_sim/) and the firmware's DroneCAN thruster link
# (firmware/app/can_link.*). docs/hil.md.
#
#   make hil        paper-current through the POSIX firmware: prints the table row,
#                   the real-time factor and the parity with SIL (--thrusters),
#                   writes out/hil/paper-current.json
#   make hil-fw     the POSIX firmware that hil_sim runs (see HIL_FW below)
#   make hil-check  can_link.c warning-free on host (double, float) and Cortex-M4F, cppcheck
#
# The link's sources are in the app's list (mk/fw.mk): can_link.c by fw.mk's
# wildcard, the DroneCAN and SLCAN layers it calls through CAN_SRC (Makefile).

HIL_OUT := $(OUT)/hil

# The firmware hil_sim runs: plain build/posix/auvmpc-fw (mk/fw.mk); the POSIX
# port's main.c makes the CAN link the application's actuator sink and ESC
# telemetry source.
#
# build/hil/auvmpc-fw-double is the same firmware in double precision
# (hil_sim --precision double). Parity does not need it: the reference of
# hil_sim --parity feeds the in-process controller what the firmware is fed
# (float32 parameters and navigation, the spiral in the firmware's
# arithmetic), and the commands agree bit for bit in float and in double
# (measured, docs/hil.md). It stays as a cross-check of the double build.
HIL_FW      := $(BUILD)/posix/auvmpc-fw
HIL_FW_DOUBLE := $(BUILD)/hil/auvmpc-fw-double
$(HIL_FW_DOUBLE): $(call fw_program,fw-double)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lm -o $@
$(BUILD)/hil/fw-path: $(HIL_FW) $(HIL_FW_DOUBLE) | $(STAMPS)
	@mkdir -p $(@D) && echo $(abspath $(HIL_FW)) > $@ && echo $(abspath $(HIL_FW_DOUBLE)) >> $@

.PHONY: hil-fw hil-check
hil-fw: $(BUILD)/hil/fw-path

# can_link.c's objects in the host double and float and the M4F configurations.
HIL_CHECK_OBJS := $(foreach c,host-double host-float arm-float,$(call obj_of,$(c),firmware/app/can_link.c))
hil-check: $(HIL_CHECK_OBJS) | $(STAMPS)/sysdeps
	@bash tools/check_symbols.sh $(HIL_CHECK_OBJS) -- $(FORBIDDEN_SYMS)
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability --std=c99 --inline-suppr \
	  -Ifirmware/include -Ifirmware/app firmware/app/can_link.c

C_CHECKS += hil-check hil-fw

hil: $(STAMPS)/venv native $(BUILD)/hil/fw-path
	@mkdir -p $(HIL_OUT)
	$(PY) -m hil_sim --target posix --firmware $(HIL_FW) --scenario paper-current --parity \
	  --json $(HIL_OUT)/paper-current.json

# make bench-hil (part of make bench): real-time factor of the three paper
# scenarios through the POSIX firmware (every step, --odometry-every 10)
# beside SIL --thrusters, into out/bench/hil.json.
.PHONY: bench-hil
bench-hil: $(STAMPS)/venv native $(BUILD)/hil/fw-path
	@mkdir -p $(OUT)/bench
	$(PY) bench/hil_bench.py --out $(OUT)/bench/hil.json

BENCH_TARGETS += bench-hil

# Old names, kept for fragments written against them; not used here.
HIL_FW_SRC   = $(FW_APP_SRC) $(FW_POSIX_SRC) $(CORE_SRC)
HIL_FW_DEPS  = $(FW_APP_DEPS) $(FW_POSIX_SRC) $(wildcard firmware/ports/posix/*.h) $(CORE_SRC) $(wildcard firmware/src/*.h)

# The firmware application's binding for hil_sim (hil_sim/fwview.py): the
# parameter table (firmware/app/params.c) and the ODOMETRY attitude decode
# (firmware/app/attitude.h) as the cffi module auvmpc.native._auvmpc_app,
# float, linked with the float core library. Part of `make native`.
HIL_APP_STAMP := $(STAMPS)/native-app
$(HIL_APP_STAMP): firmware/app/params.c firmware/app/params.h firmware/app/attitude.h $(CORE_HDR) \
                  $(call core_lib,native-float) host/auvmpc/native/build_ffi.py | $(STAMPS)/venv
	$(PY) host/auvmpc/native/build_ffi.py --app $(call core_lib,native-float)
	@touch $@
native: $(HIL_APP_STAMP)
