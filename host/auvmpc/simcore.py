"""The one simulation loop of SIL and HIL: a plant, its disturbances and navigation, and a controller back end.

The loop (:func:`simulate`) owns the plant (RK4 at ``dt``), the current drawn
up front from the seed, the navigation model of the scenario's
``[navigation]`` table, the reference as the controller is told the pose, the
thruster chain and the run log (:class:`RunLog`). The controller is a back end
(:class:`ControllerBackend`):

* in process (:class:`InProcessBackend`): the C library through cffi (dlmpc,
  mpc) or the Python baseline (tsmc), stepped at every control step
  (auvmpc.sil);
* a firmware over MAVLink and DroneCAN (hil_sim.runner): it is given every
  plant step's navigation (ODOMETRY, on the plant steps it is sent) and
  answers thruster commands.

Per plant step i (t = i dt): the true state; the navigation source's view of
it; on a control step (every ``sub`` plant steps) the pose as the controller
decodes it moves the reference on, the back end steps (a new tau or thruster
command, or None to hold the last one), the sample is logged; the actuators
(tau straight, or the thruster commands through the rotors) drive the plant
one dt.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .plant import NDOF, Plant, Plant6, make_plant
from .scenarios import Scenario, ScenarioError
from .trajectories import Trajectory

#: (done, total) after each control step: a progress bar.
Progress = Callable[[int, int], None]
#: eta, nu, current, roll -> eta, nu, current as the controller decodes them (roll: the (roll, roll rate)
#: of a 6-DOF plant or None; a firmware's ODOMETRY carries it in its quaternion).
Decode = Callable[[Any, Any, Any, Any], tuple[np.ndarray, np.ndarray, Any]]
#: eta, (roll, roll rate) -> the (roll, roll rate) the thruster chain's roll row latches.
RollView = Callable[[Any, Any], tuple[float, float]]


class RunStopped(RuntimeError):
    """A back end cannot go on (a dead firmware, a timeout, a non-finite plant): the loop keeps the
    partial log. kind: a short machine-readable cause; step: the plant step (None before the loop)."""

    def __init__(self, message: str, kind: str, step: int | None = None):
        super().__init__(message)
        self.kind = kind
        self.step = step


@dataclass
class Measurement:
    """What the vehicle measures at plant step i: the navigation source's eta and nu, the current
    when the controller is told it (control steps only), and on a control step (control True)
    ``seen``: eta, nu and current as the controller decodes them."""

    i: int
    t: float
    eta: np.ndarray
    nu: np.ndarray
    current: np.ndarray | None
    control: bool
    seen: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
    roll: tuple[float, float] | None = None  # (roll, roll rate) of a 6-DOF plant
    roll_seen: tuple[float, float] | None = None  # the roll as the back end's roll row latches it (control)


@dataclass
class Command:
    """A back end's answer: the controller's tau (None when only thruster counts are known), the
    thruster commands (None: the loop quantizes tau when it has thrusters), and per-step reports."""

    tau: np.ndarray | None = None
    cmd: np.ndarray | None = None
    nu_cmd: np.ndarray | None = None
    current: np.ndarray | None = None
    outer: Any = None
    inner: Any = None


class ControllerBackend(Protocol):
    """What the loop closes around the plant: an in-process controller or a firmware."""

    name: str
    ts: float  # control period, s
    n_ref: int  # reference rows the controller takes (the loop moves a path on by as many)

    def decode(self, eta: Any, nu: Any, current: Any, roll: Any) -> tuple[np.ndarray, np.ndarray, Any]:
        """eta, nu and current as the controller sees them (identity in process); roll: (roll, roll rate)
        of a 6-DOF plant, None on a 5-DOF one."""
        ...

    def reset(self) -> None:
        """Before the first step: forget the past (in process), set up and start (a firmware)."""
        ...

    def step(self, m: Measurement, traj: Trajectory) -> Command | None:
        """Called at every plant step; a new command, or None to hold the last one."""
        ...

    def stats(self) -> dict[str, list]:
        """Per-step QP reports by loop ("outer", "inner"): what was seen of them (possibly none)."""
        ...

    def explain(self, exc: RunStopped) -> RunStopped:
        """The stop as the back end understands it (e.g. "firmware exited" rather than a timeout)."""
        ...

    def close(self, steps: int) -> None:
        """After the loop, also after a stop (steps: the plant steps done): release what reset took."""
        ...


def identity(eta: Any, nu: Any, current: Any, roll: Any = None) -> tuple[np.ndarray, np.ndarray, Any]:
    """The controller sees eta, nu and the current as they are."""
    return eta, nu, current


class InProcessBackend:
    """A controller of auvmpc.controllers in process: one step per control step.

    decode: what the controller is given instead of the measurement (hil_sim's reference: the
    firmware's decode of ODOMETRY); None: the measurement itself. roll_view: the roll the thruster
    chain's roll row latches instead of the plant's (hil_sim's reference: the firmware's, from the
    float32 ODOMETRY); None: the plant's."""

    def __init__(self, ctl: Any, name: str, decode: Decode | None = None, roll_view: RollView | None = None):
        self.ctl = ctl
        self.name = name
        self.ts = float(ctl.ts)
        self.n_ref = int(getattr(ctl, "np", 1))
        self.decode: Decode = decode or identity
        self.roll_view = roll_view
        self._infos: dict[str, list] = {"outer": [], "inner": []}

    def reset(self) -> None:
        self.ctl.reset()

    def step(self, m: Measurement, traj: Trajectory) -> Command | None:
        if not m.control or m.seen is None:
            return None
        eta, nu, cur = m.seen
        out = self.ctl.step(m.t, eta, nu, traj, cur)
        tau = np.asarray(out.tau, dtype=float)
        if not np.isfinite(tau).all():
            raise RuntimeError(f"{self.name}: non-finite tau at t = {m.t} s")
        for loop in ("outer", "inner"):
            info = getattr(out, loop)
            if info is not None:
                self._infos[loop].append(info)
        return Command(tau=tau, nu_cmd=out.nu_cmd, current=out.current, outer=out.outer, inner=out.inner)

    def stats(self) -> dict[str, list]:
        return self._infos

    def explain(self, exc: RunStopped) -> RunStopped:
        return exc

    def close(self, steps: int) -> None:
        pass


class EstimatingBackend(InProcessBackend):
    """An in-process back end whose controller is given the state estimator's estimate
    (auvmpc.native.Estimator, docs/estimator.md) instead of the navigation, as the firmware does.

    Every plant step: the navigation as the controller decodes it; a solution that differs from the
    last one is new and is fused at its measurement time (the step's time less ``latency_us``, the
    source's known age on arrival). On a control step, first, the estimate predicted to the step's
    time (eta, nu; the current when not told) goes to the controller, the tau it answers goes back
    to the estimator as the input applied from then on (and the told current, if any); the step's
    own solution is fused after that, as the firmware does. Times are the firmware's microseconds."""

    def __init__(self, inner: InProcessBackend, estimator: Any, latency_us: int, feed_current: bool = True,
                 every: int = 1):
        self.inner = inner
        self.every = int(every)  # the navigation is seen on every every-th plant step (hil_sim's odometry_every)
        self.est = estimator
        self.latency_us = int(latency_us)
        self.feed_current = feed_current
        self.name, self.ts, self.n_ref, self.decode = inner.name, inner.ts, inner.n_ref, inner.decode
        self.roll_view = inner.roll_view
        self.ctl = inner.ctl
        self._last: np.ndarray | None = None
        self.trace: dict[str, list] = {"t": [], "eta": [], "nu": [], "current": [], "nav_t": [], "nav_eta": []}
        self.results: dict[str, int] = {}

    def reset(self) -> None:
        self.inner.reset()
        self.est.reset()
        self._last = None

    def step(self, m: Measurement, traj: Trajectory) -> Command | None:
        t_us = round(m.t * 1e6)
        if m.i % self.every != 0:
            return self.inner.step(m, traj)
        eta, nu, _ = (m.seen if m.seen is not None else self.decode(m.eta, m.nu, None, m.roll))
        out = None
        if m.control and m.seen is not None:
            out = self._control(m, traj, t_us)
        # The step's own solution is fused after the step (the firmware's order: off the path from
        # ODOMETRY to the command; it counts from the next estimate on).
        key = np.concatenate([np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)])
        if self._last is None or not np.array_equal(key, self._last):
            self._last = key
            r = self.est.measure(t_us - self.latency_us, eta, nu)
            self.results[r] = self.results.get(r, 0) + 1
        return out

    def _control(self, m: Measurement, traj: Trajectory, t_us: int) -> Command | None:
        assert m.seen is not None  # the navigation's view: this backend runs only with [navigation]
        cur = m.seen[2]
        self.trace["nav_t"].append(m.t)
        self.trace["nav_eta"].append(np.asarray(m.seen[0], dtype=float))
        got = self.est.estimate(t_us)
        if got is not None:
            e_eta, e_nu, e_cur = got
            use_cur = cur
            if cur is None and self.feed_current and getattr(self.inner.ctl, "name", "") == "dlmpc":
                use_cur = e_cur
            m = Measurement(m.i, m.t, m.eta, m.nu, m.current, m.control, (e_eta, e_nu, use_cur), m.roll,
                            m.roll_seen)
            self.trace["t"].append(m.t)
            self.trace["eta"].append(e_eta)
            self.trace["nu"].append(e_nu)
            self.trace["current"].append(e_cur)
        out = self.inner.step(m, traj)
        if out is not None and out.tau is not None:
            self.est.tell_current(cur)  # for the solutions from now on
            self.est.input(t_us, out.tau)
        return out

    def stats(self) -> dict[str, list]:
        return self.inner.stats()

    def log_entries(self, t_samples: np.ndarray) -> dict[str, np.ndarray]:
        """Per control step: the estimate given to the controller (est_eta_samples, est_nu_samples;
        NaN before the first) and the navigation it came from (nav_eta_samples), for the logs and plots."""
        n = len(t_samples)
        out = {k: np.full((n, NDOF), np.nan) for k in ("est_eta_samples", "est_nu_samples", "nav_eta_samples")}
        idx = {round(float(t) / self.ts): k for k, t in enumerate(t_samples)}
        for key, tk, vk in (("est_eta_samples", "t", "eta"), ("est_nu_samples", "t", "nu"),
                            ("nav_eta_samples", "nav_t", "nav_eta")):
            for t, v in zip(self.trace[tk], self.trace[vk]):
                k = idx.get(round(t / self.ts))
                if k is not None:
                    out[key][k] = v
        return out

    def explain(self, exc: RunStopped) -> RunStopped:
        return exc

    def close(self, steps: int) -> None:
        self.inner.close(steps)


