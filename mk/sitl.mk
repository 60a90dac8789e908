# Real-time SITL with ground stations (hil_sim/sitl.py, docs/sitl.md).
#
#   make sitl            firmware + plant in real time until Ctrl-C: MAVLink on TCP 127.0.0.1:5760
#                        (several clients) and UDP out to 127.0.0.1:14550; state in out/sitl/
#                        (SITL_ARGS="--speed 4 --scenario paper-current" etc. passes options)
#   make sitl-dialect    the project's MAVLink dialect installed into the venv's pymavlink
#                        (pymavlink/dialects/v20/auvmpc.py and .xml), so that mavlogdump.py,
#                        MAVProxy and the other mavlink tools decode AUVMPC_* messages with
#                        --dialect auvmpc (or MAVLINK_DIALECT=auvmpc). Part of `make test`.

SITL_ARGS ?=

.PHONY: sitl sitl-dialect

sitl: $(STAMPS)/venv hil-fw sitl-dialect
	$(PY) -m hil_sim sitl $(SITL_ARGS)

sitl-dialect: $(STAMPS)/sitl-dialect
$(STAMPS)/sitl-dialect: $(FW_MAVLINK_PY) $(FW_PROTO_XML) | $(STAMPS)/venv
	@$(PY) -c 'import os, shutil, sys, pymavlink; d = os.path.join(os.path.dirname(pymavlink.__file__), "dialects", "v20"); \
	  shutil.copy(sys.argv[1], os.path.join(d, "auvmpc.py")); shutil.copy(sys.argv[2], os.path.join(d, "auvmpc.xml")); \
	  print("sitl-dialect: auvmpc installed into " + d)' $(FW_MAVLINK_PY) $(FW_PROTO_XML)
	@touch $@

C_CHECKS += sitl-dialect
