# Campaigns (host/auvmpc/campaign*.py; docs/campaigns.md). Its tests are
# tests/python/test_campaign.py (run by `make test` with the rest of pytest).

# make bench-campaign (part of make bench): runs per second of the paper's 9
# runs x 20 seeds through the local pool (1, 2 workers) and a Dask LocalCluster
# (2 workers), into out/bench/campaign.json. Never pass/fail.
.PHONY: bench-campaign
bench-campaign: $(STAMPS)/venv native
	@mkdir -p $(OUT)/bench
	$(PY) bench/campaign_bench.py --out $(OUT)/bench/campaign.json

BENCH_TARGETS += bench-campaign
