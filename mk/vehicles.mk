# Vehicle presets and failed thrusters: the application binding (mk/hil.mk)
# also carries the failed-thruster detector that SIL runs, so it is rebuilt
# when the detector changes.
$(HIL_APP_STAMP): firmware/app/thruster_health.c firmware/app/thruster_health.h
