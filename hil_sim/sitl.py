"""Real-time SITL: the firmware and the plant run on the wall clock (or X times
it) until Ctrl-C, with ground stations connected as to a vehicle.

    python -m hil_sim sitl [--target posix|qemu] [--scenario NAME|FILE] [--speed X]
                           [--state DIR] [--mavlink-port 5760] [--udp-out 127.0.0.1:14550]
                           [--origin LAT,LON,ALT] [--duration S]

What runs (docs/sitl.md):

* the firmware, with its storage in the state folder (parameters, signing key,
  origin and mission survive a restart);
* the plant of the scenario (its vehicle model, start pose and water current;
  the current is told to the firmware when the scenario says so), stepped at
  the scenario's plant.dt, one ODOMETRY per step, paced so that simulated
  time runs ``speed`` times the wall clock;
* the eight ESCs on the DroneCAN link (esc.Status, NodeStatus);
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
import ctypes
import math
import os
import re
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .errors import HilError

DEFAULT_ORIGIN = (46.4530, 6.5880, 372.0)  # Lake Geneva off Lausanne, surface 372 m AMSL
STATE_DEFAULT = "out/sitl"
_HOSTPORT = re.compile(r"^([0-9.]+):([1-9][0-9]{0,4})$")


def _pdeathsig() -> None:
    """In the child: SIGTERM when the parent dies (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)
    except OSError:
        pass


def start_posix_sitl(state: Path, mavlink_port: int, udp_out: str | None):
    """The POSIX firmware on mavlink_port (several clients) with storage in state."""
    from .firmware import Target, _ports_line, find_posix_firmware

    fw = find_posix_firmware()
    cmd = [str(fw), "--mavlink-port", str(mavlink_port), "--can-port", "0", "--storage", str(state / "fw.storage")]
    if udp_out:
        cmd += ["--udp-out", udp_out]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_pdeathsig)  # noqa: PLW1509 - no threads yet
    mav, can = _ports_line(proc, f"firmware {fw}", None)
    return Target(proc, mav, can, "posix")


def start_qemu_sitl(state: Path):
    """The Cortex-M4F image under QEMU (firmware/ports/mps2-an386/tools/qemu_run.py),
    its storage image in state, UART0/UART1 on free ports; the console is drained."""
    import threading

    from .firmware import QEMU_ELF, REPO, Target, _ports_line

    r = subprocess.run(["make", "-s", "firmware"], check=False, cwd=REPO, capture_output=True, text=True)
    if r.returncode != 0 or not QEMU_ELF.is_file():
        raise HilError(f"`make firmware` failed:\n{r.stdout}{r.stderr}", "setup")
    runner = REPO / "firmware" / "ports" / "mps2-an386" / "tools" / "qemu_run.py"
    proc = subprocess.Popen(
        [sys.executable, str(runner), "--elf", str(QEMU_ELF), "--mavlink-port", "0", "--can-port", "0",
         "--storage", str(state / "board.storage")],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_pdeathsig)  # noqa: PLW1509
    mav, can = _ports_line(proc, "qemu target", None)

    def drain() -> None:
        try:
            for _ in proc.stdout:  # type: ignore[union-attr]
                pass
        except (OSError, ValueError):
            pass

    threading.Thread(target=drain, daemon=True).start()
    return Target(proc, mav, can, "qemu")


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


