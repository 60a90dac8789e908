# Host simulator and in-process SIL (host/auvmpc): `make sil` runs the paper's
# three scenarios with the three controllers (the designed MPC in both
# prediction modes), prints the tables beside the paper's, and writes
# out/sil/results.json (reproducible bit for bit), out/sil/timing.json and the
# figures (PNG) into out/sil/.

SIL_OUT := $(OUT)/sil

sil: $(STAMPS)/venv native
	@mkdir -p $(SIL_OUT)
	$(PY) -m auvmpc table --out $(SIL_OUT)
