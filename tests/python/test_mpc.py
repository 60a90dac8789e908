"""The MPC loops of the core library through the cffi binding.

The condensed QPs that the C code builds by recursion over the horizon are
checked against Su, Sx obtained here by simulating the increment-form models
step by step (docs/mpc.md), in both prediction modes; then one closed-loop
run of the paper's spiral on the linearised model, and the held output.
"""

from __future__ import annotations

import numpy as np
import pytest
from auvmpc.native import Controller, dict_into_struct, load

NDOF = 5
QP_INF = 1e30

# Table 1 of the paper (docs/model.md), written out independently of the C code.
MASS, IY, IZ = 185.0, 40.0, 40.0
XUD, YVD, ZWD, MQD, NRD = -30.0, -80.0, -80.0, -40.0, -40.0
D_LIN = np.array([70.0, 100.0, 100.0, 50.0, 50.0])
D_QUAD = np.array([100.0, 200.0, 200.0, 100.0, 100.0])
W_GML = 185.0 * 9.81 * 0.02
M_DIAG = np.array([MASS - XUD, MASS - YVD, MASS - ZWD, IY - MQD, IZ - NRD])


def j_matrix(eta):
    th, ps = eta[3], eta[4]
    st, ct, sp, cp = np.sin(th), np.cos(th), np.sin(ps), np.cos(ps)
    j = np.zeros((5, 5))
    j[:3, :3] = [[cp * ct, -sp, cp * st], [sp * ct, cp, sp * st], [-st, 0.0, ct]]
    j[3, 3] = 1.0
    j[4, 4] = 1.0 / ct
    return j


def c_matrix(nu):
    u, v, w = nu[:3]
    c = np.zeros((5, 5))
    c[0, 3] = MASS * w - ZWD * w
    c[0, 4] = -MASS * v + YVD * v
    c[1, 4] = MASS * u - XUD * u
    c[2, 3] = -MASS * u + XUD * u
    return c - c.T


def d_matrix(nu):
    return np.diag(D_LIN + D_QUAD * np.abs(nu))


def current_body(eta, vc):
    out = np.zeros(5)
    if vc is not None:
        out[:3] = j_matrix(eta)[:3, :3].T @ np.asarray(vc, float)
    return out


def spiral(t):
    t = np.asarray(t, float)
    xd, yd, zd = 0.3 * np.cos(0.03 * t), -0.3 * np.sin(0.03 * t), -0.05 * np.ones_like(t)
    ref = np.stack([10 * np.sin(0.03 * t), 10 * np.cos(0.03 * t), -0.05 * t,
                    np.arctan2(-zd, np.hypot(xd, yd)), np.arctan2(yd, xd)], axis=-1)
    if ref.ndim > 1:
        ref[:, 4] = np.unwrap(ref[:, 4])
    return ref


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


# ------------------------------------------------------------ binding helpers


class Raw:
    """A controller driven through the raw cffi API (settings of any horizon)."""

    def __init__(self, precision="double", overrides=None):
        self.ffi, self.lib = load(precision)
        ffi, lib = self.ffi, self.lib
        self.dtype = np.float32 if precision == "float" else np.float64
        self.settings = ffi.new("auvmpc_settings_t *")
        lib.auvmpc_settings_default(self.settings)
        if overrides:
            dict_into_struct(ffi, self.settings[0], overrides)
        vehicle = ffi.new("auvmpc_vehicle_t *")
        lib.auvmpc_vehicle_default(vehicle)
        self.ctl = ffi.new("auvmpc_controller_t *")
        err = lib.auvmpc_controller_init(self.ctl, vehicle, self.settings)
        assert err == 0, ffi.string(lib.auvmpc_err_str(err))
        self.inp = ffi.new("auvmpc_input_t *")
        self.ref = ffi.new("auvmpc_real_t[]", NDOF * int(self.settings.outer.np))
        self.prob = ffi.new("auvmpc_qp_problem_t *")

    def reset(self, nu_prev, tau_prev):
        ffi = self.ffi
        err = self.lib.auvmpc_controller_reset(self.ctl, ffi.new("auvmpc_real_t[]", list(nu_prev)),
                                               ffi.new("auvmpc_real_t[]", list(tau_prev)))
        assert err == 0

    def fill(self, eta, nu, eta_ref, vc=None):
        for i in range(NDOF):
            self.inp.eta[i] = float(eta[i])
            self.inp.nu[i] = float(nu[i])
        self.inp.current_known = vc is not None
        for i in range(3):
            self.inp.current_ned[i] = 0.0 if vc is None else float(vc[i])
        flat = np.asarray(eta_ref, float).ravel()
        for i, v in enumerate(flat):
            self.ref[i] = float(v)
        self.inp.eta_ref = self.ref

    def _read(self, arr, count):
        return np.frombuffer(self.ffi.buffer(arr), dtype=self.dtype)[:count].astype(np.float64)

    def qp(self):
        p = self.prob
        n, m = int(p.n), int(p.m)
        return {"n": n, "m": m, "H": self._read(p.H, n * n).reshape(n, n), "f": self._read(p.f, n),
                    "lb": self._read(p.lb, n), "ub": self._read(p.ub, n),
                    "A": self._read(p.A, m * n).reshape(m, n), "b": self._read(p.b, m)}

    def build_outer(self):
        assert self.lib.auvmpc_outer_build_qp(self.ctl, self.inp, self.prob) == 0
        return self.qp()

    def build_inner(self, nu_cmd, nu_plan=None):
        ffi = self.ffi
        plan = ffi.NULL if nu_plan is None else ffi.new("auvmpc_real_t[]", list(np.ravel(nu_plan)))
        err = self.lib.auvmpc_inner_build_qp(self.ctl, self.inp, ffi.new("auvmpc_real_t[]", list(nu_cmd)),
                                             plan, self.prob)
        assert err == 0
        return self.qp()

    def loop(self, name):
        ls = getattr(self.settings, name)
        def get(field):
            return np.array([float(x) for x in getattr(ls, field)])

        return {"np": int(ls.np), "nc": int(ls.nc), "q": get("q"), "qt": get("q_terminal"), "r": get("r"),
                    "du": get("du_max"), "umin": get("u_min"), "umax": get("u_max"), "ymin": get("y_min"),
                    "ymax": get("y_max"), "nsoft": int(ls.n_soft_steps), "l1": float(ls.soft_l1),
                    "l2": float(ls.soft_l2)}


