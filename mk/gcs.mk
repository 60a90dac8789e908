# Parameter metadata in ArduPilot's formats, generated from the firmware's
# parameter table (firmware/app/params.c) by firmware/tools/param_doc.c:
#
#   make fw-params-meta   build/fw/apm.pdef.xml  (QGroundControl, MAVProxy's param module)
#                         build/fw/apm.pdef.json (Cockpit)
#
# docs/sitl.md says how each station is pointed at them. In C_CHECKS, so
# every build has them (tests/python/test_param_metadata.py reads them).

FW_PARAMS_META := $(BUILD)/fw/apm.pdef.xml $(BUILD)/fw/apm.pdef.json

$(BUILD)/fw/apm.pdef.xml: $(BUILD)/fw/param_doc
	$< --apm-xml > $@.tmp && mv $@.tmp $@
$(BUILD)/fw/apm.pdef.json: $(BUILD)/fw/param_doc
	$< --apm-json > $@.tmp && mv $@.tmp $@

.PHONY: fw-params-meta
fw-params-meta: $(FW_PARAMS_META)

C_CHECKS += fw-params-meta
