# QP benchmark: this solver against daqp, quadprog and OSQP on random QPs and
# the QPs of both MPC loops recorded along the paper spiral; the same solver
# timed in C (bench/qp_harness.c, -O2, double and float); the ARM code size.
# Writes out/bench/qp.json and prints a table. `make bench` runs BENCH_TARGETS.

QP_HARNESS_SRC := bench/qp_harness.c firmware/src/qp.c firmware/src/linalg.c firmware/src/util.c
QP_HARNESS     := $(BUILD)/bench/qp_harness_double $(BUILD)/bench/qp_harness_float

# Overridable sizes: BENCH_QP_ARGS="--random 100 --repeats 3" for a quick run.
BENCH_QP_ARGS  ?=

$(BUILD)/bench/qp_harness_double: $(QP_HARNESS_SRC) $(CORE_HDR) firmware/src/linalg.h | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(HOST_CC) $(WARN) -O2 $(CORE_INC) $(QP_HARNESS_SRC) -lm -o $@

$(BUILD)/bench/qp_harness_float: $(QP_HARNESS_SRC) $(CORE_HDR) firmware/src/linalg.h | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(HOST_CC) $(WARN) -O2 $(CORE_INC) -DAUVMPC_SINGLE_PRECISION $(QP_HARNESS_SRC) -lm -o $@

.PHONY: bench-qp
bench-qp: $(STAMPS)/venv native $(QP_HARNESS) $(BUILD)/core/arm-float/libauvmpc.a
	@mkdir -p $(OUT)/bench
	$(PY) bench/qp_bench.py --harness-double $(BUILD)/bench/qp_harness_double \
	  --harness-float $(BUILD)/bench/qp_harness_float \
	  --arm-lib $(BUILD)/core/arm-float/libauvmpc.a --out $(OUT)/bench/qp.json $(BENCH_QP_ARGS)

BENCH_TARGETS += bench-qp
