# References and navigation (host/auvmpc/navtable.py): `make sil-nav` runs the
# paper's three scenarios with realistic navigation beside the noise-free ones
# (docs/results.md, "With realistic navigation") into out/sil-nav/.

.PHONY: sil-nav
sil-nav: $(STAMPS)/venv native
	$(PY) -m auvmpc.navtable --out $(OUT)/sil-nav
