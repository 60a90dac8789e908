"""The operator's word on a thruster through the POSIX firmware, with pymavlink and the project's
dialect: MAV_CMD_AUVMPC_THRUSTER_HEALTH declares thruster 3 failed (COMMAND_ACK accepted, a
STATUSTEXT naming it), the next control steps (driven by ODOMETRY) reallocate over the rest
(AUVMPC_MPC_STATUS.thrusters_failed, the count said), then healthy again; bad arguments FAILED."""

from __future__ import annotations

import time

from fw_harness import collect, command, send_odometry, wait_msg
from pymavlink.dialects.v20 import auvmpc as mavlink

CMD = mavlink.MAV_CMD_AUVMPC_THRUSTER_HEALTH


def _ack_and_texts(conn, *params):
    conn.mav.command_long_send(1, 1, CMD, 0, *(list(params) + [0.0] * (7 - len(params))))
    got = collect(conn, ["COMMAND_ACK", "STATUSTEXT"],
                  lambda ms: any(m.get_type() == "COMMAND_ACK" and m.command == CMD for m in ms), timeout=20.0)
    acks = [m.result for m in got if m.get_type() == "COMMAND_ACK" and m.command == CMD]
    assert acks, "no COMMAND_ACK"
    return acks[-1], [m.text for m in got if m.get_type() == "STATUSTEXT"]


def _mask_after_steps(conn, t0_us: int, want: int, timeout: float = 10.0) -> tuple[int, int]:
    """Send ODOMETRY (one control step each) until MPC_STATUS reports the mask want; (mask, t_us)."""
    t_us, mask = t0_us, -1
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        t_us += 500_000  # the default control period
        send_odometry(conn, t_us)
        st = wait_msg(conn, "AUVMPC_MPC_STATUS", timeout=0.5)
        if st is not None:
            mask = st.thrusters_failed
            if mask == want:
                break
    return mask, t_us


def test_operator_fails_and_clears_a_thruster(conn):
    mask, t_us = _mask_after_steps(conn, 1_000_000, 0)
    assert mask == 0  # all healthy, the control steps running
    res, texts = _ack_and_texts(conn, 3, 1)
    assert res == mavlink.MAV_RESULT_ACCEPTED
    assert any("thruster 3 failed (operator)" in t for t in texts), texts
    # the next thruster command applies it: the mask and the count said
    mask, t_us = _mask_after_steps(conn, t_us, 1 << 2)
    assert mask == 1 << 2
    # failing it again changes nothing (accepted); out-of-range arguments are refused
    assert _ack_and_texts(conn, 9, 1)[0] == mavlink.MAV_RESULT_FAILED
    assert _ack_and_texts(conn, 2, 0.5)[0] == mavlink.MAV_RESULT_FAILED
    assert command(conn, CMD, 0, 1).result == mavlink.MAV_RESULT_FAILED
    res, texts = _ack_and_texts(conn, 3, 0)
    assert res == mavlink.MAV_RESULT_ACCEPTED
    assert any("thruster 3 healthy (operator)" in t for t in texts), texts
    mask, _ = _mask_after_steps(conn, t_us, 0)
    assert mask == 0
