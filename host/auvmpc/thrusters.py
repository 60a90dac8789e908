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

docs/thrusters.md has the layout, the curve and the quantization bound;
docs/hil.md the ESC model (rpm, current, voltage) built on :class:`EscModel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .native import AuvmpcError, load

NTHR = 8
NDOF = 5
CMD_MIN, CMD_MAX = -8192, 8191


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

    def __init__(self, precision: str = "float", time_constant: float = 0.1):
        if not (isinstance(time_constant, (int, float)) and math.isfinite(time_constant) and time_constant >= 0):
            raise ValueError(f"thruster time_constant: expected a number >= 0 s, got {time_constant!r}")
        self.precision = precision
        self.time_constant = float(time_constant)
        self.ffi, self.lib = load(precision)
        ffi, lib = self.ffi, self.lib
        self._alloc = ffi.new("auvmpc_alloc_t *")
        err = lib.auvmpc_alloc_init(self._alloc, ffi.NULL, ffi.NULL)
        if err != 0:
            raise AuvmpcError("auvmpc_alloc_init", int(err), ffi.string(lib.auvmpc_err_str(err)).decode())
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

    # ------------------------------------------------------------ firmware side

    def command(self, tau, enabled: bool = True) -> np.ndarray:
        """RawCommand counts of tau, as the firmware computes them (zeros when not enabled).

        Raises:
            ValueError: tau is not 5 finite numbers.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (NDOF,) or not np.isfinite(tau).all():
            raise ValueError(f"tau: expected {NDOF} finite numbers, got {tau!r}")
        if not enabled:
            self.last_info = None
            return np.zeros(NTHR, dtype=np.int16)
        self._tau_np[:] = tau
        err = self.lib.auvmpc_alloc_commands(self._alloc, self._tau, self._cmd, self._thr, self._info)
        if err != 0:
            raise AuvmpcError("auvmpc_alloc_commands", int(err), self.ffi.string(self.lib.auvmpc_err_str(err)).decode())
        info = self._info
        self.last_info = {
            "scale": float(info.scale),
            "saturated": bool(info.saturated),
            "tau_commanded": [float(info.tau_commanded[i]) for i in range(NDOF)],
        }
        return self._cmd_np.copy()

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
        """Rotors at rest."""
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
        c = c.astype(float)
        if self.time_constant > 0:
            a = math.exp(-dt / self.time_constant)
            self.state = c + (self.state - c) * a
        else:
            self.state = c.copy()
        self.thrust = self.thrust_of(self.state)
        return self.tau_of(self.thrust)

    def quantization_step(self) -> float:
        """Thrust of one count at full command (the largest step of the quantized curve), N."""
        span = self.cmd_max - self.deadband
        return 2.0 * max(self.thrust_fwd_max, self.thrust_rev_max) / span
