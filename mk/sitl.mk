# Real-time SITL with ground stations (hil_sim/sitl.py, docs/sitl.md).
#
#   make sitl            firmware + plant in real time until Ctrl-C: MAVLink on TCP 127.0.0.1:5760
#                        (several clients) and UDP out to 127.0.0.1:14550; the CAN bus (SLCAN, several
#                        DroneCAN nodes) on TCP 127.0.0.1:5770, printed at start; state in out/sitl/
#                        (SITL_ARGS="--speed 4 --scenario paper-current" etc. passes options)
#   make sitl-dialect    the project's MAVLink dialect installed into the venv's pymavlink
#                        (pymavlink/dialects/v20/auvmpc.py and .xml), so that the mavlink tools
#                        decode AUVMPC_* messages when told so on their command line:
#                        mavlogdump.py --dialect auvmpc, mavproxy.py --dialect=auvmpc (their own
#                        --dialect default overrides the environment). A script of one's own
#                        that imports pymavlink.mavutil picks the dialect up from the environment
#                        at import, in the MAVLink 2 directory only if MAVLINK20 is set too:
#                        MAVLINK20=1 MAVLINK_DIALECT=auvmpc python3 script.py
#                        Part of `make test`.

SITL_ARGS ?=

.PHONY: sitl sitl-dialect

# The SITL runs the plant in process through the core's cffi binding (float
# and double: `native`), the POSIX firmware (hil-fw) and the dialect.
sitl: $(STAMPS)/venv native hil-fw sitl-dialect
	$(PY) -m hil_sim sitl $(SITL_ARGS)

sitl-dialect: $(STAMPS)/sitl-dialect
$(STAMPS)/sitl-dialect: $(FW_MAVLINK_PY) $(FW_PROTO_XML) | $(STAMPS)/venv
	@$(PY) -c 'import os, shutil, sys, pymavlink; d = os.path.join(os.path.dirname(pymavlink.__file__), "dialects", "v20"); \
	  shutil.copy(sys.argv[1], os.path.join(d, "auvmpc.py")); shutil.copy(sys.argv[2], os.path.join(d, "auvmpc.xml")); \
	  print("sitl-dialect: auvmpc installed into " + d)' $(FW_MAVLINK_PY) $(FW_PROTO_XML)
	@touch $@

C_CHECKS += sitl-dialect
