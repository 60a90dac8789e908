"""Thrusters between controller and plant: the firmware's allocation, curve and
quantization (the C core library through cffi), then first-order thruster
dynamics and the geometry back to tau.

Both sides of the thruster link use this module:

* the *firmware side* (what ``firmware/app/can_link.c`` does after every
  ODOMETRY): tau -> ``auvmpc_alloc_commands`` (pseudo-inverse allocation,
  direction-keeping saturation, inverse curve, rounding to int14 RawCommand
  counts). :meth:`Thrusters.command`;
* the *vehicle side* (what hil_sim's ESCs and propellers do): each thruster's
  rotor follows its command with a first-order lag of time constant
  ``time_constant``, thrust = curve(rotor command) (``auvmpc_thruster_thrust``),
  tau = B f (``auvmpc_alloc_tau``). :meth:`Thrusters.step`.

The rotor state is the command the rotor is currently turning at, in counts
(rpm is proportional to it): over a plant step of length dt with the command
c held, the lag is integrated exactly, s <- c + (s - c) exp(-dt / T). The
thrust of the step is that of the rotor state at the end of the step (a
one-step delay of the plant, the same in SIL and HIL). T = 0 gives the
quantized command without lag.

The layout and the curve are a vehicle preset's (``vehicle=``, auvmpc.vehicles: the C table).

Thruster faults (``faults=``, :class:`Fault`; docs/thrusters.md, "Failed thrusters") act on the
vehicle side from their time on: a dead rotor stops whatever its command, a stuck one turns at
its stuck command, a weak one makes ``value`` times its thrust. The firmware side then sees them
as the firmware does: the rotors' esc.Status reports (rpm, current, error count; :class:`EscModel`,
every 1/esc_hz s) go through the firmware's detector (``firmware/app/thruster_health.c``, bound in
``_auvmpc_app``), and on a change the allocation is recomputed over the remaining thrusters
(``auvmpc_alloc_set_health``) and ``on_limits(tau_min, tau_max)`` is told what they can produce
(``auvmpc_alloc_tau_limits``). A set that cannot produce all five components ends in the safe
state: every command zero (``safe_state`` True).

docs/thrusters.md has the layout, the curve and the quantization bound;
docs/hil.md the ESC model (rpm, current, voltage) built on :class:`EscModel`.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import vehicles
from .native import AuvmpcError, load

NTHR = 8
NDOF = 5
CMD_MIN, CMD_MAX = -8192, 8191
FAULT_KINDS = ("dead", "stuck", "weak")
#: esc.Status reports per second in SIL (hil_sim's ESCs' default).
ESC_HZ = 5.0


@dataclass(frozen=True)
class Fault:
    """A thruster fault: thruster (1-based), time (s), kind and value (stuck: the command in
    -1..1; weak: the thrust gain in 0..1; dead: unused)."""

    thruster: int
    at: float
    kind: str
    value: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.thruster, int) or isinstance(self.thruster, bool) or not 1 <= self.thruster <= NTHR:
            raise ValueError(f"thruster = {self.thruster!r}: expected an integer 1..{NTHR}")
        if not (isinstance(self.at, (int, float)) and math.isfinite(self.at) and self.at >= 0):
            raise ValueError(f"at = {self.at!r}: expected a time >= 0 s")
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"kind = {self.kind!r}: expected one of {', '.join(FAULT_KINDS)}")
        v = self.value
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"value = {v!r}: expected a finite number")
        if self.kind == "stuck" and not -1.0 <= v <= 1.0:
            raise ValueError(f"value = {v!r}: expected the stuck command in -1..1")
        if self.kind == "weak" and not 0.0 <= v <= 1.0:
            raise ValueError(f"value = {v!r}: expected the thrust gain in 0..1")


def _app_module() -> Any:
    """The application's binding (float): the firmware's thruster-health detector."""
    try:
        return importlib.import_module("auvmpc.native._auvmpc_app")
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise ImportError(f"the application module is missing; run `make native` ({exc})") from exc


@dataclass(frozen=True)
class EscModel:
    """What an ESC reports for a rotor state (hil_sim's esc.Status).

    rpm is proportional to the rotor command (``rpm_max`` at full command);
    electrical power follows the momentum-theory law P ~ |T|^1.5, so the
    current is ``current_max`` (|T| / T_max)^1.5 on top of ``current_idle``;
    the bus voltage sags through ``bus_resistance`` with the total current.
    """

    rpm_max: float = 3500.0
    current_max: float = 20.0
    current_idle: float = 0.1
    bus_voltage: float = 16.0
    bus_resistance: float = 0.01
    temperature: float = 300.0

    def report(self, state: np.ndarray, thrust: np.ndarray, cmd_max: float, t_fwd: float, t_rev: float):
        """rpm (int), current (A) per ESC and the bus voltage (V)."""
        rpm = np.rint(self.rpm_max * np.asarray(state) / cmd_max).astype(int)
        tmax = np.where(thrust >= 0, t_fwd, t_rev)
        current = self.current_idle + self.current_max * np.abs(thrust / tmax) ** 1.5
        volts = self.bus_voltage - self.bus_resistance * float(current.sum())
        return rpm, current, volts


class Thrusters:
    """The eight-thruster chain of the vehicle, in the firmware's precision.

    Args:
        precision: ``"float"`` (the firmware's, default) or ``"double"``.
        time_constant: first-order lag of each rotor, s (>= 0).
    """

    def __init__(self, precision: str = "float", time_constant: float = 0.1, vehicle: str = vehicles.DEFAULT,
                 faults: Sequence[Fault] = (), detect: bool | None = None, esc_hz: float = ESC_HZ,
                 esc: EscModel | None = None, roll_row: bool | None = None,
                 roll_gains: Sequence[float] | None = None):
        if not (isinstance(time_constant, (int, float)) and math.isfinite(time_constant) and time_constant >= 0):
            raise ValueError(f"thruster time_constant: expected a number >= 0 s, got {time_constant!r}")
        self.precision = precision
        self.time_constant = float(time_constant)
        self.vehicle = vehicle
        self.ffi, self.lib = load(precision)
        ffi, lib = self.ffi, self.lib
        self._alloc = ffi.new("auvmpc_alloc_t *")
        row = vehicles.preset_cdata(lib, vehicle)
        err = lib.auvmpc_alloc_init(self._alloc, row.thr, ffi.addressof(row.curve))
        if err != 0:
            raise AuvmpcError("auvmpc_alloc_init", int(err), ffi.string(lib.auvmpc_err_str(err)).decode())
        # the allocation's roll row (firmware/app/roll_alloc.c): a preset whose roll is free
        self._roll = ffi.new("auvmpc_roll_alloc_t *")
        lib.auvmpc_roll_alloc_init(self._roll)
        if roll_gains is not None:
            kp, kd, kmax = (float(x) for x in roll_gains)
            if lib.auvmpc_roll_alloc_set_gains(self._roll, kp, kd, kmax) != 0:
                raise ValueError(f"roll gains {tuple(roll_gains)!r}: expected kp, kd, k_max finite and >= 0")
        self.roll_row = bool(vehicles.preset(vehicle).six_dof if roll_row is None else roll_row)
        lib.auvmpc_roll_alloc_update(self._roll, self._alloc, self.roll_row)
        # numpy arrays shared with C (no per-element copies through cdata)
        self._np_real = np.float32 if ffi.sizeof("auvmpc_real_t") == 4 else np.float64
        self._tau_np = np.zeros(NDOF, dtype=self._np_real)
        self._thr_np = np.zeros(NTHR, dtype=self._np_real)
        self._cmd_np = np.zeros(NTHR, dtype=np.int16)
        self._tau = ffi.cast("auvmpc_real_t *", ffi.from_buffer(self._tau_np))
        self._thr = ffi.cast("auvmpc_real_t *", ffi.from_buffer(self._thr_np))
        self._cmd = ffi.cast("int16_t *", ffi.from_buffer(self._cmd_np))
        self._info = ffi.new("auvmpc_alloc_info_t *")
        self._one = ffi.new("auvmpc_real_t *")
        self._curve = ffi.addressof(self._alloc[0], "curve")
        curve = self._alloc.curve
        self.cmd_max = int(curve.cmd_max)
        self.deadband = int(curve.deadband)
        self.thrust_fwd_max = float(curve.thrust_fwd_max)
        self.thrust_rev_max = float(curve.thrust_rev_max)
        self.B = np.array([self._alloc.b[i] for i in range(NDOF * NTHR)], dtype=float).reshape(NDOF, NTHR)
        self.state = np.zeros(NTHR)
        self.thrust = np.zeros(NTHR)
        self.last_info: dict | None = None
        # faults (vehicle side) and the firmware's detector (firmware side)
        self.faults = sorted((f if isinstance(f, Fault) else Fault(**f) for f in faults), key=lambda f: f.at)
        self.esc = esc or EscModel()
        self.t = 0.0
        self.esc_period = 1.0 / esc_hz if esc_hz > 0 else math.inf
        self._next_status = 0.0
        self._errors = np.zeros(NTHR, dtype=np.int64)
        self.on_limits: Callable[[np.ndarray, np.ndarray], None] | None = None
        self.safe_state = False
        self.events: list[dict[str, Any]] = []  # changes of health: time, thruster (1-based), state, gain
        self.health: Any = None
        self._override: np.ndarray | None = None
        self._last_tau: np.ndarray | None = None
        self._refresh = False
        if detect if detect is not None else bool(self.faults):
            app = _app_module()
            self._app_ffi, self._app_lib = app.ffi, app.lib
            cfg = app.ffi.new("auvmpc_thr_health_cfg_t *")
            app.lib.auvmpc_thr_health_cfg_default(cfg)
            cfg.rpm_max, cfg.current_max, cfg.current_idle = self.esc.rpm_max, self.esc.current_max, self.esc.current_idle
            cfg.cmd_max, cfg.deadband = self.cmd_max, self.deadband
            self.health = app.ffi.new("auvmpc_thr_health_t *")
            app.lib.auvmpc_thr_health_init(self.health, cfg)
            self._health_version = 0
            self._cmd16 = app.ffi.new("int16_t[8]")

    # ------------------------------------------------------------ firmware side

    def command(self, tau, enabled: bool = True, roll: Sequence[float] | None = None) -> np.ndarray:
        """RawCommand counts of tau, as the firmware computes them (zeros when not enabled).

        roll: the measured (roll, roll rate) of this control step: the roll row's demand is latched
        from it (the firmware's ODOMETRY at the step); None keeps the last one.

        Raises:
            ValueError: tau is not 5 finite numbers.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (NDOF,) or not np.isfinite(tau).all():
            raise ValueError(f"tau: expected {NDOF} finite numbers, got {tau!r}")
        self._override = None
        self._last_tau = tau if enabled else None
        if roll is not None:
            self.lib.auvmpc_roll_alloc_demand(self._roll, float(roll[0]), float(roll[1]))
        if self.health is not None:
            self._health_update()
        if not enabled or self.safe_state:
            self.last_info = None
            self._told_commands(np.zeros(NTHR, dtype=np.int16))
            return np.zeros(NTHR, dtype=np.int16)
        self._tau_np[:] = tau
        err = self.lib.auvmpc_roll_alloc_commands(self._roll, self._alloc, self._tau, self._cmd, self._thr, self._info)
        if err != 0:
            raise AuvmpcError("auvmpc_roll_alloc_commands", int(err), self.ffi.string(self.lib.auvmpc_err_str(err)).decode())
        info = self._info
        self.last_info = {
            "scale": float(info.scale),
            "saturated": bool(info.saturated),
            "tau_commanded": [float(info.tau_commanded[i]) for i in range(NDOF)],
        }
        self._told_commands(self._cmd_np)
        return self._cmd_np.copy()

    def _told_commands(self, cmd: np.ndarray) -> None:
        if self.health is not None:
            for i in range(NTHR):
                self._cmd16[i] = int(cmd[i])
            self._app_lib.auvmpc_thr_health_command(self.health, self._cmd16, self._now_us())

    def _now_us(self) -> int:
        return round(self.t * 1e6)

    def _health_update(self) -> None:
        """The firmware's step: a silent ESC, then a change of health into the allocation."""
        h, lib = self.health, self._app_lib
        lib.auvmpc_thr_health_poll(h, self._now_us())
        if int(h.version) == self._health_version:
            return
        self._health_version = int(h.version)
        self._refresh = True
        gain = np.array([float(h.gain[i]) for i in range(NTHR)])
        fixed = np.zeros(NTHR)
        for i in range(NTHR):
            if int(h.state[i]) == int(lib.AUVMPC_THR_STUCK):
                fixed[i] = self.thrust_of_one(float(h.stuck_cmd[i]))
        self.set_health(gain, fixed)
        names = {int(getattr(lib, n)): n[len("AUVMPC_THR_"):].lower()
                 for n in ("AUVMPC_THR_OK", "AUVMPC_THR_DEAD", "AUVMPC_THR_STUCK", "AUVMPC_THR_WEAK",
                           "AUVMPC_THR_SILENT", "AUVMPC_THR_OPERATOR")}
        for i in range(NTHR):
            st = names[int(h.state[i])]
            last = next((e["state"] for e in reversed(self.events) if e["thruster"] == i + 1), "ok")
            if st != last:
                self.events.append({"t": self.t, "thruster": i + 1, "state": st, "gain": float(h.gain[i])})

    def set_health(self, gain, fixed=None) -> bool:
        """Reallocate over the thrusters with these gains and stuck thrusts (auvmpc_alloc_set_health);
        tells on_limits what the set produces. False (and the safe state) when it cannot produce all
        five components."""
        ffi = self.ffi
        g = ffi.new("auvmpc_real_t[8]", [float(x) for x in gain])
        f = ffi.new("auvmpc_real_t[8]", [float(x) for x in (np.zeros(NTHR) if fixed is None else fixed)])
        err = self.lib.auvmpc_alloc_set_health(self._alloc, g, f)
        if err != 0:
            self.safe_state = True
            return False
        self.lib.auvmpc_roll_alloc_update(self._roll, self._alloc, self.roll_row)
        lo, hi = self.tau_limits()
        if self.on_limits is not None:
            self.on_limits(lo, hi)
        return True

    def tau_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """What the thrusters (with their health) produce along each component alone: auvmpc_alloc_tau_limits,
        or with the roll row auvmpc_roll_alloc_tau_limits (roll held at K = 0, the stuck rotors cancelled)."""
        lo = self.ffi.new("auvmpc_real_t[5]")
        hi = self.ffi.new("auvmpc_real_t[5]")
        self.lib.auvmpc_roll_alloc_tau_limits(self._roll, self._alloc, lo, hi)  # the core's without the roll row
        return np.array(list(lo), dtype=float), np.array(list(hi), dtype=float)

    @property
    def roll_state(self) -> dict[str, Any]:
        """The roll row: enabled, authority, gains, the latched demand K and the roll moment of the last
        commands (N m), each thruster's roll moment per newton and the null-space direction v."""
        r = self._roll
        return {"enabled": bool(r.enabled), "authority": bool(r.authority), "kp": float(r.kp), "kd": float(r.kd),
                "k_max": float(r.k_max), "k_demand": float(r.k_demand), "k_commanded": float(r.k_commanded),
                "k_row": np.array(list(r.k_row), dtype=float), "v": np.array(list(r.v), dtype=float)}

    @property
    def error_counts(self) -> np.ndarray:
        """Each ESC's error count (esc.Status error_count): a dead rotor's grows every plant step."""
        return self._errors.copy()

    @property
    def pinv(self) -> np.ndarray:
        """The allocation's B_g+ (8 x 5) in force."""
        return np.array([self._alloc.b_pinv[i] for i in range(NTHR * NDOF)], dtype=float).reshape(NTHR, NDOF)

    def thrust_of_one(self, cmd: float) -> float:
        """Thrust (N) of one real-valued command through the curve."""
        if self.lib.auvmpc_thruster_thrust(self._curve, float(cmd), self._one) != 0:
            raise ValueError(f"command {cmd!r} is not finite")
        return float(self._one[0])

    # ------------------------------------------------------------- vehicle side

    def thrust_of(self, cmd) -> np.ndarray:
        """Thrust (N) of each (real-valued) command through the curve; clamps beyond +-cmd_max."""
        out = np.empty(NTHR)
        fn, curve, one = self.lib.auvmpc_thruster_thrust, self._curve, self._one
        for i, c in enumerate(np.asarray(cmd, dtype=float).tolist()):
            if fn(curve, c, one) != 0:
                raise ValueError(f"thruster {i}: command {c!r} is not finite")
            out[i] = one[0]
        return out

    def tau_of(self, thrust) -> np.ndarray:
        """Forces and moments of eight thrusts: tau = B f (auvmpc_alloc_tau)."""
        self._thr_np[:] = thrust
        err = self.lib.auvmpc_alloc_tau(self._alloc, self._thr, self._tau)
        if err != 0:
            raise ValueError(f"thrusts {list(thrust)!r}: not finite")
        return self._tau_np.astype(float)

    def reset(self) -> None:
        """Rotors at rest (the faults' clock and the health stay)."""
        self.state[:] = 0.0
        self.thrust[:] = 0.0

    def step(self, cmd, dt: float) -> np.ndarray:
        """Advance the rotors by dt under command cmd (held); returns the tau they make.

        Raises:
            ValueError: cmd is not eight integers in the RawCommand range, or dt <= 0.
        """
        c = np.asarray(cmd)
        if c.shape != (NTHR,) or not np.all(np.isfinite(c)) or np.any(c < CMD_MIN) or np.any(c > CMD_MAX):
            raise ValueError(f"thruster commands: expected {NTHR} values in [{CMD_MIN}, {CMD_MAX}], got {cmd!r}")
        if not (dt > 0):
            raise ValueError(f"dt: expected > 0, got {dt!r}")
        if self._override is not None:
            c = self._override  # re-allocated after a change of health (see _report)
        c = c.astype(float)
        gain = None
        if self.faults:
            c, gain = self._faulted(c)
        if self.time_constant > 0:
            a = math.exp(-dt / self.time_constant)
            self.state = c + (self.state - c) * a
        else:
            self.state = c.copy()
        self.thrust = self.thrust_of(self.state)
        if gain is not None:
            self.thrust = self.thrust * gain
        self.t += dt
        if self.health is not None and self.t + 1e-9 >= self._next_status:
            self._next_status += self.esc_period
            self._report()
        return self.tau_of(self.thrust)

    def _faulted(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The rotors' commands and thrust gains with the faults that have happened by now."""
        gain = None
        for f in self.faults:
            if f.at > self.t + 1e-9:
                break
            i = f.thruster - 1
            if f.kind == "dead":
                c[i] = 0.0
                self._errors[i] += 1  # a stalled motor: the ESC counts errors
            elif f.kind == "stuck":
                c[i] = float(np.clip(round(f.value * self.cmd_max), CMD_MIN, CMD_MAX))
            else:
                gain = np.ones(NTHR) if gain is None else gain
                gain[i] = f.value
        return c, gain

    def _report(self) -> None:
        """Every ESC's esc.Status into the firmware's detector."""
        rpm, current, _ = self.esc.report(self.state, self.thrust, self.cmd_max, self.thrust_fwd_max,
                                          self.thrust_rev_max)
        now = self._now_us()
        for i in range(NTHR):
            self._app_lib.auvmpc_thr_health_status(self.health, i, int(self._errors[i]), int(rpm[i]),
                                                   float(current[i]), now)
        # a change reaches the allocation and the controller's bounds now, and the held tau is allocated
        # afresh for the rotors: the firmware sends a RawCommand of the held tau at every ODOMETRY
        self._refresh = False
        self._health_update()
        if self._refresh and self._last_tau is not None:
            if self.safe_state:
                self._override = np.zeros(NTHR, dtype=np.int16)
            else:
                self._tau_np[:] = self._last_tau
                self.lib.auvmpc_roll_alloc_commands(self._roll, self._alloc, self._tau, self._cmd, self._thr,
                                                    self._info)
                self._override = self._cmd_np.copy()

    def quantization_step(self) -> float:
        """Thrust of one count at full command (the largest step of the quantized curve), N."""
        span = self.cmd_max - self.deadband
        return 2.0 * max(self.thrust_fwd_max, self.thrust_rev_max) / span


def roll_row_of(scn: Any) -> bool | None:
    """Whether a scenario's thruster chain has the allocation's roll row: with its plant's roll
    (``plant.dof``; None: the preset's six_dof)."""
    dof = getattr(scn, "plant_dof", None)
    return None if dof is None else dof == 6


def input_bounds_follow(ctl: Any) -> Callable[[np.ndarray, np.ndarray], None]:
    """An ``on_limits`` for a controller of auvmpc.controllers: the MPC's inner input bounds
    (``inner.u_min``/``u_max``, through ``auvmpc_controller_set_settings``) or the TSMC's
    ``tau_max`` shrink to what the remaining thrusters produce (never beyond the healthy ones)."""
    native = getattr(ctl, "ctl", None)
    if native is not None:
        ffi, lib = native.ffi, native.lib
        lo0 = np.array(list(native.cdata.settings.inner.u_min), dtype=float)
        hi0 = np.array(list(native.cdata.settings.inner.u_max), dtype=float)

        def follow_native(lo: np.ndarray, hi: np.ndarray) -> None:
            s = ffi.new("auvmpc_settings_t *")
            s[0] = native.cdata.settings
            new_lo, new_hi = np.maximum(lo0, lo), np.minimum(hi0, hi)
            for j in range(NDOF):
                s.inner.u_min[j] = float(new_lo[j])
                s.inner.u_max[j] = float(new_hi[j])
            err = lib.auvmpc_controller_set_settings(native.cdata, s)
            if err != 0:
                raise AuvmpcError("auvmpc_controller_set_settings", int(err), ffi.string(lib.auvmpc_err_str(err)).decode())
            ctl.tau_max = np.minimum(np.asarray(ctl.tau_max, dtype=float), np.maximum(-new_lo, new_hi))

        return follow_native
    hi1 = np.array(ctl.tau_max, dtype=float)

    def follow_tsmc(lo: np.ndarray, hi: np.ndarray) -> None:
        ctl.tau_max = np.minimum(hi1, np.minimum(-lo, hi))

    return follow_tsmc