# ------------------------------------------------------------------ the log


class RunLog:
    """The log of one run: per plant step (n_steps + 1 rows) and per control step (n_samples rows).

    Per step: t, eta, nu (true), eta_d (the logged reference), tau (what the plant got), current;
    with thrusters cmd. Per sample: t_samples, tau_samples, with thrusters cmd_samples; of an
    in-process controller nu_cmd_samples and current_used_samples (when it reports them). With
    ``commands_tau`` (the firmware's view, hil_sim), tau_samples is what the thruster commands
    produce and the controller's own tau (when known) is tau_controller_samples."""

    STEP_KEYS = ("t", "eta", "nu", "eta_d", "tau", "cmd", "current")
    SAMPLE_KEYS = ("t_samples", "tau_samples", "cmd_samples", "nu_cmd_samples", "current_used_samples",
                   "tau_cmd_samples", "tau_controller_samples")

    def __init__(self, n_samples: int, sub: int, dt: float, ts: float, current: np.ndarray,
                 nthr: int | None, commands_tau: bool = False):
        n = n_samples * sub + 1
        self.sub, self.dt, self.commands_tau = sub, dt, commands_tau
        self.d: dict[str, np.ndarray] = {
            "t": np.zeros(n), "eta": np.zeros((n, NDOF)), "nu": np.zeros((n, NDOF)),
            "eta_d": np.zeros((n, NDOF)), "tau": np.zeros((n, NDOF)), "current": current[:n].copy(),
            "t_samples": np.arange(n_samples) * ts, "tau_samples": np.zeros((n_samples, NDOF)),
        }
        if nthr is not None:
            self.d["cmd"] = np.zeros((n, nthr), dtype=np.int16)
            self.d["cmd_samples"] = np.zeros((n_samples, nthr), dtype=np.int16)
        self.d["ts"] = np.array(ts)
        self._n_samples = n_samples
        self._optional: dict[str, np.ndarray] = {}

    def _opt(self, key: str, width: int) -> np.ndarray:
        if key not in self._optional:
            self._optional[key] = np.zeros((self._n_samples, width))
        return self._optional[key]

    def sample(self, k: int, out: Command | None, cmd: np.ndarray | None, tau_cmd: np.ndarray | None) -> None:
        """Control step k: the back end's answer (None: held), the thruster commands and their tau."""
        if cmd is not None:
            self.d["cmd_samples"][k] = cmd
        tau = None if out is None else out.tau
        if self.commands_tau:
            self.d["tau_samples"][k] = tau_cmd
            if tau is not None:
                self._opt("tau_controller_samples", NDOF)[k] = tau
        else:
            self.d["tau_samples"][k] = tau
            if tau_cmd is not None:
                self._opt("tau_cmd_samples", NDOF)[k] = tau_cmd
        if out is not None and out.nu_cmd is not None:
            self._opt("nu_cmd_samples", NDOF)[k] = out.nu_cmd
        if out is not None and out.current is not None:
            self._opt("current_used_samples", 3)[k] = out.current
        if self.commands_tau and tau is not None and tau_cmd is not None:
            self._optional["tau_cmd_samples"] = self.d["tau_samples"]  # the same array, as the logs always had

    def step(self, i: int, eta: np.ndarray, nu: np.ndarray, eta_d: np.ndarray, tau: np.ndarray,
             cmd: np.ndarray | None) -> None:
        """Plant step i: the state it starts from, the reference, what drives it."""
        d = self.d
        d["t"][i], d["eta"][i], d["nu"][i], d["eta_d"][i], d["tau"][i] = i * self.dt, eta, nu, eta_d, tau
        if cmd is not None:
            d["cmd"][i] = cmd

    def finish(self, done: int, plant: Plant | Plant6, eta_d: np.ndarray, complete: bool) -> None:
        """The last row (the state after the last step, its input held); after a stop at step done the
        logs end there (rows 0..done-1 complete, row done the state the failed step started from)."""
        d = self.d
        d["t"][done], d["eta"][done], d["nu"][done], d["eta_d"][done] = done * self.dt, plant.eta, plant.nu, eta_d
        if done > 0:
            d["tau"][done] = d["tau"][done - 1]
            if "cmd" in d:
                d["cmd"][done] = d["cmd"][done - 1]
        if complete:
            return
        ks = (done + self.sub - 1) // self.sub
        for key in self.STEP_KEYS:
            if key in d:
                d[key] = d[key][: done + 1]
        for key in self.SAMPLE_KEYS:
            if key in d:
                d[key] = d[key][:ks]
        for key in list(self._optional):
            self._optional[key] = self._optional[key][:ks]

    def as_dict(self) -> dict[str, np.ndarray]:
        """The log as the results carry it (RunResult.log, HilResult.log)."""
        out = dict(self.d)
        ts = out.pop("ts")
        out.update(self._optional)
        out["ts"] = ts
        return out


