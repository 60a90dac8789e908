# Processor-in-the-loop: the Cortex-M4F firmware ELF (mk/m4.mk) under QEMU
# (mps2-an386, -icount shift=0) in the closed loop of hil_sim. docs/pil.md.
#
#   make pil        paper-current through QEMU: prints the table row, the parity
#                   against the float32 SIL run with thrusters and the real-time
#                   factor; writes out/pil/paper-current.json
#   make pil-stm32  the same through the STM32F405 image on QEMU netduinoplus2
#                   (out/pil/paper-current-stm32f405.json)
#   make bench-pil  (part of make bench) min/median/max of the per-step cost
#                   parts measured by the firmware, with the footprint, on
#                   both boards: out/bench/pil.json (mps2-an386) and
#                   out/bench/pil-stm32f405.json; then the BlueROV2 Heavy
#                   preset with thruster 6 dead at 30 s (bluerov2-station-fault,
#                   60 s at Ts = 0.1 s) on mps2-an386, its full step printed
#                   beside paper-current-nav's (out/bench/pil-bluerov2-fault.json)
#
# QEMU (qemu-system-arm) comes with $(STAMPS)/sysdeps, as for make test.
# PIL_ODOMETRY_EVERY: ODOMETRY on every N-th plant step (10: once per
# control step, the commands are the same as with 1; QEMU's one-byte UARTs
# make 1 about ten times slower, docs/pil.md).

PIL_OUT            := $(OUT)/pil
PIL_ODOMETRY_EVERY ?= 10
# bluerov2-station-fault: Ts = 0.1 s, plant dt 0.05 s: ODOMETRY once per control step
PIL_FAULT_ODOMETRY_EVERY ?= 2
PIL_ARGS           ?=

STM32_QEMU_ELF := $(call board_qemu_elf,stm32f405)

.PHONY: bench-pil pil-stm32
pil: $(STAMPS)/sysdeps $(STAMPS)/venv native $(M4_ELF)
	@mkdir -p $(PIL_OUT)
	$(PY) -m hil_sim --target qemu --firmware $(M4_ELF) --scenario paper-current \
	  --odometry-every $(PIL_ODOMETRY_EVERY) --parity --json $(PIL_OUT)/paper-current.json $(PIL_ARGS)

pil-stm32: $(STAMPS)/sysdeps $(STAMPS)/venv native stm32f405-fw
	@mkdir -p $(PIL_OUT)
	$(PY) -m hil_sim --target stm32f405 --firmware $(STM32_QEMU_ELF) --scenario paper-current \
	  --odometry-every $(PIL_ODOMETRY_EVERY) --parity --json $(PIL_OUT)/paper-current-stm32f405.json $(PIL_ARGS)

bench-pil: $(STAMPS)/sysdeps $(STAMPS)/venv native $(M4_ELF) stm32f405-fw
	@mkdir -p $(OUT)/bench
	$(PY) bench/pil_bench.py --odometry-every $(PIL_ODOMETRY_EVERY) --out $(OUT)/bench/pil.json
	$(PY) bench/pil_bench.py --target stm32f405 --odometry-every $(PIL_ODOMETRY_EVERY) \
	  --out $(OUT)/bench/pil-stm32f405.json
	$(PY) bench/pil_bench.py --scenario bluerov2-station-fault --odometry-every $(PIL_FAULT_ODOMETRY_EVERY) \
	  --out $(OUT)/bench/pil-bluerov2-fault.json --beside $(OUT)/bench/pil.json

BENCH_TARGETS += bench-pil
