"""Write the committed seed corpora of the fuzz harnesses (tests/fuzz/seeds/NAME/).

    .venv/bin/python tests/fuzz/make_seeds.py

Small valid inputs that reach deep into each target: MAVLink sessions built
with pymavlink and the project's dialect (navigation, arming, the spiral, a
mission upload, parameter sets, signing set-up), SLCAN lines, DroneCAN frames
of the three types built with the dronecan package, a storage image, QP and
controller inputs. Deterministic: the same files every run.
"""

from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SEEDS = ROOT / "tests" / "fuzz" / "seeds"
sys.path.insert(0, str(ROOT / "host"))


def mav():
    from auvmpc.monitor import load_dialect

    d = load_dialect()
    m = d.MAVLink(None, srcSystem=255, srcComponent=190)
    return d, m


def pack(m, msg) -> bytes:
    return msg.pack(m)


def odo(d, m, t_us, x=0.0, y=0.0, z=0.0, u=0.0):
    return pack(m, d.MAVLink_odometry_message(t_us, 1, 12, x, y, z, [1.0, 0.0, 0.0, 0.0], u, 0.0, 0.0, 0.0, 0.0,
                                              0.0, [math.nan] + [0.0] * 20, [math.nan] + [0.0] * 20, 0, 0, 100))


def cmd(d, m, command, p1=0.0):
    return pack(m, d.MAVLink_command_long_message(1, 1, command, 0, p1, 0, 0, 0, 0, 0, 0))


