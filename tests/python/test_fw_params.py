"""Parameter protocol of the POSIX firmware: list, read, set, refusals, persistence."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from fw_harness import (
    FirmwareProcess,
    collect,
    connect,
    link_stats,
    mavlink,
    read_param,
    wait_msg,
)

REAL, INT, U8 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_UINT8


def download_all(conn: Any, timeout: float = 30.0) -> dict[int, Any]:
    conn.mav.param_request_list_send(1, 1)
    got: dict[int, Any] = {}
    end = time.monotonic() + timeout
    count = None
    while time.monotonic() < end and (count is None or len(got) < count):
        m = wait_msg(conn, "PARAM_VALUE", timeout=0.5)
        if m is None:
            continue
        count = m.param_count
        got[m.param_index] = m
    return got


def test_full_list_is_consistent_with_count_and_index(conn: Any) -> None:
    got = download_all(conn)
    assert got, "no PARAM_VALUE"
    counts = {m.param_count for m in got.values()}
    assert len(counts) == 1
    count = counts.pop()
    assert count > 100  # every controller setting, trajectory, failsafe and telemetry parameter
    assert sorted(got) == list(range(count))
    names = [got[i].param_id for i in range(count)]
    assert len(set(names)) == count
    assert all(1 <= len(n) <= 16 for n in names)
    assert {got[i].param_type for i in range(count)} <= {REAL, INT, U8}
    for required in ("MPC_TS", "MPC_O_NP", "MPC_I_NC", "MPC_O_Q_X", "MPC_I_UMAX_U", "SPI_OMEGA", "MIS_SPEED",
                     "FS_NAV_TMO", "TEL_MPC_HZ"):
        assert required in names
    by_name = {m.param_id: m for m in got.values()}
    # The defaults are the paper's numbers (core library defaults).
    assert by_name["MPC_TS"].param_value == 0.5
    assert by_name["MPC_O_NP"].param_value == 40 and by_name["MPC_O_NP"].param_type == INT
    assert by_name["MPC_I_UMAX_U"].param_value == 200.0
    # Reading by index gives the same parameter as the list.
    conn.mav.param_request_read_send(1, 1, b"", 5)
    m = wait_msg(conn, "PARAM_VALUE", cond=lambda x: x.param_index == 5)
    assert m is not None and m.param_id == names[5]


def test_set_and_read_back(conn: Any) -> None:
    conn.mav.param_set_send(1, 1, b"MIS_SPEED", 0.75, REAL)
    echo = wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED")
    assert echo is not None and abs(echo.param_value - 0.75) < 1e-6
    assert abs(read_param(conn, "MIS_SPEED").param_value - 0.75) < 1e-6
    conn.mav.param_set_send(1, 1, b"MPC_O_NP", 20, INT)
    echo = wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MPC_O_NP")
    assert echo.param_value == 20 and echo.param_type == INT


def test_out_of_range_wrong_type_and_inconsistent_sets_are_refused(conn: Any) -> None:
    before = link_stats(conn).param_rejected
    cases = [
        (b"MIS_SPEED", 99.0, REAL),      # above its range
        (b"MIS_SPEED", float("nan"), REAL),
        (b"MPC_O_NP", 99.0, REAL),       # sent as REAL32 (as MAVProxy does): converted, then out of range
        (b"MPC_O_NP", 20.5, INT),        # not an integer
    ]
    for name, value, ptype in cases:
        conn.mav.param_set_send(1, 1, name, value, ptype)
        echo = wait_msg(conn, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n.decode())
        assert echo is not None, name
        # The old value is re-sent.
        assert echo.param_value == {"MIS_SPEED": 0.5, "MPC_O_NP": 40}[name.decode()]
    # In range one by one, refused as a combination: Nc above Np.
    conn.mav.param_set_send(1, 1, b"MPC_O_NC", 2, INT)
    assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MPC_O_NC").param_value == 2
    conn.mav.param_set_send(1, 1, b"MPC_O_NP", 3, INT)
    assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MPC_O_NP").param_value == 3
    conn.mav.param_set_send(1, 1, b"MPC_O_NC", 4, INT)  # in its range, but Nc = 4 > Np = 3
    got = collect(conn, ["PARAM_VALUE", "STATUSTEXT"],
                  until=lambda ms: any(m.get_type() == "PARAM_VALUE" and m.param_id == "MPC_O_NC" for m in ms))
    assert [m.param_value for m in got if m.get_type() == "PARAM_VALUE" and m.param_id == "MPC_O_NC"] == [2]
    assert any(m.get_type() == "STATUSTEXT" and "MPC_O_NC" in m.text and "refused" in m.text for m in got)
    # Unknown names get no PARAM_VALUE; all five refusals are counted.
    conn.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, REAL)
    stats = link_stats(conn, cond=lambda s: s.param_rejected >= before + 6)
    assert stats.param_rejected == before + 6
    # Valid traffic after it is answered as before.
    assert read_param(conn, "MIS_SPEED").param_value == 0.5


def test_values_survive_a_restart(tmp_path: Path) -> None:
    storage = tmp_path / "persist.storage"
    f = FirmwareProcess(storage)
    c = connect(f)
    c.mav.param_set_send(1, 1, b"SPI_RADIUS", 12.5, REAL)
    assert wait_msg(c, "PARAM_VALUE", cond=lambda m: m.param_id == "SPI_RADIUS").param_value == 12.5
    c.mav.param_set_send(1, 1, b"MPC_I_NC", 3, INT)
    assert wait_msg(c, "PARAM_VALUE", cond=lambda m: m.param_id == "MPC_I_NC").param_value == 3
    c.close()
    assert f.stop() == 0
    assert storage.exists()
    f2 = FirmwareProcess(storage)
    c2 = connect(f2)
    try:
        assert read_param(c2, "SPI_RADIUS").param_value == 12.5
        assert read_param(c2, "MPC_I_NC").param_value == 3
        assert read_param(c2, "MIS_SPEED").param_value == 0.5  # untouched ones keep their defaults
    finally:
        c2.close()
        f2.stop()
    # A damaged copy is outvoted by the other one: the stored values stay in force.
    data = bytearray(storage.read_bytes())
    data[20] ^= 0xFF
    storage.write_bytes(bytes(data))
    f3 = FirmwareProcess(storage)
    c3 = connect(f3)
    try:
        assert read_param(c3, "SPI_RADIUS").param_value == 12.5
    finally:
        c3.close()
        f3.stop()