# ----------------------------------------------------------------- the loop


@dataclass
class LoopSpec:
    """One run's set-up for :func:`simulate` (see sil.run and hil_sim.runner.run)."""

    scn: Scenario
    n_samples: int
    sub: int  # plant steps per control step
    told: bool  # the controller is told the current
    traj: Trajectory  # the reference as the controller computes it (moved on at each control step)
    log_traj: Trajectory | None = None  # the logged reference (None: traj)
    thrusters: Any = None  # auvmpc.thrusters.Thrusters, or None: tau straight into the plant
    commands_tau: bool = False  # RunLog's firmware view
    check_plant: bool = False  # stop (RunStopped "bad_input") when the plant state is not finite
    seed: int | None = None  # None: the scenario's
    plant_options: dict[str, Any] = field(default_factory=dict)  # more keyword arguments of the Plant (the SITL's)


@dataclass
class LoopOutcome:
    """What :func:`simulate` gives back: the log, the back end's reports and the timing."""

    log: dict[str, np.ndarray]
    stats: dict[str, list]
    steps_done: int
    error: RunStopped | None
    solve: np.ndarray  # wall time of each control step's back-end step, s
    setup_s: float
    loop_s: float
    extra: dict[str, Any] = field(default_factory=dict)


#: Relative tolerance of a ts that went through float32 (the firmware's parameter): 2^-23.
TS_F32_TOL = 2.0 ** -23


