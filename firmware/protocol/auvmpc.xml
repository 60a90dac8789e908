<?xml version="1.0"?>
<!--
  auvmpc MAVLink 2 dialect: common.xml, development.xml (for the standard
  modes protocol: AVAILABLE_MODES, CURRENT_MODE, AVAILABLE_MODES_MONITOR,
  MAV_MODE_PROPERTY) plus the project's messages.

  common.xml (and standard.xml, minimal.xml it includes) and development.xml are not kept here:
  the build stages them from the pinned pymavlink package next to this file,
  so that the dialect always matches the pymavlink the host uses.
  Message ids 42200..42209 and command ids 42210..42219 are reserved for this project. PROTOCOL_VERSION
  (300) is MAVLink's own message, field for field as its development.xml
  defines it (the pinned common.xml no longer has it; same CRC extra).
-->
<mavlink>
  <include>common.xml</include>
  <include>development.xml</include>
  <version>1</version>
  <dialect>0</dialect>
  <enums>
    <enum name="AUVMPC_MODE">
      <description>HEARTBEAT custom_mode of the firmware: ArduSub's numbers for the modes it shares with it (pymavlink and MAVProxy name the modes of a MAV_TYPE_SUBMARINE by these numbers).</description>
      <entry value="0" name="AUVMPC_MODE_STABILIZE"><description>Pilot mode: attitude held, MANUAL_CONTROL sticks as velocities, position and depth not held (STABILIZE).</description></entry>
      <entry value="1" name="AUVMPC_MODE_ACRO"><description>Pilot mode, as STABILIZE here (ACRO).</description></entry>
      <entry value="2" name="AUVMPC_MODE_ALT_HOLD"><description>Pilot mode: depth and attitude held, sticks as velocities (ALT_HOLD, depth hold).</description></entry>
      <entry value="3" name="AUVMPC_MODE_AUTO"><description>Fly the uploaded mission (AUTO).</description></entry>
      <entry value="4" name="AUVMPC_MODE_GUIDED"><description>Fly a path to the target of SET_POSITION_TARGET_LOCAL_NED, DO_REPOSITION or a guided MISSION_ITEM_INT (GUIDED).</description></entry>
      <entry value="7" name="AUVMPC_MODE_CIRCLE"><description>Fly the paper's spiral (CIRCLE).</description></entry>
      <entry value="9" name="AUVMPC_MODE_SURFACE"><description>Ascend to the surface at MAN_SPEED and stay there, heading held (SURFACE).</description></entry>
      <entry value="16" name="AUVMPC_MODE_POSHOLD"><description>Hold the pose (station keeping; POSHOLD). The mode at boot and after a disarm.</description></entry>
      <entry value="19" name="AUVMPC_MODE_MANUAL"><description>MANUAL_CONTROL sticks as velocities through both MPC loops (MANUAL); every pilot mode but SURFACE goes to POSHOLD when the sticks go quiet for MAN_TMO.</description></entry>
    </enum>
    <enum name="AUVMPC_QP_STATUS">
      <description>Outcome of one QP solve (auvmpc_qp_status_t of the core library).</description>
      <entry value="0" name="AUVMPC_QP_STATUS_OPTIMAL"><description>KKT conditions hold within tolerance.</description></entry>
      <entry value="1" name="AUVMPC_QP_STATUS_ITERATION_LIMIT"><description>Iteration cap reached; last dual-feasible iterate used.</description></entry>
      <entry value="2" name="AUVMPC_QP_STATUS_INFEASIBLE"><description>Constraints admit no point.</description></entry>
      <entry value="3" name="AUVMPC_QP_STATUS_NOT_CONVEX"><description>Hessian not positive definite.</description></entry>
      <entry value="4" name="AUVMPC_QP_STATUS_NOT_SOLVED"><description>Loop not run in this step.</description></entry>
    </enum>
    <enum name="AUVMPC_MPC_FLAGS" bitmask="true">
      <description>State bits of the controller reported in AUVMPC_MPC_STATUS.</description>
      <entry value="1" name="AUVMPC_MPC_FLAGS_OUTER_HELD"><description>Outer QP failed, previous velocity command held.</description></entry>
      <entry value="2" name="AUVMPC_MPC_FLAGS_INNER_HELD"><description>Inner QP failed, previous tau held.</description></entry>
      <entry value="4" name="AUVMPC_MPC_FLAGS_ARMED"><description>Vehicle armed.</description></entry>
      <entry value="8" name="AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING"><description>Trajectory (spiral or mission) running; otherwise holding a pose.</description></entry>
      <entry value="16" name="AUVMPC_MPC_FLAGS_FAILSAFE"><description>Navigation failsafe active: thrust zero.</description></entry>
      <entry value="32" name="AUVMPC_MPC_FLAGS_CURRENT_KNOWN"><description>The controller was given the water current.</description></entry>
      <entry value="64" name="AUVMPC_MPC_FLAGS_STEP_ERROR"><description>The last controller step returned an error; thrust zero.</description></entry>
      <entry value="128" name="AUVMPC_MPC_FLAGS_CURRENT_ESTIMATED"><description>The controller was not given the water current and estimated it (MPC_CEST_K > 0); current_n/e/d are the estimate.</description></entry>
      <entry value="256" name="AUVMPC_MPC_FLAGS_FALLBACK"><description>A QP has failed more than MPC_HOLD_MAX samples in a row: that loop's input ramps to zero (inner: thrust off; outer: velocity command to zero); HEARTBEAT reports MAV_STATE_CRITICAL until a QP is solved again.</description></entry>
    </enum>
    <enum name="AUVMPC_TRAJECTORY">
      <description>Trajectory source selected by parameter TRAJ_SOURCE.</description>
      <entry value="0" name="AUVMPC_TRAJECTORY_SPIRAL"><description>The paper's spiral from the SPI_* parameters.</description></entry>
      <entry value="1" name="AUVMPC_TRAJECTORY_MISSION"><description>The uploaded waypoint mission at MIS_SPEED.</description></entry>
    </enum>
    <enum name="MAV_CMD">
      <description>The project's commands (ids 42210..42219 are reserved for them).</description>
      <entry value="42210" name="MAV_CMD_AUVMPC_THRUSTER_HEALTH" hasLocation="false" isDestination="false">
        <description>The operator's word on a thruster: declare it failed (the allocation goes on over the rest, the MPC's input bounds shrink to what they produce, from the next control step) or healthy again (also clears a latched detection). Acknowledged with COMMAND_ACK and said in a STATUSTEXT; DENIED without a thruster link, FAILED for a thruster out of range or a state other than 0 or 1.</description>
        <param index="1" label="Thruster" minValue="1" maxValue="8" increment="1">Thruster, 1-based as the layout (docs/thrusters.md).</param>
        <param index="2" label="Failed" minValue="0" maxValue="1" increment="1">1: failed, 0: healthy.</param>
        <param index="3" reserved="true" default="0"/>
        <param index="4" reserved="true" default="0"/>
        <param index="5" reserved="true" default="0"/>
        <param index="6" reserved="true" default="0"/>
        <param index="7" reserved="true" default="0"/>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="42200" name="AUVMPC_MPC_STATUS">
      <description>Report of the last step of the double closed-loop MPC: both loops' QP outcome, the step's solve time, iterations, cost, active constraints and slack, and (extensions) the cost of the step's parts on the port's cost clock. Sent once after every control step and at TEL_MPC_HZ.</description>
      <field type="uint64_t" name="time_usec" units="us">Firmware clock (ODOMETRY time_usec) of the step.</field>
      <field type="uint32_t" name="step">Control steps run since boot.</field>
      <field type="uint32_t" name="step_us" units="us">Time of the controller step (both loops: condensing and QP solves) on the firmware's HAL clock (auvmpc_hal_time_us).</field>
      <field type="float" name="outer_cost">Outer loop cost.</field>
      <field type="float" name="inner_cost">Inner loop cost.</field>
      <field type="float" name="outer_slack">Outer loop soft-constraint slack (0: soft bounds met).</field>
      <field type="float" name="inner_slack">Inner loop soft-constraint slack (0: soft bounds met).</field>
      <field type="float" name="tracking_error" units="m">Position error to the reference of this step, |p - p_d|.</field>
      <field type="uint16_t" name="outer_iterations">Outer QP iterations.</field>
      <field type="uint16_t" name="inner_iterations">Inner QP iterations.</field>
      <field type="uint16_t" name="flags" enum="AUVMPC_MPC_FLAGS" display="bitmask">Controller state bits.</field>
      <field type="uint8_t" name="outer_status" enum="AUVMPC_QP_STATUS">Outer QP outcome.</field>
      <field type="uint8_t" name="inner_status" enum="AUVMPC_QP_STATUS">Inner QP outcome.</field>
      <field type="uint8_t" name="outer_active">Active constraints at the outer solution.</field>
      <field type="uint8_t" name="inner_active">Active constraints at the inner solution.</field>
      <extensions/>
      <field type="uint32_t" name="cost_clock_hz" units="Hz">Frequency of the *_ticks fields: the port's cost clock (mps2-an386: the 25 MHz SysTick count, 40 instructions per tick under QEMU -icount shift=0; POSIX: 1000000, the fields are microseconds).</field>
      <field type="uint32_t" name="ref_ticks">Cost of the step's reference: eta_d over the outer horizon (trajectory evaluation), in cost_clock_hz ticks.</field>
      <field type="uint32_t" name="outer_ticks">Cost of the outer (kinematic) loop of the step: condensing and QP solve, in cost_clock_hz ticks.</field>
      <field type="uint32_t" name="inner_ticks">Cost of the inner (dynamic) loop of the step: condensing and QP solve, in cost_clock_hz ticks.</field>
      <field type="uint32_t" name="alloc_ticks">Cost of the thrust allocation through the actuator sink after the step: tau to eight thruster commands, their DroneCAN RawCommand and SLCAN lines queued on the CAN stream, in cost_clock_hz ticks.</field>
      <field type="uint32_t" name="io_ticks">Cost of the MAVLink I/O of one control period, in cost_clock_hz ticks: the decode and checks of the ODOMETRY that triggered the step, plus the telemetry packed and queued since the previous step (including that step's AUVMPC_MPC_STATUS). Frame parsing, done byte by byte as bytes arrive, is not counted.</field>
      <field type="uint32_t" name="stack_used" units="bytes">Deepest main-stack use since boot (stack painting), 0 when the port does not measure it.</field>
      <field type="float" name="current_n" units="m/s">Water current the step's inner loop used, towards north: the given one (flag CURRENT_KNOWN), the controller's estimate (CURRENT_ESTIMATED) or 0.</field>
      <field type="float" name="current_e" units="m/s">The same, towards east.</field>
      <field type="float" name="current_d" units="m/s">The same, downwards.</field>
      <field type="uint32_t" name="est_ticks">Cost of the state estimator within the step, in cost_clock_hz ticks: the estimate at the control instant (a copy when it was prepared after the last ODOMETRY; 0 when EST_ENABLE = 0).</field>
      <field type="uint32_t" name="est_period_ticks">Cost of the state estimator over the control period up to this step, in cost_clock_hz ticks: the solutions fused or refused after each ODOMETRY's command went out, the estimates prepared, and est_ticks.</field>
      <field type="uint32_t" name="est_rejected">Navigation solutions the state estimator refused since boot (innovation gate, out of order); ODOMETRY that fails the message checks is counted in AUVMPC_LINK_STATS.odometry_rejected instead.</field>
      <field type="float" name="est_innovation">Largest normalised innovation (standard deviations) of the last navigation solution the estimator gated or fused.</field>
      <field type="uint8_t" name="thrusters_failed" display="bitmask">Thrusters the firmware has found failed (bit i: thruster i + 1: dead, stuck, weak, silent or failed by the operator) and allocates around; 0: all healthy.</field>
    </message>
    <message id="42201" name="AUVMPC_LINK_STATS">
      <description>Counters of the firmware's MAVLink endpoint: what was received, and what was dropped or refused and why.</description>
      <field type="uint32_t" name="rx_frames">Frames received with a good CRC (and signature, when keyed).</field>
      <field type="uint32_t" name="rx_bad_crc">Frames dropped for a bad CRC (known message ids).</field>
      <field type="uint32_t" name="rx_unknown_id">Frames dropped for an unknown message id.</field>
      <field type="uint32_t" name="rx_bad_signature">Frames refused for a missing, wrong or replayed signature.</field>
      <field type="uint32_t" name="odometry_rejected">ODOMETRY dropped for NaN, absurd values or unsupported frames.</field>
      <field type="uint32_t" name="param_rejected">PARAM_SET / PARAM_REQUEST_READ refused (unknown name or index, wrong type, out of range).</field>
      <field type="uint32_t" name="mission_rejected">Mission messages refused (out of order, out of range, unsupported).</field>
      <field type="uint32_t" name="command_rejected">COMMAND_LONG answered with a result other than ACCEPTED.</field>
      <field type="uint32_t" name="odometry_received">ODOMETRY messages accepted.</field>
      <field type="uint32_t" name="control_steps">Control steps run.</field>
      <field type="uint32_t" name="tx_frames">Frames sent.</field>
      <field type="uint32_t" name="tx_overflow">Frames not sent because the output stream was full.</field>
    </message>
    <message id="42202" name="AUVMPC_WATER_CURRENT">
      <description>Water current over ground in NED, e.g. from a DVL's water-track and bottom-track difference. Reserved for the navigation issue; the firmware hands it to the controller while it is fresh (FS_NAV_TMO) and MPC_USE_CUR is 1.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp on the firmware clock (same clock as ODOMETRY time_usec).</field>
      <field type="float" name="vn" units="m/s">Current towards north.</field>
      <field type="float" name="ve" units="m/s">Current towards east.</field>
      <field type="float" name="vd" units="m/s">Current downwards.</field>
      <field type="float" name="sigma" units="m/s">1-sigma uncertainty of each component; NaN if unknown.</field>
      <field type="uint8_t" name="quality" units="%">Estimate quality, 0 (invalid) to 100.</field>
    </message>
    <message id="42203" name="AUVMPC_ESC_STATUS">
      <description>What four of the thrusters' ESCs last reported over DroneCAN (uavcan.equipment.esc.Status), in the shape of ESC_STATUS (id 291), which the pinned pymavlink's common.xml does not have. Sent with index 0 and 4 after each ACTUATOR_OUTPUT_STATUS (TEL_ACT_HZ) for a group with fresh data; ESCs without fresh data (none, or older than 2 s) report zeros.</description>
      <field type="uint8_t" name="index" instance="true">Index of the first ESC in this message: 0 or 4.</field>
      <field type="uint64_t" name="time_usec" units="us">Control clock (ODOMETRY time_usec) when sent.</field>
      <field type="int32_t[4]" name="rpm" units="rpm">Reported motor speed of each ESC (signed: direction).</field>
      <field type="float[4]" name="voltage" units="V">Reported input voltage of each ESC.</field>
      <field type="float[4]" name="current" units="A">Reported input current of each ESC.</field>
    </message>
    <message id="300" name="PROTOCOL_VERSION">
      <description>Version and capability of protocol version. MAVLink's message (development.xml), answered to MAV_CMD_REQUEST_PROTOCOL_VERSION and to MAV_CMD_REQUEST_MESSAGE 300.</description>
      <field type="uint16_t" name="version">Currently active MAVLink version number * 100: v1.0 is 100, v2.0 is 200, etc.</field>
      <field type="uint16_t" name="min_version">Minimum MAVLink version supported</field>
      <field type="uint16_t" name="max_version">Maximum MAVLink version supported (set to the same value as version by default)</field>
      <field type="uint8_t[8]" name="spec_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
      <field type="uint8_t[8]" name="library_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
    </message>
  </messages>
</mavlink>