def mavlink_seeds() -> dict[str, bytes]:
    d, m = mav()
    out = {}
    s = odo(d, m, 1) + cmd(d, m, 400, 1.0) + cmd(d, m, 300)
    for k in range(12):
        s += pack(m, d.MAVLink_auvmpc_water_current_message(k * 250_000, 0.1, 0.1, 0.0, math.nan, 100))
        s += odo(d, m, k * 250_000, 0.2 * k, 10.0, 0.0, 0.3)
    out["spiral"] = s
    s = odo(d, m, 1) + pack(m, d.MAVLink_param_request_list_message(1, 1))
    s += pack(m, d.MAVLink_param_set_message(1, 1, b"MPC_O_NP", 20.0, 6))
    s += pack(m, d.MAVLink_param_set_message(1, 1, b"MPC_TS", 0.1, 9))
    s += pack(m, d.MAVLink_param_set_message(1, 1, b"TEL_ATT_HZ", 1e-20, 9))
    s += pack(m, d.MAVLink_param_request_read_message(1, 1, b"MPC_I_NP", -1))
    s += cmd(d, m, 400, 1.0) + odo(d, m, 200_000) + odo(d, m, 400_000)
    out["params"] = s
    s = pack(m, d.MAVLink_mission_count_message(1, 1, 2, 0))
    s += pack(m, d.MAVLink_mission_item_int_message(1, 1, 0, 1, 16, 0, 1, 0, 0.5, 0, 0, 20000, 0, 1.0, 0))
    s += pack(m, d.MAVLink_mission_item_int_message(1, 1, 1, 1, 16, 0, 1, 0, 0.5, 0, 0, 20000, 20000, 1.0, 0))
    s += pack(m, d.MAVLink_mission_request_list_message(1, 1, 0))
    s += pack(m, d.MAVLink_mission_request_int_message(1, 1, 1, 0))
    s += pack(m, d.MAVLink_param_set_message(1, 1, b"TRAJ_SOURCE", 1.0, 6))
    s += odo(d, m, 1) + cmd(d, m, 400, 1.0) + cmd(d, m, 300)
    for k in range(6):
        s += odo(d, m, 500_000 * k, 0.5 * k, 0.0, 0.0, 0.5)
    s += cmd(d, m, 193, 0.0) + cmd(d, m, 193, 1.0) + pack(m, d.MAVLink_mission_set_current_message(1, 1, 1))
    s += pack(m, d.MAVLink_mission_clear_all_message(1, 1, 0))
    out["mission"] = s
    s = pack(m, d.MAVLink_setup_signing_message(1, 1, bytes(range(32)), 1000))
    s += pack(m, d.MAVLink_timesync_message(0, 5)) + cmd(d, m, 512, 42201.0) + cmd(d, m, 520)
    s += pack(m, d.MAVLink_file_transfer_protocol_message(0, 1, 1, bytes(251)))
    s += pack(m, d.MAVLink_command_int_message(1, 1, 1, 400, 0, 0, 0, 0, 0, 0, 0, 0, 0))
    s += pack(m, d.MAVLink_setup_signing_message(1, 1, bytes(32), 0))
    s += pack(m, d.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    out["signing"] = s
    # the standard modes protocol and GUIDED's targets (firmware/app/std_modes.c, guided_target.c)
    s = odo(d, m, 1) + cmd(d, m, 400, 1.0)
    s += pack(m, d.MAVLink_command_long_message(1, 1, 512, 0, 435, 0, 0, 0, 0, 0, 0))
    s += pack(m, d.MAVLink_command_long_message(1, 1, 512, 0, 435, 3, 0, 0, 0, 0, 0))
    s += pack(m, d.MAVLink_command_long_message(1, 1, 512, 0, 436, 0, 0, 0, 0, 0, 0))
    s += cmd(d, m, 262, 6.0) + cmd(d, m, 262, 1.0) + cmd(d, m, 176, 1.0)
    s += pack(m, d.MAVLink_command_long_message(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0))
    s += pack(m, d.MAVLink_set_gps_global_origin_message(1, 464530000, 65880000, 372000, 0))
    s += pack(m, d.MAVLink_set_position_target_global_int_message(0, 1, 1, 6, 0b100111111000, 464531000,
                                                                   65880500, -2.0, 0, 0, 0, 0, 0, 0, 1.5, 0))
    s += pack(m, d.MAVLink_set_position_target_local_ned_message(0, 1, 1, 9, 0b100111111000, 1.0, 0.0, 0.0,
                                                                  0, 0, 0, 0, 0, 0, -0.5, 0))
    for k in range(1, 5):
        s += odo(d, m, 500_000 * k)
    out["modes"] = s
    return out


def can_seeds() -> tuple[dict[str, bytes], dict[str, bytes], dict[str, bytes]]:
    import dronecan
    from dronecan import transport
    from dronecan.driver.common import CANFrame  # noqa: F401  (import check)

    def frames(msg, source, tid):
        t = transport.Transfer(transfer_id=tid, source_node_id=source, payload=msg, transfer_priority=16)
        return [(f.message_id, bytes(f.bytes)) for f in t.to_frames()]

    st = dronecan.uavcan.equipment.esc.Status(error_count=1, voltage=16.0, current=2.5, temperature=300.0,
                                             rpm=1500, power_rating_pct=30, esc_index=2)
    ns = dronecan.uavcan.protocol.NodeStatus(uptime_sec=5, health=0, mode=0, sub_mode=0,
                                             vendor_specific_status_code=7)
    rc = dronecan.uavcan.equipment.esc.RawCommand(cmd=[100, -100, 0, 8191, -8192, 5, 6, 7])
    all_frames = frames(st, 22, 3) + frames(ns, 22, 4) + frames(rc, 9, 5) + frames(st, 23, 6)
    dc = b""
    for can_id, data in all_frames:
        dc += struct.pack("<IB", can_id, len(data)) + data.ljust(8, b"\0") + b"\x01"
    slcan = b"O\r"
    for can_id, data in all_frames:
        slcan += f"T{can_id:08X}{len(data)}{data.hex().upper()}\r".encode()
    sl = {"session": b"\x02\x00" + b"S8\rV\rN\rF\rZ1\rM00000000\rm00000000\rs0014\rO\r" + slcan[2:] + b"C\rL\rt1231AA\r",
          "frames": b"\x01\x00" + slcan}
    tau = struct.pack("<5f", 20.0, -5.0, 3.0, 1.0, -2.0)
    cl = {"enabled": tau + b"\x01\x00" + slcan + b"T1234\rV\r",
          "disabled": tau + b"\x00\x00" + slcan,
          "nan_tau": struct.pack("<5f", math.nan, 0, 0, 0, 0) + b"\x01\x00" + slcan}
    return {"transfers": dc}, sl, cl


def storage_seeds() -> dict[str, bytes]:
    out = {"fixed_header_crc": bytes([0x06]) + bytes(12) + struct.pack("<f", 0.5) * 160 + b"\x01" + bytes(32)
           + struct.pack("<Q", 1 << 63)}
    vals = b""
    for idx, v, t in ((0, 0.25, 9), (8, 2.147e10, 6), (8, 12.0, 6), (9, 2.5, 6), (200, 1.0, 9)):
        vals += struct.pack("<HfB", idx, v, t)
    out["param_checks"] = b"\x01" + vals
    # corrupted copies (mode bit 4): flags (truncate 0/1, missing 0/1), two lengths, (file, offset, xor) edits
    out["copies-intact"] = bytes([0x10, 0, 0, 0, 0, 0])
    out["copies-flip0"] = bytes([0x10, 0, 0, 0, 0, 0, 0, 40, 0, 0x04])
    out["copies-flip1"] = bytes([0x10, 0, 0, 0, 0, 0, 1, 200, 1, 0x80])
    out["copies-trunc0"] = bytes([0x10, 1, 100, 0, 0, 0])
    out["copies-trunc-both"] = bytes([0x10, 3, 10, 0, 20, 0])
    out["copies-missing1"] = bytes([0x10, 8, 0, 0, 0, 0])
    return out


def main() -> None:
    groups = {"mavlink": mavlink_seeds(), "storage": storage_seeds()}
    groups["dronecan"], groups["slcan"], groups["can_link"] = can_seeds()
    qp = {}
    qp["box"] = bytes([3, 2, 0, 2]) + bytes((i * 37) % 256 for i in range(80))
    qp["rows"] = bytes([7, 9, 0, 3]) + bytes((i * 91 + 7) % 256 for i in range(300))
    qp["raw"] = bytes([2, 1, 2, 0]) + struct.pack("<12f", 1, 0, 0, 1, 1, -1, -2, 2, -2, 2, 1, 1)
    groups["qp"] = qp
    ctl = {"default": bytes([0]) + bytes((i * 13) % 256 for i in range(64 * 4)),
           "short_horizon": bytes([2]) + bytes([8]) + struct.pack("<f", 10.0) + bytes([0]) + struct.pack("<f", 0.2)
           + bytes((i * 29 + 3) % 256 for i in range(64 * 3))}
    groups["controller"] = ctl
    for name, files in groups.items():
        d = SEEDS / name
        d.mkdir(parents=True, exist_ok=True)
        for fname, data in files.items():
            (d / fname).write_bytes(data)
        print(f"{name}: {len(files)} seeds, {sum(len(v) for v in files.values())} bytes")


if __name__ == "__main__":
    main()
