# QP benchmark: this solver against daqp, quadprog and OSQP on random QPs and
# the QPs of both MPC loops recorded along the paper spiral; the same solver
# timed in C (bench/qp_harness.c, -O2, double and float); the ARM code size.
# Writes out/bench/qp.json and prints a table. `make bench` runs BENCH_TARGETS.

# The harness links the host core library of its precision (mk/core.mk).
QP_HARNESS     := $(BUILD)/bench/qp_harness_double $(BUILD)/bench/qp_harness_float

# Overridable sizes: BENCH_QP_ARGS="--random 100 --repeats 3" for a quick run.
BENCH_QP_ARGS  ?=

$(BUILD)/bench/qp_harness_double: $(call obj_of,host-double,bench/qp_harness.c) $(call core_lib,host-double)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lm -o $@

$(BUILD)/bench/qp_harness_float: $(call obj_of,host-float,bench/qp_harness.c) $(call core_lib,host-float)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lm -o $@

.PHONY: bench-qp
bench-qp: $(STAMPS)/venv native $(QP_HARNESS) $(call core_lib,arm-float)
	@mkdir -p $(OUT)/bench
	$(PY) bench/qp_bench.py --harness-double $(BUILD)/bench/qp_harness_double \
	  --harness-float $(BUILD)/bench/qp_harness_float \
	  --arm-lib $(call core_lib,arm-float) --out $(OUT)/bench/qp.json $(BENCH_QP_ARGS)

BENCH_TARGETS += bench-qp