# ------------------------------------------------- step-by-step predictions


def outer_predict(eta, nu_prev, dnu, ref, mode, ts, rollout=None, ff=False):
    """Outputs eta(k+1..k+Np) of the outer model, simulated one step at a time
    (rti: J along ``rollout``, the attitudes of steps k+1..k+Np). ff (ltv, rti): the
    input of step i >= 1 gets w_i = v_i - v_1, v_i = J_i^-1 (eta_d(k+i+1) - eta_d(k+i)) / Ts
    the reference's body velocity (the reference-velocity feedforward, docs/mpc.md)."""
    np_, nc = ref.shape[0], dnu.shape[0]
    y = np.zeros((np_, 5))
    e = np.array(eta, float)
    u = np.array(nu_prev, float)
    v1 = np.zeros(5)
    for i in range(np_):
        if i < nc:
            u = u + dnu[i]
        if mode == "rti":
            att = eta if i == 0 else rollout[i - 1]
        else:
            att = eta if (mode == "paper" or i == 0) else ref[i - 1]
        jm = j_matrix(att)
        w = np.zeros(5)
        if ff and mode != "paper" and i >= 1:
            d = ref[i] - ref[i - 1]
            d[4] = wrap(d[4])
            v = np.linalg.solve(jm, d) / ts
            v1 = v if i == 1 else v1
            w = v - v1
        e = e + ts * jm @ (u + w)
        y[i] = e
    return y


def attitude_rollout(eta, plan, np_, ts):
    """RTI mode's attitudes of steps k+1..k+Np: from the measured attitude, theta += Ts q,
    psi += Ts r / cos(theta), with the rates of plan row min(i + 1, nc - 1) (docs/mpc.md)."""
    th, ps = float(eta[3]), float(eta[4])
    out = np.zeros((np_, 5))
    for i in range(np_):
        u = plan[min(i + 1, plan.shape[0] - 1)]
        th, ps = th + ts * u[3], ps + ts * u[4] / np.cos(th)
        out[i, 3:] = th, ps
    return out


def inner_discrete(v, ts, disc):
    """(A, B) of the inner model over one sample at velocity v: explicit Euler or Tustin."""
    k = np.diag(1 / M_DIAG) @ (c_matrix(v) + d_matrix(v))
    if disc == "euler":
        return np.eye(5) - ts * k, ts * np.diag(1 / M_DIAG)
    lhs = np.eye(5) + ts / 2 * k
    return np.linalg.solve(lhs, np.eye(5) - ts / 2 * k), np.linalg.solve(lhs, ts * np.diag(1 / M_DIAG))


def inner_predict(nu_r0, tau_prev, dtau, lin, g, ts, disc="euler"):
    """Outputs nu_r(k+1..k+Np) of the inner model; lin[i], g[i]: linearisation velocity and restoring term."""
    np_, nc = lin.shape[0], dtau.shape[0]
    y = np.zeros((np_, 5))
    x = np.array(nu_r0, float)
    tau = np.array(tau_prev, float)
    for i in range(np_):
        if i < nc:
            tau = tau + dtau[i]
        a, b = inner_discrete(lin[i], ts, disc)
        x = a @ x + b @ (tau - g[i])
        y[i] = x
    return y


def condense(predict, nc, scale):
    """Y = Y0 + Su z by unit responses (the models are affine in z = dU ./ scale)."""
    zero = np.zeros((nc, 5))
    y0 = predict(zero).ravel()
    su = np.zeros((y0.size, 5 * nc))
    for k in range(5 * nc):
        dz = np.zeros(5 * nc)
        dz[k] = 1.0
        su[:, k] = predict((dz * np.tile(scale, nc)).reshape(nc, 5)).ravel() - y0
    return y0, su


def expected_qp(y0, su, yref, loop):
    np_, nc = loop["np"], loop["nc"]
    qd = np.tile(loop["q"], np_)
    qd[-5:] += loop["qt"]
    rz = np.tile(loop["r"] * loop["du"] ** 2, nc)
    h = 2 * (su.T @ (qd[:, None] * su) + np.diag(rz))
    f = 2 * su.T @ (qd * (y0 - yref.ravel()))
    return h, f


