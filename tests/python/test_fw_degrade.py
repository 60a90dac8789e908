"""Safe degradation on the POSIX firmware, through MAVLink (docs/mpc.md, "Outputs are safe").

A QP that cannot be solved (forced with MPC_QP_MAXIT = 1 from a state whose QPs need
more iterations) holds the previous output for at most MPC_HOLD_MAX control steps,
then the loop falls back: tau ramps to zero at the increment bound. AUVMPC_MPC_STATUS
carries AUVMPC_MPC_FLAGS_FALLBACK, a STATUSTEXT says so, HEARTBEAT reports
MAV_STATE_CRITICAL; a solvable QP ends it (STATUSTEXT again).
"""

from __future__ import annotations

from typing import Any

from fw_harness import collect, command, mavlink, send_odometry, wait_msg

# fw and conn: conftest.py's fixtures (a POSIX firmware on free ports with its own storage).

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
START = mavlink.MAV_CMD_MISSION_START
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
INT = mavlink.MAV_PARAM_TYPE_INT32
FALLBACK = mavlink.AUVMPC_MPC_FLAGS_FALLBACK
HELD = mavlink.AUVMPC_MPC_FLAGS_OUTER_HELD | mavlink.AUVMPC_MPC_FLAGS_INNER_HELD
DTAU = [50.0, 50.0, 50.0, 10.0, 10.0]  # the default increment bounds (MPC_I_DU_*)
HOLD = 3


def set_param(conn: Any, name: str, value: float) -> None:
    conn.mav.param_set_send(1, 1, name.encode(), value, INT)
    echo = wait_msg(conn, "PARAM_VALUE", timeout=20.0, cond=lambda m: m.param_id == name)
    assert echo is not None and echo.param_value == value


def step(conn: Any, t_us: int, **odo: Any) -> tuple[Any, list[float]]:
    """One control step (ODOMETRY at t_us): its AUVMPC_MPC_STATUS and tau."""
    send_odometry(conn, t_us, **odo)
    got = collect(conn, ["AUVMPC_MPC_STATUS", "ACTUATOR_OUTPUT_STATUS"], timeout=20.0,
                  until=lambda ms: {m.get_type() for m in ms if m.time_usec == t_us} ==
                  {"AUVMPC_MPC_STATUS", "ACTUATOR_OUTPUT_STATUS"})
    mpc = next(m for m in got if m.get_type() == "AUVMPC_MPC_STATUS" and m.time_usec == t_us)
    act = next(m for m in got if m.get_type() == "ACTUATOR_OUTPUT_STATUS" and m.time_usec == t_us)
    return mpc, list(act.actuator[:5])


def test_failed_qp_holds_then_ramps_tau_to_zero_and_recovers(conn: Any) -> None:
    set_param(conn, "MPC_HOLD_MAX", HOLD)
    # Moving fast, 5 m off the spiral: both QPs need several iterations.
    odo = {"vel": (-1.0, 0.5, -0.5), "rates": (0.0, 0.04, -0.04)}
    send_odometry(conn, 0, **odo)
    assert command(conn, ARM, 1).result == ACCEPTED
    assert command(conn, START).result == ACCEPTED
    t = 500_000
    mpc, tau = step(conn, t, **odo)
    assert mpc.flags & (FALLBACK | HELD) == 0 and any(abs(v) > 1.0 for v in tau)
    set_param(conn, "MPC_QP_MAXIT", 1)
    statustexts: list[str] = []
    history = []
    for k in range(1, HOLD + 12):
        t += 500_000
        send_odometry(conn, t, **odo)
        got = collect(conn, ["AUVMPC_MPC_STATUS", "ACTUATOR_OUTPUT_STATUS", "STATUSTEXT"], timeout=20.0,
                      until=lambda ms, t=t: {m.get_type() for m in ms if getattr(m, "time_usec", None) == t} ==
                      {"AUVMPC_MPC_STATUS", "ACTUATOR_OUTPUT_STATUS"})
        statustexts += [m.text for m in got if m.get_type() == "STATUSTEXT"]
        mpc = next(m for m in got if m.get_type() == "AUVMPC_MPC_STATUS" and m.time_usec == t)
        act = next(m for m in got if m.get_type() == "ACTUATOR_OUTPUT_STATUS" and m.time_usec == t)
        history.append((mpc, list(act.actuator[:5])))
    # Steps 1..HOLD: the inner QP fails, tau held bit for bit (float32 on the wire).
    for k, (mpc, tau_k) in enumerate(history[:HOLD], start=1):
        assert mpc.inner_status != 0 and mpc.flags & mavlink.AUVMPC_MPC_FLAGS_INNER_HELD, k
        assert mpc.flags & FALLBACK == 0
        assert tau_k == tau
    # Then the fallback: towards zero by at most the increment bound each step, zero within
    # ceil(max |tau| / du) steps, flagged in every report.
    prev = tau
    for mpc, tau_k in history[HOLD:]:
        assert mpc.flags & FALLBACK
        for d in range(5):
            assert abs(tau_k[d]) <= abs(prev[d]) + 1e-4
            assert abs(tau_k[d] - prev[d]) <= DTAU[d] * (1 + 1e-5) + 1e-4
        prev = tau_k
    ramp = max(int(-(-abs(tau[d]) // DTAU[d])) for d in range(5))
    assert HOLD + ramp <= len(history)
    assert history[HOLD + ramp - 1][1] == [0.0] * 5
    assert any("fallback" in s for s in statustexts)
    hb = wait_msg(conn, "HEARTBEAT", timeout=20.0)
    assert hb.system_status == mavlink.MAV_STATE_CRITICAL
    # The QP solvable again: the fallback ends, the state is reported as before.
    set_param(conn, "MPC_QP_MAXIT", 0)
    got_text: list[str] = []
    for _ in range(2):
        t += 500_000
        send_odometry(conn, t, **odo)
        got = collect(conn, ["AUVMPC_MPC_STATUS", "STATUSTEXT"], timeout=20.0,
                      until=lambda ms, t=t: any(m.get_type() == "AUVMPC_MPC_STATUS" and m.time_usec == t
                                                for m in ms))
        got_text += [m.text for m in got if m.get_type() == "STATUSTEXT"]
    mpc = next(m for m in got if m.get_type() == "AUVMPC_MPC_STATUS" and m.time_usec == t)
    assert mpc.flags & (FALLBACK | HELD) == 0 and mpc.inner_status == 0
    assert any("fallback ended" in s for s in got_text)
    hb = wait_msg(conn, "HEARTBEAT", timeout=20.0, cond=lambda m: m.system_status == mavlink.MAV_STATE_ACTIVE)
    assert hb is not None
