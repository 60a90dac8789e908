# Envelope benchmark (bench/envelope_bench.py, docs/mpc.md "Envelope"): dlmpc
# against the conventional MPC and TSMC on seeded random scenarios of
# host/auvmpc/envelope.py, in one run; never pass/fail. Writes
# out/bench/envelope.json and prints the table. BENCH_ENVELOPE_ARGS="--n 30"
# for a quick run, "--starts 790 --jobs 2" for the 1000 random starts ("--estimate":
# dlmpc on the estimate in every run).

BENCH_ENVELOPE_ARGS ?=

.PHONY: bench-envelope
bench-envelope: $(STAMPS)/venv native
	@mkdir -p $(OUT)/bench
	$(PY) bench/envelope_bench.py --out $(OUT)/bench/envelope.json $(BENCH_ENVELOPE_ARGS)

BENCH_TARGETS += bench-envelope
