"""Real-time SITL: the firmware and the plant run on the wall clock (or X times
it) until Ctrl-C, with ground stations connected as to a vehicle.

    python -m hil_sim sitl [--target posix|qemu|...] [--scenario NAME|FILE] [--speed X]
                           [--state DIR] [--mavlink-port 5760] [--udp-out 127.0.0.1:14550]
                           [--can-port 5770] [--precision float|double] [--thruster-tau S]
                           [--origin LAT,LON,ALT] [--duration S]

What runs (docs/sitl.md):

* the firmware, with its storage in the state folder (parameters, signing key,
  origin and mission survive a restart);
* the one simulation loop of SIL and HIL (auvmpc.simcore) behind a
  wall-clock pacer: the plant of the scenario (its vehicle model, start pose,
  water current, plant.dt), its ``[navigation]`` source (what ODOMETRY
  carries: noisy, at its rate, late), the thruster chain (--thruster-tau, the
  firmware's --precision), the current told to the firmware when the scenario
  says so; one ODOMETRY per plant step, paced so that simulated time runs
  ``speed`` times the wall clock; only what the firmware is given differs
  from HIL: ground stations set it up and arm it, not the host;
* the eight ESCs on the DroneCAN bus (esc.Status, NodeStatus);
* the CAN bus on TCP 127.0.0.1:5770 (--can-port, printed at start; 0: a free
  one): an SLCAN hub (hil_sim.canbus.SlcanHub) that several nodes can join
  (python-can slcan, the dronecan package's tools): they see the firmware's
  and the ESCs' frames and may send their own;
* ground stations: TCP 127.0.0.1:5760, several at once, and UDP datagrams to
  127.0.0.1:14550 (ArduPilot SITL's udpout: MAVProxy and QGroundControl
  listen there by default). posix: the firmware serves them itself
  (firmware/ports/posix); qemu: the board has one UART, so this process
  serves them and forwards whole frames of each ground station to it.

A fresh state folder gets the origin (--origin, default a point of Lake
Geneva, 372 m above sea level) and MIS_LOC_SCALE = 7 (local-frame mission
items as MAVProxy sends them); later starts keep what is stored. SIGINT or
SIGTERM stops it: thrust zero, the firmware stopped (SIGTERM, then SIGKILL),
exit 0. The firmware is also told to die with this process (PR_SET_PDEATHSIG)
so that a killed SITL leaves no firmware behind.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import select
import signal
import socket
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .errors import HilError

DEFAULT_ORIGIN = (46.4530, 6.5880, 372.0)  # Lake Geneva off Lausanne, surface 372 m AMSL
STATE_DEFAULT = "out/sitl"
_HOSTPORT = re.compile(r"^([0-9.]+):([1-9][0-9]{0,4})$")


class Router:
    """Ground stations for a target with one MAVLink byte stream (QEMU's UART0).

    TCP clients on 127.0.0.1:port (several, each with its own pymavlink
    parser: only whole frames go to the firmware) and UDP datagrams to
    udp_out (replies taken from there). write() sends the firmware's bytes to
    all; recv() is the next whole frame of any ground station. Used as
    MavEndpoint's ``gcs`` (hil_sim.mav).
    """

    def __init__(self, port: int, udp_out: str | None, dialect: Any):
        self.dialect = dialect
        self.srv = socket.socket()
        self.srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.srv.bind(("127.0.0.1", port))
        self.srv.listen(8)
        self.srv.setblocking(False)
        self.port = self.srv.getsockname()[1]
        self.clients: dict[socket.socket, Any] = {}
        self.udp: Any = None
        self.udp_dest: Any = None
        self.udp_parser: Any = None
        if udp_out:
            host, p = udp_out.rsplit(":", 1)
            self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.udp.setblocking(False)
            self.udp_dest = (host, int(p))
            self.udp_parser = self._parser()
        self.pending: list[bytes] = []

    def _parser(self):
        m = self.dialect.MAVLink(None)
        m.robust_parsing = True
        return m

    def write(self, data: bytes) -> None:
        for c in list(self.clients):
            try:
                c.sendall(data)
            except OSError:
                self._drop(c)
        if self.udp is not None:
            try:
                self.udp.sendto(data, self.udp_dest)
            except OSError:
                pass

    def _drop(self, c: socket.socket) -> None:
        self.clients.pop(c, None)
        c.close()

    def recv(self) -> bytes | None:
        if not self.pending:
            self._poll()
        return self.pending.pop(0) if self.pending else None

    def _poll(self) -> None:
        while True:
            try:
                c, _ = self.srv.accept()
            except (BlockingIOError, OSError):
                break
            c.setblocking(False)
            c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.clients[c] = self._parser()  # a new client starts with a fresh parser
        socks = list(self.clients) + ([self.udp] if self.udp is not None else [])
        if not socks:
            return
        r, _, _ = select.select(socks, [], [], 0)
        for s in r:
            try:
                data = s.recv(65536)
            except OSError:
                data = b""
            if s is self.udp:
                parser = self.udp_parser
            else:
                if not data:
                    self._drop(s)  # its partial frame goes with its parser
                    continue
                parser = self.clients[s]
            for m in parser.parse_buffer(data) or []:
                if m.get_type() != "BAD_DATA":
                    self.pending.append(bytes(m.get_msgbuf()))

    def close(self) -> None:
        for c in list(self.clients):
            self._drop(c)
        self.srv.close()
        if self.udp is not None:
            self.udp.close()


def plant_options_of_sitl() -> dict[str, Any]:
    """The SITL's plant options: a vehicle flown by hand meets the water surface, where the plant
    models one (Plant.surface)."""
    import dataclasses

    from auvmpc.plant import Plant

    return {"surface": True} if "surface" in {f.name for f in dataclasses.fields(Plant)} else {}


class SitlBackend:
    """The firmware as auvmpc.simcore's controller back end, paced on the wall clock.

    As hil_sim.runner.FirmwareBackend's lockstep (ODOMETRY with the
    navigation source's view on every plant step, the current when told, the
    RawCommand that answers it, the ESCs on the simulation clock), except
    that the firmware is neither set up nor armed by it (ground stations do
    that) and a disarm or a mode switch is the operator's, not an invalid run.
    Each step first waits until its simulated time is due on the wall clock
    (``speed`` times it). ``t0``: the simulated time of the loop's t = 0 (the
    SITL runs the loop in blocks; the firmware's clock runs on)."""

    name = "firmware"

    def __init__(self, sitl: Sitl, ts: float, n_ref: int):
        self.sitl = sitl
        self.ts, self.n_ref = ts, n_ref
        self.t0 = 0.0
        self.wall0 = 0.0
        self.n_texts = 0

    def decode(self, eta: Any, nu: Any, current: Any, roll: Any = None) -> tuple[np.ndarray, np.ndarray, Any]:
        from .fwview import navigation_seen

        return navigation_seen(eta, nu, current, roll)  # its ODOMETRY carries the roll (step)

    def reset(self) -> None:
        pass  # the firmware runs across blocks; the ground stations set it up

    def step(self, m: Any, traj: Any) -> Any:
        from auvmpc.simcore import Command, RunStopped

        from .fwview import odometry_msg

        sitl = self.sitl
        if sitl.stop_requested:
            raise RunStopped("stopped", "stopped", m.i)
        t = self.t0 + m.t
        ahead = self.wall0 + t / sitl.speed - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)  # pacing the simulation on the wall clock
        t_us = round(t * 1e6)
        mav, can = sitl.mav, sitl.can
        if m.current is not None:
            cur = m.current
            mav.send(mav.mav.auvmpc_water_current_encode(t_us, float(cur[0]), float(cur[1]), float(cur[2]),
                                                         math.nan, 100))
        eta, nu = m.eta, m.nu
        can.discard_pending()  # the RawCommand waited for next answers this ODOMETRY
        mav.send(odometry_msg(mav.mav, t_us, eta, nu, m.roll))  # m.roll: a 6-DOF plant's roll
        sitl.esc.poll(t)
        cmd = np.array(can.wait_raw_command(sitl.step_timeout, m.i, sitl._watch), dtype=np.int16)
        mav.pump(0.0)
        for text in mav.statustext[self.n_texts:]:
            sitl.log(f"sitl: firmware: {text}")
        self.n_texts = len(mav.statustext)
        if self.n_texts > 1000:
            del mav.statustext[:500]
            self.n_texts = len(mav.statustext)
        sitl.steps += 1
        return Command(cmd=cmd)

    def stats(self) -> dict[str, list]:
        return {}

    def explain(self, exc: Any) -> Any:
        return exc

    def close(self, steps: int) -> None:
        pass  # the SITL closes the firmware and the links (Sitl.close)


