"""Live one-screen view of an auvmpc vehicle over MAVLink.

``python -m auvmpc monitor --connect URL [--tlog FILE] [--once]``

URL is anything pymavlink's ``mavlink_connection`` understands
(``tcp:127.0.0.1:5760``, ``udpin:0.0.0.0:14550``, ``/dev/ttyUSB0``, a .tlog to
replay). The view shows mode, armed state, position and target, tracking
error, both MPC loops' status, the state estimator's innovation and
rejected solutions, tau and the link counters; ``--tlog`` records
everything received; ``--once`` prints one snapshot and exits. A .tlog (or any
log file) is replayed read-only: nothing is sent into it, and the view of the
end of the log is printed when the file ends (with ``--once`` or without).

The project's MAVLink dialect (``firmware/protocol/auvmpc.xml`` on top of
pymavlink's ``common.xml``) is generated with mavgen on first use into
``build/protocol/python`` and registered as ``pymavlink.dialects.v20.auvmpc``
(:func:`load_dialect`), so that the firmware's own messages decode.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

REPO = Path(__file__).resolve().parents[2]
DIALECT_XML = REPO / "firmware" / "protocol" / "auvmpc.xml"
DIALECT_PY = REPO / "build" / "protocol" / "python" / "auvmpc.py"
DIALECT_NAME = "auvmpc"

# HEARTBEAT custom_mode (the dialect's AUVMPC_MODE: ArduSub's numbers, docs/protocol.md)
MODES = {3: "AUTO (mission)", 4: "GUIDED", 7: "CIRCLE (spiral)", 16: "POSHOLD (hold)", 19: "MANUAL"}
QP_STATUS = {0: "optimal", 1: "iteration_limit", 2: "infeasible", 3: "not_convex", 4: "not_solved"}


def _generate_dialect(target: Path) -> None:
    """Run mavgen (Python 3, MAVLink 2) on the dialect staged next to common.xml."""
    import pymavlink
    from pymavlink.generator import mavgen

    src = Path(pymavlink.__file__).parent / "dialects" / "v20"
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("common.xml", "standard.xml", "minimal.xml", "development.xml"):
            shutil.copy(src / name, Path(tmp) / name)
        xml = Path(tmp) / "auvmpc.xml"
        shutil.copy(DIALECT_XML, xml)
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(target.stem + "_partial.py")  # mavgen wants a .py name
        opts = mavgen.Opts(str(partial), wire_protocol="2.0", language="Python3", validate=False)
        if not mavgen.mavgen(opts, [str(xml)]):
            raise RuntimeError(f"mavgen failed on {DIALECT_XML}")
        os.replace(partial, target)


def load_dialect() -> ModuleType:
    """The generated auvmpc dialect module, registered with pymavlink.

    After this call ``mavutil.mavlink_connection(url, dialect="auvmpc")`` and
    ``mavutil.set_dialect("auvmpc")`` work, in MAVLink 2.
    """
    os.environ["MAVLINK20"] = "1"
    modname = "pymavlink.dialects.v20." + DIALECT_NAME
    if modname in sys.modules:
        return sys.modules[modname]
    if not DIALECT_PY.exists() or DIALECT_PY.stat().st_mtime < DIALECT_XML.stat().st_mtime:
        _generate_dialect(DIALECT_PY)
    spec = importlib.util.spec_from_file_location(modname, DIALECT_PY)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)
    from pymavlink.dialects import v20

    setattr(v20, DIALECT_NAME, mod)
    return mod


@dataclass
class VehicleView:
    """What the monitor knows about the vehicle, updated message by message."""

    heartbeat: Any = None
    position: Any = None
    target: Any = None
    attitude: Any = None
    actuators: Any = None
    mpc: Any = None
    link: Any = None
    sys_status: Any = None
    mission_current: Any = None
    texts: list[str] = field(default_factory=list)
    received: int = 0
    last_heartbeat: float = 0.0

    def update(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        self.received += 1
        if kind == "HEARTBEAT":
            self.heartbeat = msg
            self.last_heartbeat = time.monotonic()
        elif kind == "LOCAL_POSITION_NED":
            self.position = msg
        elif kind == "POSITION_TARGET_LOCAL_NED":
            self.target = msg
        elif kind == "ATTITUDE":
            self.attitude = msg
        elif kind == "ACTUATOR_OUTPUT_STATUS":
            self.actuators = msg
        elif kind == "AUVMPC_MPC_STATUS":
            self.mpc = msg
        elif kind == "AUVMPC_LINK_STATS":
            self.link = msg
        elif kind == "SYS_STATUS":
            self.sys_status = msg
        elif kind == "MISSION_CURRENT":
            self.mission_current = msg
        elif kind == "STATUSTEXT":
            self.texts = (self.texts + [msg.text])[-5:]

    @property
    def armed(self) -> bool | None:
        if self.heartbeat is None:
            return None
        return bool(self.heartbeat.base_mode & 128)

    @property
    def tau(self) -> list[float] | None:
        return None if self.actuators is None else list(self.actuators.actuator[:5])

    def complete(self) -> bool:
        """Every part of the screen has data (the --once condition)."""
        return all(x is not None for x in (self.heartbeat, self.position, self.mpc, self.link, self.actuators))

    def render(self) -> str:
        lines: list[str] = []
        hb = self.heartbeat
        if hb is None:
            lines.append("vehicle: no heartbeat yet")
        else:
            from pymavlink import mavutil

            state = mavutil.mavlink.enums["MAV_STATE"][hb.system_status].name.replace("MAV_STATE_", "")
            vtype = mavutil.mavlink.enums["MAV_TYPE"][hb.type].name.replace("MAV_TYPE_", "")
            lines.append(
                f"vehicle {hb.get_srcSystem()}: {vtype}  mode {MODES.get(hb.custom_mode, hb.custom_mode)}  "
                f"{'ARMED' if self.armed else 'disarmed'}  state {state}"
            )
        if self.position is not None:
            p = self.position
            lines.append(f"position  x {p.x:9.3f}  y {p.y:9.3f}  z {p.z:9.3f} m   v {p.vx:6.3f} {p.vy:6.3f} {p.vz:6.3f} m/s")
        if self.target is not None:
            t = self.target
            lines.append(f"target    x {t.x:9.3f}  y {t.y:9.3f}  z {t.z:9.3f} m   yaw {t.yaw:6.3f} rad")
        if self.attitude is not None:
            a = self.attitude
            lines.append(f"attitude  pitch {a.pitch:7.4f}  yaw {a.yaw:7.4f} rad")
        if self.mpc is not None:
            m = self.mpc
            lines.append(f"tracking error {m.tracking_error:.4f} m   step {m.step}   solve {m.step_us} us (both loops)")
            lines.append(
                f"outer  {QP_STATUS.get(m.outer_status, m.outer_status):15s} it {m.outer_iterations:3d}  "
                f"active {m.outer_active:3d}  cost {m.outer_cost:11.4g}  slack {m.outer_slack:.3g}"
            )
            lines.append(
                f"inner  {QP_STATUS.get(m.inner_status, m.inner_status):15s} it {m.inner_iterations:3d}  "
                f"active {m.inner_active:3d}  cost {m.inner_cost:11.4g}  slack {m.inner_slack:.3g}"
            )
            if m.flags & 32 or m.flags & 128:  # AUVMPC_MPC_FLAGS_CURRENT_KNOWN / _ESTIMATED
                how = "given" if m.flags & 32 else "estimated"
                lines.append(f"current   n {m.current_n:7.3f}  e {m.current_e:7.3f}  d {m.current_d:7.3f} m/s ({how})")
            if getattr(m, "est_period_ticks", 0):  # the state estimator ran (EST_ENABLE, docs/estimator.md)
                lines.append(f"estimator innovation {m.est_innovation:6.2f} sigma   rejected {m.est_rejected}")
        tau = self.tau
        if tau is not None:
            lines.append("tau  " + "  ".join(f"{v:8.2f}" for v in tau) + "   [N N N Nm Nm]")
        if self.mission_current is not None:
            mc = self.mission_current
            lines.append(f"mission item {mc.seq} of {mc.total}")
        if self.link is not None:
            k = self.link
            lines.append(
                f"link rx {k.rx_frames} tx {k.tx_frames}  bad crc {k.rx_bad_crc}  unknown {k.rx_unknown_id}  "
                f"bad sig {k.rx_bad_signature}  odom rej {k.odometry_rejected}  param rej {k.param_rejected}  "
                f"mission rej {k.mission_rejected}  cmd rej {k.command_rejected}"
            )
        lines.append(f"monitor received {self.received} messages")
        for t in self.texts:
            lines.append(f"  > {t}")
        return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m auvmpc monitor", description=__doc__.splitlines()[0])
    p.add_argument("--connect", default="tcp:127.0.0.1:5760", metavar="URL",
                   help="pymavlink connection string (default tcp:127.0.0.1:5760)")
    p.add_argument("--tlog", metavar="FILE", help="record every received message to this telemetry log")
    p.add_argument("--once", action="store_true", help="print one complete snapshot and exit")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds to wait for the vehicle (--once: for a complete snapshot)")
    p.add_argument("--rate", type=float, default=4.0, help="screen refreshes per second")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if not (math.isfinite(args.timeout) and args.timeout > 0 and math.isfinite(args.rate) and args.rate > 0):
        print("monitor: --timeout and --rate must be finite and > 0", file=sys.stderr)
        return 2
    load_dialect()
    from pymavlink import mavutil

    try:
        conn = mavutil.mavlink_connection(args.connect, dialect=DIALECT_NAME, autoreconnect=True,
                                          source_system=255, source_component=190)
    except (OSError, ValueError) as exc:
        print(f"monitor: cannot connect to {args.connect!r}: {exc}", file=sys.stderr)
        return 1
    # A log file is replayed, never written to (no ground-station heartbeat).
    replay = isinstance(conn, mavutil.mavlogfile)
    if args.tlog:
        conn.setup_logfile(args.tlog, mode="wb")
    view = VehicleView()
    start = time.monotonic()
    next_draw = 0.0
    last_gcs_hb = 0.0
    interactive = sys.stdout.isatty() and not args.once
    try:
        while True:
            now = time.monotonic()
            if not replay and now - last_gcs_hb >= 1.0:
                conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_gcs_hb = now
            msg = conn.recv_match(blocking=not replay, timeout=0.1)
            if msg is not None:
                view.update(msg)
            elif replay:  # end of the log: the view of its end
                print(view.render())
                if view.received == 0:
                    print(f"monitor: {args.connect}: the log holds no MAVLink message", file=sys.stderr)
                    return 1
                return 0
            if args.once and not replay:
                if view.complete():
                    print(view.render())
                    return 0
                if now - start > args.timeout:
                    print(view.render())
                    print(f"monitor: no complete snapshot within {args.timeout:g} s", file=sys.stderr)
                    return 1
                continue
            if replay:
                continue  # a log is read to its end
            if view.heartbeat is None and now - start > args.timeout:
                print(f"monitor: no heartbeat from {args.connect} within {args.timeout:g} s", file=sys.stderr)
                return 1
            if now >= next_draw:
                next_draw = now + 1.0 / args.rate
                if interactive:
                    sys.stdout.write("\x1b[H\x1b[2J")
                print(view.render() + ("" if interactive else "\n"), flush=True)
    except KeyboardInterrupt:
        return 0
    finally:
        conn.close()


if __name__ == "__main__":
    sys.exit(main())
