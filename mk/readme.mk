# README.md's generated blocks (tools/readme_sync.py): the parameter table
# comes from the firmware's own definitions, like docs/parameters.md.
.PHONY: readme readme-check
readme: $(BUILD)/fw/param_doc
	python3 tools/readme_sync.py --param-doc $<

readme-check: $(BUILD)/fw/param_doc
	@python3 tools/readme_sync.py --check --param-doc $<

C_CHECKS += readme-check