class Sitl:
    """One SITL session (see the module's docstring)."""

    #: Simulated seconds per loop block: the loop's log, current and navigation are drawn per block
    #: (memory bounded for a run until Ctrl-C); the plant's state and the firmware's clock run on.
    BLOCK_S = 600.0
    CAN_PORT = 5770

    def __init__(self, scenario: str = "paper-none", target: str = "posix", speed: float = 1.0,
                 state: str | Path = STATE_DEFAULT, mavlink_port: int = 5760,
                 udp_out: str | None = "127.0.0.1:14550", origin: tuple[float, float, float] | None = None,
                 log=print, can_port: int = CAN_PORT, precision: str = "float", thruster_tau: float = 0.1,
                 step_timeout: float = 2.0):
        from auvmpc import scenarios

        from . import targets

        if target not in targets.names(sitl=True):
            raise ValueError(f"--target: expected one of {', '.join(targets.names(sitl=True))}, got {target!r}")
        self.spec = targets.get(target)
        if precision not in self.spec.precisions:
            raise ValueError(f"--precision: target {target} is built in {', '.join(self.spec.precisions)}, "
                             f"got {precision!r}")
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"--speed: expected a positive number, got {speed!r}")
        if not (math.isfinite(thruster_tau) and 0 <= thruster_tau <= 1000):
            raise ValueError(f"--thruster-tau: expected a time constant of 0..1000 s, got {thruster_tau!r}")
        self.scn = scenarios.load(scenario)
        self.target_name = target
        self.speed = float(speed)
        self.state = Path(state)
        self.mavlink_port = mavlink_port
        self.udp_out = udp_out
        self.can_port = can_port
        self.precision = precision
        self.thruster_tau = float(thruster_tau)
        self.step_timeout = float(step_timeout)
        self.origin = origin or DEFAULT_ORIGIN
        self.log = log
        self.stop_requested = False
        self.steps = 0
        self.target: Any = None
        self.mav: Any = None
        self.can: Any = None
        self.hub: Any = None
        self.esc: Any = None
        self.router: Router | None = None

    # ------------------------------------------------------------------ set-up

    def start(self) -> None:
        from .canbus import CanEndpoint, SlcanHub
        from .mav import MavEndpoint, dialect

        self.state.mkdir(parents=True, exist_ok=True)
        storage = self.state / self.spec.storage_name
        fresh = not storage.exists()
        serves_gcs = self.spec.kind == "process"  # a board has one MAVLink UART: this process serves them
        self.target = self.spec.start(storage=storage, precision=self.precision,
                                      mavlink_port=self.mavlink_port if serves_gcs else 0,
                                      udp_out=self.udp_out if serves_gcs else None, die_with_parent=True)
        try:
            if serves_gcs:
                gcs_desc = f"tcp:127.0.0.1:{self.target.mavlink_port} (several clients, served by the firmware)"
            else:
                self.router = Router(self.mavlink_port, self.udp_out, dialect)
                gcs_desc = f"tcp:127.0.0.1:{self.router.port} (several clients, forwarded to UART0)"
            self.mav = MavEndpoint(self.target.mavlink_port)
            if self.router is not None:
                self.mav.gcs = self.router
            self.hub = SlcanHub(self.target.can_port, self.can_port)
            self.can = CanEndpoint(self.hub.port, shared=True)
        except BaseException:
            self.close()
            raise
        self.log(f"sitl: {self.target_name} firmware up; ground stations on {gcs_desc}"
                 + (f", udp-out {self.udp_out}" if self.udp_out else "")
                 + f"; scenario {self.scn.name}, speed x{self.speed:g}, state {self.state}")
        self.log(f"sitl: CAN bus (SLCAN, 1 Mbit/s, several nodes) on tcp:127.0.0.1:{self.hub.port}: "
                 f"python-can interface=slcan channel=socket://127.0.0.1:{self.hub.port}")
        if fresh:
            self._first_start()

    def _first_start(self) -> None:
        """A new state folder: MAVProxy's scaling of local items, and the origin."""
        m = self.mav
        m.send(m.mav.param_set_encode(1, 1, b"MIS_LOC_SCALE", 7.0, 6))
        m.wait(lambda x: x.get_type() == "PARAM_VALUE" and x.param_id == "MIS_LOC_SCALE", 5.0,
               "PARAM_VALUE of MIS_LOC_SCALE", self._alive)
        lat, lon, alt = self.origin
        m.send(m.mav.set_gps_global_origin_encode(1, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                                  int(round(alt * 1000)), 0))
        m.wait(lambda x: x.get_type() == "GPS_GLOBAL_ORIGIN", 5.0, "GPS_GLOBAL_ORIGIN", self._alive)
        self.log(f"sitl: new state: origin {lat:.6f} {lon:.6f} {alt:g} m, MIS_LOC_SCALE 7 (MAVProxy's local items)")

    def _alive(self) -> None:
        if self.target is not None and self.target.exit_status() is not None:
            raise HilError(f"firmware {self.target.describe_exit()}", "firmware_exited")

    # -------------------------------------------------------------------- loop

    def run(self, duration: float | None = None) -> int:
        """Run until stop() (Ctrl-C), the firmware dies, or duration simulated seconds; the plant
        steps done. The loop is auvmpc.simcore's, in blocks of BLOCK_S simulated seconds."""
        import dataclasses

        from auvmpc import sil as host_sil
        from auvmpc.simcore import TS_F32_TOL, LoopSpec, control_ratio, sample_count, simulate
        from auvmpc.thrusters import Thrusters

        from .esc import EscBank
        from .fwview import reference_trajectory

        scn = self.scn
        ctl, _ = host_sil.build_controller(scn, "dlmpc", self.precision)
        ts = float(ctl.ctl.settings["ts"])
        sub = control_ratio(scn, ts, "ts", TS_F32_TOL)
        thr = Thrusters(self.precision, self.thruster_tau)
        self.esc = EscBank(self.can, thr, 2.0)
        backend = SitlBackend(self, ts, int(ctl.ctl.settings["outer"]["np"]))
        backend.wall0 = time.monotonic()
        block = 0
        state = np.concatenate([scn.eta0, scn.nu0])
        # the logged reference only: the firmware flies what the ground stations give it
        traj = reference_trajectory(scn, self.precision)
        plant_options = plant_options_of_sitl()
        while not self.stop_requested:
            left = None if duration is None else duration - backend.t0
            if left is not None and left < ts - 1e-9:
                break
            n_samples = sample_count(self.BLOCK_S if left is None else min(left, self.BLOCK_S), ts)
            part = dataclasses.replace(scn, eta0=state[:5].copy(), nu0=state[5:].copy())
            spec = LoopSpec(scn=part, n_samples=n_samples, sub=sub, told=bool(scn.disturbance.told),
                            traj=traj, thrusters=thr, commands_tau=True, check_plant=True,
                            seed=scn.seed + block, plant_options=plant_options)
            out = simulate(spec, backend)
            done = out.steps_done
            if done > 0:
                state = np.concatenate([out.log["eta"][done], out.log["nu"][done]])
            backend.t0 += done * scn.dt
            if out.error is not None:
                if out.error.kind == "stopped":
                    break
                err = out.error
                raise err if isinstance(err, HilError) else HilError(str(err), err.kind, err.step)
            block += 1
        return self.steps

    def _watch(self) -> None:
        self._alive()
        self.mav.pump(0.0)

    def stop(self) -> None:
        self.stop_requested = True

    def close(self) -> int | None:
        rc = None
        for f in (self.can.close if self.can else None, self.hub.close if self.hub else None,
                  self.mav.close if self.mav else None, self.router.close if self.router else None):
            if f is not None:
                try:
                    f()
                except Exception:  # noqa: BLE001, S110 - closing what may be gone
                    pass
        if self.target is not None:
            rc = self.target.stop()
        return rc