def soft_steps(np_, n):
    if n == 1:
        return [1]
    return [1 + (2 * k * (np_ - 1) + (n - 1)) // (2 * (n - 1)) for k in range(n)]


def inner_schedule(eta, nu, ref, vc, nu_cmd, plan, mode, nco, np_):
    """Linearisation velocities, restoring terms and targets of the inner loop's
    steps (docs/mpc.md, prediction modes)."""
    nuc0 = current_body(eta, vc)
    plan_rows = plan if plan is not None else np.tile(nu_cmd, (nco, 1))
    targets = np.zeros((np_, 5))
    lin = np.zeros((np_, 5))
    g = np.zeros((np_, 5))
    for i in range(np_):
        if mode == "paper":
            targets[i] = nu_cmd - nuc0
        else:
            targets[i] = plan_rows[min(i, nco - 1)] - current_body(ref[min(i, ref.shape[0] - 1)], vc)
        lin[i] = nu - nuc0 if (mode == "paper" or i == 0) else targets[i - 1]
        theta = eta[3] if (mode == "paper" or i == 0) else ref[min(i - 1, ref.shape[0] - 1), 3]
        g[i, 3] = W_GML * np.sin(theta)
    return lin, g, targets


CASES = [("paper", None), ("ltv", None), ("ltv", [0.15, 0.15, 0.0]), ("paper", [0.1, -0.2, 0.05])]


@pytest.mark.parametrize("ff", [True, False])
@pytest.mark.parametrize("mode,vc", CASES)
def test_outer_condensing_matches_simulation(mode, vc, ff):
    np_, nc, ts = 14, 3, 0.5
    raw = Raw("double", {"ts": ts, "outer": {"np": np_, "nc": nc, "mode": mode, "q_terminal": [1, 2, 3, 4, 5]},
                         "outer_feedforward": ff})
    rng = np.random.default_rng(1)
    nu_prev = rng.normal(0, 0.2, 5) * [1, 1, 1, 0.1, 0.1]
    raw.reset(nu_prev, np.zeros(5))
    eta = np.array([0.4, 4.2, -0.3, 0.12, 6.0])  # yaw 6 rad: the reference is near 0 (mod 2 pi)
    steps = np.arange(1, np_ + 1)
    ref = spiral(ts * (steps - 0.02 * steps**2) + 30.0)  # slowing down: w_i matters
    ref[:, 4] -= 2 * np.pi * 3  # the caller's yaw may be off by turns
    raw.fill(eta, rng.normal(0, 0.1, 5), ref, vc)
    qp = raw.build_outer()
    loop = raw.loop("outer")
    y0, su = condense(lambda d: outer_predict(eta, nu_prev, d, ref, mode, ts, ff=ff), nc, loop["du"])
    yref = ref.copy()
    yref[:, 4] = eta[4] + np.cumsum(wrap(np.diff(np.concatenate([[eta[4]], ref[:, 4]]))))
    h, f = expected_qp(y0, su, yref, loop)
    assert qp["n"] == 5 * nc
    np.testing.assert_allclose(qp["H"], h, rtol=1e-9, atol=1e-9 * np.abs(h).max())
    np.testing.assert_allclose(qp["f"], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
    np.testing.assert_array_equal(qp["lb"], -1.0)
    np.testing.assert_array_equal(qp["ub"], 1.0)
    # Amplitude rows: for random z, A z <= b matches u_min <= u(k+i) <= u_max where reachable;
    # the rows the increment bounds imply are left out, and they do hold for every z in the box.
    kept = amplitude_kept(nu_prev, loop, nc)
    assert qp["m"] == kept.sum() < kept.size
    for _ in range(20):
        z = rng.uniform(-1, 1, 5 * nc)
        u = nu_prev + np.cumsum(z.reshape(nc, 5) * loop["du"], axis=0)
        lhs = qp["A"] @ z - qp["b"]
        want = np.concatenate([np.stack([u[i] - loop["umax"], loop["umin"] - u[i]], 1).ravel() for i in range(nc)])
        scale = np.tile(np.repeat(loop["du"], 2), nc)
        np.testing.assert_allclose(lhs * scale[kept], want[kept], atol=1e-12)
        assert np.all(want[~kept] <= 0)


def test_outer_rti_linearises_along_the_shifted_plan():
    """RTI mode: without a plan the attitude is held (paper mode's QP, bit for bit);
    after a step, J follows the attitude the step's plan, shifted by one, flies
    from the new measured attitude; the inner loop takes g and the current's frame
    along the same attitudes."""
    np_, nc, ts = 40, 4, 0.5
    vc = [0.1, -0.05, 0.0]
    rti = Raw("double", {"outer": {"mode": "rti"}, "inner": {"mode": "ltv"}})
    paper = Raw("double", {"outer": {"mode": "paper"}, "inner": {"mode": "ltv"}})
    eta = np.array([3.0, -20.0, 1.0, 0.05, 2.5])
    nu = np.array([0.3, 0.1, 0.0, 0.01, 0.02])
    ref = spiral(ts * np.arange(1, np_ + 1))
    for raw in (rti, paper):
        raw.fill(eta, nu, ref, vc)
    np.testing.assert_array_equal(rti.build_outer()["H"], paper.build_outer()["H"])
    out = rti.ffi.new("auvmpc_output_t *")
    assert rti.lib.auvmpc_controller_step(rti.ctl, rti.inp, out) == 0
    plan = np.array([float(rti.ctl.scratch.nu_plan[i]) for i in range(5 * nc)]).reshape(nc, 5)
    assert np.abs(plan[:, 3:]).max() > 0.01  # the plan turns: the rollout differs from a held attitude
    nu_prev = np.array([float(x) for x in out.nu_cmd])
    eta2 = eta + np.array([0.1, 0.1, 0.0, 0.01, 0.02])
    ref2 = spiral(ts * np.arange(2, np_ + 2))
    rti.fill(eta2, nu, ref2, vc)
    qp = rti.build_outer()
    loop = rti.loop("outer")
    roll = attitude_rollout(eta2, plan, np_, ts)
    assert rti.settings.outer_feedforward  # the default: the oracle with it
    y0, su = condense(lambda d: outer_predict(eta2, nu_prev, d, ref2, "rti", ts, roll, ff=True), nc, loop["du"])
    yref = ref2.copy()
    yref[:, 4] = eta2[4] + np.cumsum(wrap(np.diff(np.concatenate([[eta2[4]], ref2[:, 4]]))))
    h, f = expected_qp(y0, su, yref, loop)
    np.testing.assert_allclose(qp["H"], h, rtol=1e-9, atol=1e-9 * np.abs(h).max())
    np.testing.assert_allclose(qp["f"], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
    # the inner loop along the same attitudes: its QP equals LTV's with the rollout as the reference attitude
    ltv = Raw("double", {"outer": {"mode": "ltv"}, "inner": {"mode": "ltv"}})
    ref_att = ref2.copy()
    ref_att[:, 3:] = roll[:, 3:]
    ltv.reset(nu_prev, np.array([float(x) for x in out.tau]))
    ltv.fill(eta2, nu, ref_att, vc)
    qi, qi_ref = rti.build_inner(plan[1], plan), ltv.build_inner(plan[1], plan)
    np.testing.assert_allclose(qi["H"], qi_ref["H"], rtol=1e-9, atol=1e-9 * np.abs(qi_ref["H"]).max())
    np.testing.assert_allclose(qi["f"], qi_ref["f"], rtol=1e-9, atol=1e-9 * np.abs(qi_ref["f"]).max())


def amplitude_kept(u_prev, loop, nc):
    """Which amplitude rows (step, DOF, upper then lower) the condensing keeps: a row whose right-hand side,
    relaxed to what the increments reach, is at least i + 1 increments away is implied by -1 <= z <= 1 and
    left out (docs/mpc.md, "Constraints")."""
    keep = []
    for i in range(nc):
        for d in range(5):
            for sign, bound in ((1.0, loop["umax"][d]), (-1.0, loop["umin"][d])):
                rhs = max(sign * (bound - u_prev[d]) / loop["du"][d], -(i + 1))
                keep.append(abs(bound) < QP_INF and rhs < i + 1)
    return np.array(keep)


@pytest.mark.parametrize("disc", ["euler", "tustin"])
@pytest.mark.parametrize("mode,vc", CASES)
def test_inner_condensing_matches_simulation(mode, vc, disc):
    np_, nc, ts, nsoft, nco = 16, 3, 0.5, 4, 4
    raw = Raw("double", {"ts": ts, "outer": {"nc": nco, "mode": mode}, "inner_disc": {"euler": 0, "tustin": 1}[disc],
                         "inner": {"np": np_, "nc": nc, "mode": mode, "n_soft_steps": nsoft,
                                   "q_terminal": [5, 4, 3, 2, 1]}})
    rng = np.random.default_rng(2)
    tau_prev = rng.normal(0, 30, 5) * [1, 1, 1, 0.2, 0.2]
    raw.reset(np.zeros(5), tau_prev)
    eta = np.array([1.0, 2.0, -1.0, 0.15, 0.7])
    nu = np.array([0.35, -0.1, 0.05, 0.01, -0.02])
    ref = spiral(ts * np.arange(1, 41) + 12.0)
    raw.fill(eta, nu, ref, vc)
    nu_cmd = np.array([0.3, 0.02, -0.01, 0.0, -0.03])
    plan = nu_cmd + np.outer(np.arange(nco), [0.02, -0.01, 0.01, 0.001, 0.002])
    for use_plan in (False, True):
        qp = raw.build_inner(nu_cmd, plan if use_plan else None)
        loop = raw.loop("inner")
        nuc0 = current_body(eta, vc)
        lin, g, targets = inner_schedule(eta, nu, ref, vc, nu_cmd, plan if use_plan else None, mode, nco, np_)
        def predict(d, nur0=nu - nuc0, lin=lin, g=g):
            return inner_predict(nur0, tau_prev, d, lin, g, ts, disc)

        y0, su = condense(predict, nc, loop["du"])
        h, f = expected_qp(y0, su, targets, loop)
        n = 5 * nc + 1
        assert qp["n"] == n
        np.testing.assert_allclose(qp["H"][:-1, :-1], h, rtol=1e-9, atol=1e-9 * np.abs(h).max())
        np.testing.assert_allclose(qp["f"][:-1], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
        assert qp["H"][-1, -1] == loop["l2"] and qp["f"][-1] == loop["l1"]
        assert np.all(qp["H"][-1, :-1] == 0)
        assert qp["lb"][-1] == 0 and qp["ub"][-1] >= QP_INF
        # Soft rows: (y_i - y_max) / w - s and (y_min - y_i) / w - s at the chosen steps.
        steps = soft_steps(np_, nsoft)
        w = (loop["ymax"] - loop["ymin"]) / 2
        # Row order: the soft rows in step order, then the amplitude rows.
        assert qp["m"] == 2 * 5 * nsoft + amplitude_kept(tau_prev, loop, nc).sum()
        soft = qp["A"][: 2 * 5 * nsoft]
        for _ in range(10):
            z = np.concatenate([rng.uniform(-1, 1, 5 * nc), [rng.uniform(0, 2)]])
            y = (y0 + su @ z[:-1]).reshape(np_, 5)
            got = soft @ z - qp["b"][: 2 * 5 * nsoft]
            want = np.concatenate([np.stack([(y[s - 1] - loop["ymax"]) / w, (loop["ymin"] - y[s - 1]) / w], 1).ravel()
                                   for s in steps]) - z[-1]
            np.testing.assert_allclose(got, want, atol=1e-10)


def running_mean(currents, window):
    """The C library's running mean of the told currents (first sample exact)."""
    mean, n = np.zeros(3), 0
    for c in currents:
        n = min(n + 1, window)
        mean = np.array(c, float) if n == 1 else mean + (np.asarray(c, float) - mean) / n
    return mean, n


@pytest.mark.parametrize("rho", [0.0, 0.4])
@pytest.mark.parametrize("disc", ["euler", "tustin"])
def test_inner_condensing_with_current_forecast(rho, disc):
    """LTV with current_persistence < 1: the current of step j is mean + rho^j (c - mean),
    the ground velocity is continuous (nu_r jumps by the forecast's change), and the
    running mean includes this sample's current."""
    np_, nc, ts, nco, window = 16, 3, 0.5, 4, 3
    raw = Raw("double", {"ts": ts, "outer": {"nc": nco, "mode": "ltv"},
                         "inner_disc": {"euler": 0, "tustin": 1}[disc], "current_persistence": rho, "current_mean_window": window,
                         "inner": {"np": np_, "nc": nc, "mode": "ltv", "n_soft_steps": 0}})
    rng = np.random.default_rng(7)
    tau_prev = rng.normal(0, 30, 5) * [1, 1, 1, 0.2, 0.2]
    raw.reset(np.zeros(5), tau_prev)
    history = [[0.3, -0.1, 0.0], [-0.2, 0.25, 0.02]]  # told before this sample
    mean_prev, n_prev = running_mean(history, window)
    for i in range(3):
        raw.ctl.current_mean[i] = mean_prev[i]
    raw.ctl.n_current = n_prev
    vc = np.array([0.1, 0.35, -0.05])
    mean, _ = running_mean(history + [vc], window)
    dev = vc - mean
    eta = np.array([1.0, 2.0, -1.0, 0.15, 0.7])
    nu = np.array([0.35, -0.1, 0.05, 0.01, -0.02])
    ref = spiral(ts * np.arange(1, 41) + 12.0)
    raw.fill(eta, nu, ref, vc)
    nu_cmd = np.array([0.3, 0.02, -0.01, 0.0, -0.03])
    plan = nu_cmd + np.outer(np.arange(nco), [0.02, -0.01, 0.01, 0.001, 0.002])
    qp = raw.build_inner(nu_cmd, plan)
    loop = raw.loop("inner")
    nuc0 = current_body(eta, vc)
    w = 1.0 - rho ** np.arange(np_ + 1)  # w[j]: how far step j's current has gone to the mean
    targets = np.array([plan[min(i, nco - 1)] - current_body(ref[i], vc) + w[i + 1] * current_body(ref[i], dev)
                        for i in range(np_)])
    lin = np.vstack([nu - nuc0, targets[:-1]])
    g = np.zeros((np_, 5))
    g[:, 3] = W_GML * np.sin(np.concatenate([[eta[3]], ref[: np_ - 1, 3]]))

    def predict(d):
        y = np.zeros((np_, 5))
        x = nu - nuc0
        tau = tau_prev.copy()
        for i in range(np_):
            if i < nc:
                tau = tau + d[i]
            a, b = inner_discrete(lin[i], ts, disc)
            x = a @ x + b @ (tau - g[i]) + (w[i + 1] - w[i]) * current_body(ref[i], dev)
            y[i] = x
        return y

    y0, su = condense(predict, nc, loop["du"])
    h, f = expected_qp(y0, su, targets, loop)
    np.testing.assert_allclose(qp["H"], h, rtol=1e-9, atol=1e-9 * np.abs(h).max())
    np.testing.assert_allclose(qp["f"], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
    # The forecast matters: with rho < 1 the QP differs from the held-current one.
    raw.settings.current_persistence = 1.0
    assert raw.lib.auvmpc_controller_set_settings(raw.ctl, raw.settings) == 0
    held = raw.build_inner(nu_cmd, plan)
    assert np.abs(held["f"] - qp["f"]).max() > 1e-3 * np.abs(qp["f"]).max()


def test_running_mean_of_the_told_current_and_its_reset():
    raw = Raw("double", {"current_persistence": 0.0, "current_mean_window": 4})
    ref = spiral(0.5 * np.arange(1, 41))
    out = raw.ffi.new("auvmpc_output_t *")
    told = [[0.1, 0.0, 0.0], [0.3, -0.2, 0.0], [-0.1, 0.1, 0.05], [0.0, 0.4, 0.0], [0.2, 0.2, -0.1], [0.5, 0.0, 0.0]]
    for k, c in enumerate(told):
        raw.fill([0, 5, 0, 0, 0], [0.1, 0, 0, 0, 0], ref, c)
        assert raw.lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
        if k == 2:  # not told: the mean stays
            raw.fill([0, 5, 0, 0, 0], [0.1, 0, 0, 0, 0], ref, None)
            assert raw.lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
        mean, n = running_mean(told[: k + 1], 4)
        assert raw.ctl.n_current == n
        np.testing.assert_allclose([raw.ctl.current_mean[i] for i in range(3)], mean, rtol=0, atol=1e-15)
    assert raw.lib.auvmpc_controller_reset(raw.ctl, raw.ffi.NULL, raw.ffi.NULL) == 0
    assert raw.ctl.n_current == 0 and [raw.ctl.current_mean[i] for i in range(3)] == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_a_constant_current_forecasts_itself(precision):
    """A constant told current is its own running mean, so any persistence gives the
    held-current controller bit for bit."""
    ref = spiral(0.5 * np.arange(1, 41))
    taus = []
    for rho in (1.0, 0.0, 0.6):
        raw = Raw(precision, {"current_persistence": rho, "current_mean_window": 50})
        out = raw.ffi.new("auvmpc_output_t *")
        seq = []
        for k in range(6):
            raw.fill([0.1 * k, 5, 0, 0, 0.01 * k], [0.1, 0.02 * k, 0, 0, 0], ref, [0.15, 0.15, 0.0])
            assert raw.lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
            seq.append([out.tau[i] for i in range(5)])
        taus.append(seq)
    assert taus[0] == taus[1] == taus[2]


@pytest.mark.parametrize("field,value", [("current_persistence", -0.01), ("current_persistence", 1.01),
                                         ("current_persistence", float("nan")), ("current_mean_window", 0),
                                         ("current_mean_window", 100001)])
def test_current_forecast_settings_are_checked(field, value):
    ffi, lib = load("double")
    s = ffi.new("auvmpc_settings_t *")
    lib.auvmpc_settings_default(s)
    setattr(s, field, value)
    want = lib.AUVMPC_ERR_NONFINITE if value != value else lib.AUVMPC_ERR_SETTING
    assert lib.auvmpc_settings_check(s) == want


@pytest.mark.parametrize("field,value,err", [
    ("current_estimate_gain", -0.1, "SETTING"), ("current_estimate_gain", 1.5, "SETTING"),
    ("current_estimate_gain", float("inf"), "NONFINITE"), ("current_estimate_max", 0.0, "SETTING"),
    ("current_estimate_max", 10.5, "SETTING"), ("current_estimate_max", float("nan"), "NONFINITE")])
def test_current_estimate_settings_are_checked(field, value, err):
    ffi, lib = load("double")
    s = ffi.new("auvmpc_settings_t *")
    lib.auvmpc_settings_default(s)
    setattr(s, field, value)
    assert lib.auvmpc_settings_check(s) == getattr(lib, "AUVMPC_ERR_" + err)


def _open_loop_estimate(gain, steps, cap=1.0, current=(0.15, -0.1, 0.02)):
    """Feed the controller measurements from its own one-step model under a current it is
    not told: with a consistent model the estimate must converge to that current."""
    raw = Raw("double", {"current_estimate_gain": gain, "current_estimate_max": cap,
                         "inner": {"mode": "paper"}, "outer": {"mode": "paper"}})
    ffi, lib = raw.ffi, raw.lib
    out = ffi.new("auvmpc_output_t *")
    got = ffi.new("auvmpc_real_t[3]")
    c = np.asarray(current)
    eta = np.array([0.0, 5.0, 0.0, 0.05, 0.4])
    nu = np.array([0.3, 0.0, 0.0, 0.0, 0.0])
    ref = spiral(0.5 * np.arange(1, 41))
    history = []
    for _ in range(steps):
        raw.fill(eta, nu, ref, None)
        assert lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
        assert lib.auvmpc_controller_current(raw.ctl, got) == 0
        history.append([got[i] for i in range(3)])
        # the true relative velocity under c, stepped with the controller's own model
        nuc = current_body(eta, c)
        tau = np.array([out.tau[i] for i in range(5)])
        a, b = inner_discrete(nu - nuc, 0.5, "euler")
        g = np.zeros(5)
        g[3] = W_GML * np.sin(eta[3])
        nu = a @ (nu - nuc) + b @ (tau - g) + nuc  # attitude held: J1' c unchanged
    return np.array(history), raw


def test_current_estimate_converges_to_an_untold_current():
    hist, raw = _open_loop_estimate(0.3, 60)
    np.testing.assert_allclose(hist[-1], [0.15, -0.1, 0.02], atol=1e-6)
    assert np.abs(hist[5] - [0.15, -0.1, 0.02]).max() > 1e-3  # it takes a few steps: the gain is a fraction
    assert raw.lib.auvmpc_controller_reset(raw.ctl, raw.ffi.NULL, raw.ffi.NULL) == 0
    got = raw.ffi.new("auvmpc_real_t[3]")
    assert raw.lib.auvmpc_controller_current(raw.ctl, got) == 0
    assert [got[i] for i in range(3)] == [0.0, 0.0, 0.0]


def test_current_estimate_off_and_bounded():
    off, _ = _open_loop_estimate(0.0, 10)
    assert np.all(off == 0.0)  # gain 0: an untold current is taken as zero
    capped, _ = _open_loop_estimate(0.5, 40, cap=0.05)
    assert np.abs(capped).max() <= 0.05
    np.testing.assert_allclose(capped[-1][:2], [0.05, -0.05], atol=1e-12)  # held at the bound


def test_told_current_is_what_the_inner_loop_uses_and_the_estimate_carries_on():
    modes = {"inner": {"mode": "paper"}, "outer": {"mode": "paper"}}
    modes["inner_disc"] = 0  # the Euler model of the check below
    raw = Raw("double", {"current_estimate_gain": 0.2, **modes})
    ffi, lib = raw.ffi, raw.lib
    out = ffi.new("auvmpc_output_t *")
    got = ffi.new("auvmpc_real_t[3]")
    ref = spiral(0.5 * np.arange(1, 41))
    c = np.array([0.12, 0.07, 0.0])
    eta, nu = np.array([0.0, 5.0, 0.0, 0.0, 0.3]), np.array([0.1, 0.0, 0.0, 0.0, 0.0])
    raw.fill(eta, nu, ref, c)
    assert lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
    assert lib.auvmpc_controller_current(raw.ctl, got) == 0
    assert [got[i] for i in range(3)] == list(c)
    # The told controller is the same with or without the estimator.
    plain = Raw("double", modes)
    plain.fill(eta, nu, ref, c)
    out2 = ffi.new("auvmpc_output_t *")
    assert plain.lib.auvmpc_controller_step(plain.ctl, plain.inp, out2) == 0
    assert [out.tau[i] for i in range(5)] == [out2.tau[i] for i in range(5)]
    # Not told next, with a measurement that the told current explains: the
    # estimate carries on from the told current.
    nuc = current_body(eta, c)
    a, b = inner_discrete(nu - nuc, 0.5, "euler")
    nu = a @ (nu - nuc) + b @ np.array([out.tau[i] for i in range(5)]) + nuc
    raw.fill(eta, nu, ref, None)
    assert lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
    assert lib.auvmpc_controller_current(raw.ctl, got) == 0
    np.testing.assert_allclose([got[i] for i in range(3)], c, atol=1e-12)
    assert lib.auvmpc_controller_current(ffi.NULL, got) == lib.AUVMPC_ERR_NULL


@pytest.mark.parametrize("precision", ["double", "float"])
def test_hessians_symmetric_positive_definite(precision):
    raw = Raw(precision)
    ref = spiral(0.5 * np.arange(1, 41))
    raw.fill([0, 5, 0, 0, 0], [0.1, 0, 0, 0, 0], ref, [0.15, 0.15, 0])
    for qp in (raw.build_outer(), raw.build_inner([0.2, 0.1, 0.0, 0.0, 0.01])):
        h = qp["H"]
        np.testing.assert_array_equal(h, h.T)
        assert np.linalg.eigvalsh(h).min() > 0


def spiral_run(mode, seconds=100.0, precision="double"):
    """Closed loop on the linearised model: the inner model is the plant's velocity
    dynamics, eta_dot = J nu integrated in 10 substeps. Returns e(t), t >= 20 s."""
    ts = 0.5
    ctl = Controller(precision)
    if mode != "ltv":
        raw_settings = ctl.ffi.new("auvmpc_settings_t *", ctl.cdata.settings)
        raw_settings.outer.mode = raw_settings.inner.mode = 0
        assert ctl.lib.auvmpc_controller_set_settings(ctl.cdata, raw_settings) == 0
    eta = np.array([0.0, 5.0, 0.0, 0.0, 0.0])
    nu = np.zeros(5)
    errs = []
    for k in range(int(seconds / ts)):
        t = k * ts
        res = ctl.step(eta, nu, spiral(t + ts * np.arange(1, ctl.np_outer + 1)))
        assert not res.outer.held and not res.inner.held
        errs.append((t, np.linalg.norm(eta[:3] - spiral(t)[:3])))
        a = np.eye(5) - ts * np.diag(1 / M_DIAG) @ (c_matrix(nu) + d_matrix(nu))
        g = np.array([0, 0, 0, W_GML * np.sin(eta[3]), 0])
        nu_next = a @ nu + ts * (res.tau - g) / M_DIAG
        for s in range(10):
            v = nu + (nu_next - nu) * (s + 0.5) / 10
            eta = eta + ts / 10 * j_matrix(eta) @ v
        nu = nu_next
    e = np.array(errs)
    return e[e[:, 0] >= 20.0, 1]


def test_spiral_closed_loop_converges():
    e_ltv = spiral_run("ltv")
    e_paper = spiral_run("paper")
    # From 5 m off the path: centimetres after 20 s with the LTV prediction...
    assert e_ltv.max() < 0.05
    assert e_ltv[-20:].mean() < 0.02
    # ... and freezing J over 20 s of horizon (the paper's model) is clearly worse.
    assert e_paper.mean() > 3 * e_ltv.mean()
    print(f"spiral mean error after 20 s: ltv {e_ltv.mean():.4f} m, paper {e_paper.mean():.4f} m, "
          f"ratio {e_paper.mean() / e_ltv.mean():.1f}")


def test_spiral_float_build_tracks_like_double():
    e_d = spiral_run("ltv", seconds=60.0, precision="double")
    e_f = spiral_run("ltv", seconds=60.0, precision="float")
    assert e_f.max() < 0.05
    assert abs(e_f.mean() - e_d.mean()) < 0.01


def test_held_output_when_qp_fails():
    raw = Raw("double", {"qp": {"max_iter": 1}})
    nu_prev = np.array([0.1, 0.0, -0.05, 0.0, 0.01])
    tau_prev = np.array([20.0, -10.0, 5.0, 1.0, -2.0])
    raw.reset(nu_prev, tau_prev)
    raw.fill([0, 5, 0, 0, 0], [-1.0, 0.5, -0.5, 0.04, -0.04], spiral(0.5 * np.arange(1, 41)))
    out = raw.ffi.new("auvmpc_output_t *")
    assert raw.lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
    for info, u, prev in ((out.outer, out.nu_cmd, nu_prev), (out.inner, out.tau, tau_prev)):
        assert raw.ffi.string(raw.lib.auvmpc_qp_status_str(info.status)).decode() == "iteration_limit"
        assert info.held
        np.testing.assert_array_equal([float(x) for x in u], prev)


def test_bad_reference_raises_and_keeps_state():
    ctl = Controller("double")
    ref = spiral(0.5 * np.arange(1, 41))
    ctl.step([0, 5, 0, 0, 0], np.zeros(5), ref)
    before = bytes(ctl.ffi.buffer(ctl.cdata))
    ref[7, 2] = np.nan
    with pytest.raises(ValueError):
        ctl.step([0, 5, 0, 0, 0], np.zeros(5), ref)
    # Straight into C, past the binding's own check: the library refuses it too.
    ctl.fill_input([0, 5, 0, 0, 0], np.zeros(5), spiral(0.5 * np.arange(1, 41)))
    ctl._ref[7 * 5 + 2] = float("nan")
    out = ctl.ffi.new("auvmpc_output_t *")
    assert ctl.lib.auvmpc_controller_step(ctl.cdata, ctl._in, out) == -3  # AUVMPC_ERR_NONFINITE
    assert bytes(ctl.ffi.buffer(ctl.cdata)) == before


def test_euler_prediction_diverges_at_speed_tustin_does_not():
    """At 1.5 m/s surge the Euler-discretised inner model (eq. 32) is unstable with
    Ts = 0.5 s: its condensed Hessian explodes over 40 steps; Tustin's stays bounded."""
    peaks = {}
    for disc in (0, 1):
        raw = Raw("double", {"inner_disc": disc, "inner": {"mode": "paper"}})
        raw.fill([0, 0, 0, 0, 0], [1.5, 0.2, 0.1, 0, 0], spiral(0.5 * np.arange(1, 41)))
        peaks[disc] = np.abs(raw.build_inner([1.5, 0.2, 0.1, 0, 0])["H"]).max()
    radius = max(abs(np.linalg.eigvals(inner_discrete(np.array([1.5, 0.2, 0.1, 0, 0]), 0.5, d)[0])).max()
                 for d in ("euler",))
    assert radius > 1.0
    assert abs(np.linalg.eigvals(inner_discrete(np.array([1.5, 0.2, 0.1, 0, 0]), 0.5, "tustin")[0])).max() < 1.0
    assert peaks[0] > 1e4 * peaks[1]


@pytest.mark.parametrize("mode", ["paper", "ltv"])
def test_step_applies_qp_solution_and_reports_its_cost(mode):
    """nu_cmd, tau and the reported costs of one step equal what the built QPs,
    solved by the same solver, give: J = ||Y - Yd||_Q^2 + ||dU||_R^2 at the optimum,
    with Y simulated step by step."""
    from auvmpc.native import solve_qp

    raw = Raw("double", {"outer": {"mode": mode}, "inner": {"mode": mode}, "inner_disc": 0})
    nu_prev = np.array([0.2, 0.05, -0.02, 0.0, -0.01])
    tau_prev = np.array([30.0, 10.0, -5.0, 4.0, -2.0])
    raw.reset(nu_prev, tau_prev)
    eta = np.array([0.2, 5.5, 0.1, 0.05, 0.2])
    nu = np.array([0.15, 0.02, 0.0, 0.0, -0.02])
    vc = np.array([0.1, 0.05, 0.0])
    ref = spiral(0.5 * np.arange(1, 41) + 5.0)
    raw.fill(eta, nu, ref, vc)
    outer, loop_o = raw.build_outer(), raw.loop("outer")
    sol_o = solve_qp(outer["H"], outer["f"], outer["A"], outer["b"], outer["lb"], outer["ub"])
    assert sol_o.status == "optimal"
    z = sol_o.x
    du = z.reshape(loop_o["nc"], 5) * loop_o["du"]
    y = outer_predict(eta, nu_prev, du, ref, mode, 0.5)
    yref = ref.copy()
    yref[:, 4] = eta[4] + np.cumsum(wrap(np.diff(np.concatenate([[eta[4]], ref[:, 4]]))))
    qd = np.tile(loop_o["q"], 40).reshape(40, 5)
    qd[-1] += loop_o["qt"]
    j_outer = np.sum(qd * (y - yref) ** 2) + np.sum(loop_o["r"] * du**2)
    plan = nu_prev + np.cumsum(du, axis=0)

    inner, loop_i = raw.build_inner(plan[0], plan), raw.loop("inner")
    sol_i = solve_qp(inner["H"], inner["f"], inner["A"], inner["b"], inner["lb"], inner["ub"])
    assert sol_i.status == "optimal"
    dtau = sol_i.x[:-1].reshape(loop_i["nc"], 5) * loop_i["du"]

    out = raw.ffi.new("auvmpc_output_t *")
    assert raw.lib.auvmpc_controller_step(raw.ctl, raw.inp, out) == 0
    np.testing.assert_allclose([float(x) for x in out.nu_cmd], plan[0], atol=1e-9)
    np.testing.assert_allclose([float(x) for x in out.tau], tau_prev + dtau[0], atol=1e-7)
    assert float(out.outer.cost) == pytest.approx(j_outer, rel=1e-8)
    lin, g, targets = inner_schedule(eta, nu, ref, vc, plan[0], plan, mode, loop_o["nc"], 40)
    y = inner_predict(nu - current_body(eta, vc), tau_prev, dtau, lin, g, 0.5)
    qd = np.tile(loop_i["q"], 40).reshape(40, 5)
    qd[-1] += loop_i["qt"]
    slack = sol_i.x[-1]
    j_inner = (np.sum(qd * (y - targets) ** 2) + np.sum(loop_i["r"] * dtau**2)
               + loop_i["l1"] * slack + 0.5 * loop_i["l2"] * slack**2)
    assert float(out.inner.slack) == pytest.approx(slack, abs=1e-12)
    assert float(out.inner.cost) == pytest.approx(j_inner, rel=1e-8)
