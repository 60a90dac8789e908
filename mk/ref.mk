# References and navigation (host/auvmpc/navtable.py): `make sil-nav` runs the
# paper's three scenarios with realistic navigation beside the noise-free ones
# (docs/results.md, "With realistic navigation") into out/sil-nav/.

.PHONY: sil-nav
sil-nav: $(STAMPS)/venv native
	$(PY) -m auvmpc.navtable --out $(OUT)/sil-nav

# What the paper's force-increment bound costs under its random current, on a
# reduced surge/sway model where the best bounded controller can be computed
# (host/auvmpc/slewstudy.py; docs/results.md, "paper-random, not told").
.PHONY: bench-slew
bench-slew: $(STAMPS)/venv
	$(PY) -m auvmpc.slewstudy --seeds 3
BENCH_TARGETS += bench-slew