class Sitl:
    """One SITL session (see the module's docstring)."""

    def __init__(self, scenario: str = "paper-none", target: str = "posix", speed: float = 1.0,
                 state: str | Path = STATE_DEFAULT, mavlink_port: int = 5760,
                 udp_out: str | None = "127.0.0.1:14550", origin: tuple[float, float, float] | None = None,
                 log=print):
        from auvmpc import scenarios

        if target not in ("posix", "qemu"):
            raise ValueError(f"--target: expected posix or qemu, got {target!r}")
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"--speed: expected a positive number, got {speed!r}")
        self.scn = scenarios.load(scenario)
        self.target_name = target
        self.speed = float(speed)
        self.state = Path(state)
        self.mavlink_port = mavlink_port
        self.udp_out = udp_out
        self.origin = origin or DEFAULT_ORIGIN
        self.log = log
        self.stop_requested = False
        self.steps = 0
        self.target: Any = None
        self.mav: Any = None
        self.can: Any = None
        self.router: Router | None = None

    # ------------------------------------------------------------------ set-up

    def start(self) -> None:
        from .canbus import CanEndpoint
        from .mav import MavEndpoint, dialect

        self.state.mkdir(parents=True, exist_ok=True)
        fresh = not (self.state / "fw.storage").exists() and not (self.state / "board.storage").exists()
        if self.target_name == "posix":
            self.target = start_posix_sitl(self.state, self.mavlink_port, self.udp_out)
            gcs_desc = f"tcp:127.0.0.1:{self.target.mavlink_port} (several clients, served by the firmware)"
        else:
            self.target = start_qemu_sitl(self.state)
            self.router = Router(self.mavlink_port, self.udp_out, dialect)
            gcs_desc = f"tcp:127.0.0.1:{self.router.port} (several clients, forwarded to UART0)"
        try:
            self.mav = MavEndpoint(self.target.mavlink_port)
            if self.router is not None:
                self.mav.gcs = self.router
            self.can = CanEndpoint(self.target.can_port)
        except BaseException:
            self.target.stop()
            raise
        self.log(f"sitl: {self.target_name} firmware up; ground stations on {gcs_desc}"
                 + (f", udp-out {self.udp_out}" if self.udp_out else "")
                 + f"; scenario {self.scn.name}, speed x{self.speed:g}, state {self.state}")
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
        """Run until stop() (Ctrl-C), the firmware dies, or duration simulated seconds."""
        from auvmpc.plant import Plant
        from auvmpc.thrusters import NTHR, Thrusters

        from .esc import EscBank
        from .fwview import quaternion as _quaternion

        scn = self.scn
        told = bool(scn.disturbance.told)
        block = int(round(3600.0 / scn.dt))  # an hour of current, repeated
        current = scn.disturbance.realize(block + 1, scn.dt, scn.seed)
        plant = Plant(params=scn.plant, dt=scn.dt, state=np.concatenate([scn.eta0, scn.nu0]), surface=True)
        thr = Thrusters("float", 0.1)
        esc = EscBank(self.can, thr, 2.0)
        mav = self.mav
        nan21 = [math.nan] + [0.0] * 20
        sub = max(1, int(round(0.5 / scn.dt)))
        wall0 = time.monotonic()
        cmd = np.zeros(NTHR, dtype=np.int16)
        i = 0
        n_texts = 0
        while not self.stop_requested:
            t = i * scn.dt
            if duration is not None and t >= duration:
                break
            ahead = wall0 + t / self.speed - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)  # pacing the simulation on the wall clock
            t_us = round(t * 1e6)
            cur = current.at_step(i % block)
            if told and i % sub == 0:
                mav.send(mav.mav.auvmpc_water_current_encode(t_us, float(cur[0]), float(cur[1]), float(cur[2]),
                                                             math.nan, 100))
            eta, nu = plant.eta, plant.nu
            mav.send(mav.mav.odometry_encode(t_us, 1, 12, float(eta[0]), float(eta[1]), float(eta[2]),
                                             _quaternion(float(eta[3]), float(eta[4])), float(nu[0]),
                                             float(nu[1]), float(nu[2]), 0.0, float(nu[3]), float(nu[4]),
                                             nan21, nan21, 0, 0, 100))
            esc.poll(t)
            cmd = np.array(self.can.wait_raw_command(2.0, i, self._watch), dtype=np.int16)
            self.mav.pump(0.0)
            for text in self.mav.statustext[n_texts:]:
                self.log(f"sitl: firmware: {text}")
            n_texts = len(self.mav.statustext)
            if n_texts > 1000:
                del self.mav.statustext[:500]
                n_texts = len(self.mav.statustext)
            tau = thr.step(cmd, scn.dt)
            plant.step(tau, cur)
            if not np.isfinite(plant.state).all():
                raise HilError(f"plant state not finite after step {i}", "bad_input", i)
            i += 1
            self.steps = i
        return i

    def _watch(self) -> None:
        self._alive()
        self.mav.pump(0.0)

    def stop(self) -> None:
        self.stop_requested = True

    def close(self) -> int | None:
        rc = None
        for f in (self.can.close if self.can else None, self.mav.close if self.mav else None,
                  self.router.close if self.router else None):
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
    p.add_argument("--target", choices=("posix", "qemu"), default="posix")
    p.add_argument("--scenario", default="paper-none", help="built-in scenario or .toml: plant, start pose, current")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.add_argument("--state", default=STATE_DEFAULT, help=f"state folder: storage of the firmware (default {STATE_DEFAULT})")
    p.add_argument("--mavlink-port", type=int, default=5760, help="TCP port of the ground stations (default 5760)")
    p.add_argument("--udp-out", default="127.0.0.1:14550",
                   help="also send MAVLink to this UDP HOST:PORT ('none': off; default 127.0.0.1:14550)")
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
    if not (0 <= args.mavlink_port <= 65535):
        print(f"hil_sim sitl: --mavlink-port {args.mavlink_port}: expected 0..65535", file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f"hil_sim sitl: --duration: expected a positive number of seconds, got {args.duration!r}",
              file=sys.stderr)
        return 2
    try:
        sitl = Sitl(args.scenario, args.target, args.speed, args.state, args.mavlink_port, udp, args.origin,
                    log=lambda s: print(s, flush=True))
    except (ScenarioError, ValueError) as exc:
        print(f"hil_sim sitl: {exc}", file=sys.stderr)
        return 2

    def on_signal(signum, frame):  # noqa: ARG001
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