def control_ratio(scn: Scenario, ts: float, what: str = "controller period ts", rel_tol: float = 0.0) -> int:
    """Plant steps per control step; a ts that is not a whole multiple of plant.dt is a ScenarioError.
    rel_tol: a ts within this relative distance of a multiple is one (TS_F32_TOL: a float32 ts, as
    the firmware holds it: 0.1 s is 0.10000000149 s)."""
    ratio = ts / scn.dt
    sub = round(ratio)
    if sub < 1 or abs(ratio - sub) > max(1e-9, rel_tol * sub):
        raise ScenarioError(f"{scn.source}: {what} = {ts} s is not a whole multiple of plant.dt = {scn.dt} s")
    return sub


def simulate(spec: LoopSpec, backend: ControllerBackend, progress: Progress | None = None) -> LoopOutcome:
    """Run the plant against the back end for spec.n_samples control steps (see the module's text).

    A RunStopped from the back end (or from a non-finite plant with check_plant) ends the run with the
    partial log; any other exception propagates."""
    scn, sub = spec.scn, spec.sub
    seed = scn.seed if spec.seed is None else spec.seed
    n_steps = spec.n_samples * sub
    current = scn.disturbance.realize(n_steps + 1, scn.dt, seed)
    vehicle = getattr(scn, "vehicle", "paper")  # the paper's: Plant; a preset with roll: Plant6
    plant = make_plant(scn.plant, scn.dt, np.concatenate([scn.eta0, scn.nu0]), vehicle, spec.thrusters,
                       **{"dof": getattr(scn, "plant_dof", None), **spec.plant_options})
    nav = scn.navigation.realize(n_steps, seed) if scn.navigation is not None else None
    thr = spec.thrusters
    nthr: int | None = None
    if thr is not None:
        from .thrusters import NTHR

        nthr = NTHR
    log = RunLog(spec.n_samples, sub, scn.dt, backend.ts, current.values, nthr, spec.commands_tau)
    # The reference starts from the pose as the controller is told it (noise-free: the pose at the
    # start command, as the firmware's MISSION_START takes it).
    spec.traj.start(np.asarray(backend.decode(scn.eta0.copy(), scn.nu0.copy(), None, None)[0], dtype=float))
    log_traj = spec.log_traj or spec.traj
    solve = np.zeros(spec.n_samples)
    state = _LoopState(tau=np.zeros(NDOF), cmd=None if nthr is None else np.zeros(nthr, dtype=np.int16))
    wall0 = time.perf_counter()
    setup_s, loop0, i, error = 0.0, None, 0, None
    try:
        backend.reset()
        setup_s = time.perf_counter() - wall0
        loop0 = time.perf_counter()
        for i in range(n_steps):
            _plant_step(spec, backend, i, plant, nav, current, log, log_traj, state, solve)
            if i % sub == 0 and progress is not None:
                progress(i // sub + 1, spec.n_samples)
        i = n_steps
        log.finish(i, plant, log_traj.eta(i * scn.dt), complete=True)
        loop_s = time.perf_counter() - loop0
    except RunStopped as exc:
        if exc.step is None and loop0 is not None:
            exc = type(exc)(f"{exc} (at step {i}, t = {i * scn.dt:g} s)", exc.kind, i)
        error = backend.explain(exc)
        loop_s = time.perf_counter() - wall0 - setup_s
    finally:
        backend.close(i)
    if error is not None:
        log.finish(i, plant, log_traj.eta(i * scn.dt), complete=False)
    return LoopOutcome(log=log.as_dict(), stats=backend.stats(), steps_done=i, error=error, solve=solve,
                       setup_s=setup_s, loop_s=loop_s)


@dataclass
class _LoopState:
    tau: np.ndarray  # what drives the plant (held between commands)
    cmd: np.ndarray | None  # the thruster commands (held)


def _plant_step(spec: LoopSpec, backend: ControllerBackend, i: int, plant: Plant | Plant6, nav: Any, current: Any,
                log: RunLog, log_traj: Trajectory, state: _LoopState, solve: np.ndarray) -> None:
    """Plant step i of :func:`simulate`."""
    scn, thr = spec.scn, spec.thrusters
    t = i * scn.dt
    eta, nu = plant.eta.copy(), plant.nu.copy()
    eta_m, nu_m = eta, nu
    if nav is not None:
        nav.record(i, eta, nu)
        eta_m, nu_m = nav.seen(i)
    control = i % spec.sub == 0
    roll = plant.roll_measured() if isinstance(plant, Plant6) else None
    if roll is not None and control and isinstance(plant, Plant6):
        plant.latch_roll(roll)  # the allocation's roll row (roll_alloc.h) without thrusters in the loop
    m = Measurement(i, t, eta_m, nu_m, current.at_step(i) if spec.told and control else None, control,
                    roll=roll)
    if control:
        m.seen = backend.decode(eta_m, nu_m, m.current, roll)
        view = getattr(backend, "roll_view", None)
        m.roll_seen = roll if roll is None or view is None else view(eta_m, roll)
        spec.traj.update(t, m.seen[0], backend.ts, backend.n_ref)
    c0 = time.perf_counter()
    out = backend.step(m, spec.traj)
    if control:
        solve[i // spec.sub] = time.perf_counter() - c0
    if out is not None:
        if out.tau is not None:
            state.tau = out.tau
        if out.cmd is not None:
            state.cmd = np.asarray(out.cmd, dtype=np.int16)
        elif thr is not None and out.tau is not None:
            state.cmd = thr.command(out.tau, roll=m.roll_seen if control else None)
    if control:
        tau_cmd = None if thr is None else thr.tau_of(thr.thrust_of(state.cmd))
        log.sample(i // spec.sub, out, state.cmd, tau_cmd)
    tau_plant = state.tau if thr is None else thr.step(state.cmd, scn.dt)
    log.step(i, eta, nu, log_traj.eta(t), tau_plant, state.cmd)
    plant.step(tau_plant, current.at_step(i))
    if spec.check_plant and not np.isfinite(plant.state).all():
        raise RunStopped(f"plant state not finite after step {i}", "bad_input", i)


def sample_count(duration: float, ts: float) -> int:
    """Control steps in a run of this duration."""
    return math.floor(duration / ts + 1e-9)


def first_rows(log: dict[str, np.ndarray], keys: Sequence[str]) -> dict[str, np.ndarray]:
    """The listed entries of a log (those it has)."""
    return {k: log[k] for k in keys if k in log}