def _origin(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LAT,LON,ALT in degrees and metres, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and math.isfinite(alt)):
        raise argparse.ArgumentTypeError(f"out of range: {text!r} (latitude -90..90, longitude -180..180)")
    return lat, lon, alt


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hil_sim sitl", description=__doc__.split("\n\n")[0])
    from . import targets

    p.add_argument("--target", choices=targets.names(sitl=True), default=targets.DEFAULT,
                   help=targets.help_text(targets.names(sitl=True)))
    p.add_argument("--scenario", default="paper-none", help="built-in scenario or .toml: plant, start pose, current")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.add_argument("--state", default=STATE_DEFAULT, help=f"state folder: storage of the firmware (default {STATE_DEFAULT})")
    p.add_argument("--mavlink-port", type=int, default=5760, help="TCP port of the ground stations (default 5760)")
    p.add_argument("--udp-out", default="127.0.0.1:14550",
                   help="also send MAVLink to this UDP HOST:PORT ('none': off; default 127.0.0.1:14550)")
    p.add_argument("--can-port", type=int, default=Sitl.CAN_PORT,
                   help=f"TCP port of the CAN bus (SLCAN; several nodes; default {Sitl.CAN_PORT}, 0: a free one)")
    p.add_argument("--precision", choices=("float", "double"), default="float",
                   help="firmware precision (the target's builds); the thruster chain follows it")
    p.add_argument("--thruster-tau", type=float, default=0.1, metavar="S",
                   help="first-order time constant of each thruster, s (default 0.1)")
    p.add_argument("--origin", type=_origin, help="LAT,LON,ALT of the origin of a new state folder")
    p.add_argument("--duration", type=float, help="stop after this many simulated seconds (default: Ctrl-C)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from auvmpc.scenarios import ScenarioError

    udp = None if args.udp_out in ("none", "") else args.udp_out
    if udp is not None and not _HOSTPORT.match(udp):
        print(f"hil_sim sitl: --udp-out {udp!r}: expected HOST:PORT with an IPv4 address, e.g. 127.0.0.1:14550",
              file=sys.stderr)
        return 2
    for opt in ("mavlink_port", "can_port"):
        v = getattr(args, opt)
        if not (0 <= v <= 65535):
            print(f"hil_sim sitl: --{opt.replace('_', '-')} {v}: expected 0..65535", file=sys.stderr)
            return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f"hil_sim sitl: --duration: expected a positive number of seconds, got {args.duration!r}",
              file=sys.stderr)
        return 2
    try:
        sitl = Sitl(args.scenario, args.target, args.speed, args.state, args.mavlink_port, udp, args.origin,
                    log=lambda s: print(s, flush=True), can_port=args.can_port, precision=args.precision,
                    thruster_tau=args.thruster_tau)
    except (ScenarioError, ValueError) as exc:
        print(f"hil_sim sitl: {exc}", file=sys.stderr)
        return 2

    def on_signal(signum, frame):
        sitl.stop()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    status = 0
    try:
        sitl.start()
        steps = sitl.run(args.duration)
        print(f"sitl: stopped after {steps * sitl.scn.dt:.1f} simulated seconds", flush=True)
    except HilError as exc:
        print(f"hil_sim sitl: {exc}", file=sys.stderr)
        status = 1
    finally:
        rc = sitl.close()
        for s, h in old.items():
            signal.signal(s, h)
    if status == 0 and rc not in (0, None):
        print(f"hil_sim sitl: firmware exited with status {rc}", file=sys.stderr)
        status = 1
    return status


if __name__ == "__main__":
    os.environ.setdefault("MAVLINK20", "1")
    sys.exit(main())
