"""The state estimator (auvmpc/estimator.h, docs/estimator.md) through the cffi binding.

* against an independent numpy reference (the host plant's model of auvmpc.plant, dense
  matrices, central differences) on inputs recorded from a closed-loop run: the estimates agree
  to 1e-6 m / 1e-6 m/s (the two Jacobians differ in their finite differences only);
* the gate (a 5 m jump, a 50 m/s velocity, NaN), out-of-order solutions, a restart after a real
  jump, the input ring;
* the nav twins of the paper's scenarios with the estimate, at about twice the measured errors,
  and below the TSMC's with either navigation;
* navigation faults (dropouts, an outlier, 0.3 s latency, a velocity bias): no runaway, back
  under 0.05 m within 30 s of the fault's end.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from auvmpc import navigation as nv
from auvmpc import plant as pl
from auvmpc import scenarios, sil
from auvmpc.native import Estimator

N, NX = 5, 13


# ----------------------------------------------------------------- numpy reference


class RefEstimator:
    """The filter of docs/estimator.md written again in numpy on auvmpc.plant's model."""

    def __init__(self, cfg: dict):
        self.c = cfg
        self.p_ = pl.VehicleParams()
        self.minv = np.linalg.inv(pl.mass_matrix(self.p_))
        self.x = None
        self.P = None
        self.t = 0
        self.inputs: list[tuple[int, np.ndarray]] = []

    def f(self, x, tau):
        eta, nu, cur = x[:5], x[5:10], x[10:]
        j = pl.kinematics_j(eta)
        nuc = pl.current_body(eta, cur)
        nur = nu - nuc
        acc = tau - pl.restoring(self.p_, eta) - (pl.coriolis_matrix(self.p_, nur) + pl.damping_matrix(self.p_, nur)) @ nur
        eta_dot = j @ nu
        st, ct, sp, cp = np.sin(eta[3]), np.cos(eta[3]), np.sin(eta[4]), np.cos(eta[4])
        a, b = cp * cur[0] + sp * cur[1], -sp * cur[0] + cp * cur[1]
        thd, psd = eta_dot[3], eta_dot[4]
        nuc_dot = np.array([-st * thd * a + ct * psd * b - ct * thd * cur[2], -psd * a,
                            ct * thd * a + st * psd * b - st * thd * cur[2], 0, 0])
        return np.concatenate([eta_dot, self.minv @ acc + nuc_dot, np.zeros(3)])

    def tau_at(self, t):
        tau, nxt = np.zeros(5), None
        for ti, ui in self.inputs:
            if ti <= t:
                tau = ui
            else:
                nxt = ti
                break
        return tau, nxt

    def predict(self, x, P, t0, t1):
        step, cov = round(self.c["step_max"] * 1e6), round(self.c["cov_step"] * 1e6)
        t = t0
        while t < t1:
            te = min(t1, t + cov)
            tc = t
            if P is not None:
                tau, _ = self.tau_at(t)
                A = np.zeros((NX, NX))
                for k in range(3, NX):
                    h = 1e-6 * (1 + abs(x[k]))
                    xp, xm = x.copy(), x.copy()
                    xp[k] += h
                    xm[k] -= h
                    A[:, k] = (self.f(xp, tau) - self.f(xm, tau)) / (2 * h)
                F = np.eye(NX) + (te - t) * 1e-6 * A
            while t < te:
                tau, nxt = self.tau_at(t)
                tn = min(te, t + step, nxt if nxt is not None else te)
                h = (tn - t) * 1e-6
                xm = x + 0.5 * h * self.f(x, tau)
                x = x + h * self.f(xm, tau)
                t = tn
            if P is not None:
                dt = (t - tc) * 1e-6
                q = np.concatenate([np.square(self.c["q_eta"]), np.square(self.c["q_nu"]),
                                    np.full(3, self.c["q_current"] ** 2)])
                P = F @ P @ F.T + np.diag(q) * dt
        return x, P

    def measure(self, t, eta, nu):
        z = np.concatenate([eta, nu])
        r = np.square(self.c["nav_sigma"])
        if self.x is None:
            self.x = np.concatenate([z, np.zeros(3)])
            self.P = np.diag(np.concatenate([r, np.full(3, self.c["current_sigma0"] ** 2)]))
            self.t = t
            return
        x, P = self.predict(self.x, self.P, self.t, t)
        for i in range(10):
            y = z[i] - x[i]
            if i in (3, 4):
                y = (y + np.pi) % (2 * np.pi) - np.pi
            k = P[:, i] / (P[i, i] + r[i])
            x = x + k * y
            P = P - np.outer(k, P[i, :])
        self.x, self.P, self.t = x, P, t

    def estimate(self, t):
        return self.predict(self.x, None, self.t, t)[0]


def _recorded_inputs():
    """ODOMETRY-like solutions and the applied tau of 60 s of paper-current-nav (dlmpc with the estimate)."""
    scn = scenarios.load("paper-current-nav")
    r = sil.run(scn, "dlmpc", duration=60.0)
    lg = r.log
    spec = scn.navigation
    navi = spec.realize(len(lg["t"]), scn.seed)
    sols = []
    for i in range(0, len(lg["t"]) - 1, spec.period_steps):
        navi.record(i, lg["eta"][i], lg["nu"][i])
        sols.append((round(lg["t"][i] * 1e6), *navi.seen(i + spec.latency_steps)))
    taus = [(round(t * 1e6), u) for t, u in zip(lg["t_samples"], lg["tau_samples"])]
    return sols, taus


def test_filter_equals_an_independent_numpy_reference() -> None:
    sols, taus = _recorded_inputs()
    est = Estimator("double")
    cfg = est.config
    ref = RefEstimator(cfg)
    worst = np.zeros(3)
    k = 0
    for t, eta, nu in sols:
        while k < len(taus) and taus[k][0] <= t:
            est.input(*taus[k])
            ref.inputs.append((taus[k][0], np.asarray(taus[k][1])))
            k += 1
        est.measure(t, eta, nu)
        ref.measure(t, eta, nu)
        e_eta, e_nu, e_cur = est.estimate(t + 100_000)
        x = ref.estimate(t + 100_000)
        worst = np.maximum(worst, [np.abs(e_eta - x[:5]).max(), np.abs(e_nu - x[5:10]).max(),
                                   np.abs(e_cur - x[10:]).max()])
    assert len(sols) >= 590
    assert est.counts()["fused"] == len(sols) - 1
    assert worst[0] < 1e-6 and worst[1] < 1e-6 and worst[2] < 1e-5, worst
    # and the filter does something: its current has moved from zero towards the told one's size
    assert np.linalg.norm(est.estimate(sols[-1][0])[2]) > 0.05


def _settled(est, t_end=20_000_000, step=100_000):
    eta, nu = np.zeros(5), np.zeros(5)
    for t in range(0, t_end, step):
        est.measure(t, eta, nu)
    return t_end


def test_gate_refuses_outliers_and_counts_them() -> None:
    est = Estimator("double")
    t = _settled(est)
    z = np.zeros(5)
    assert est.measure(t, np.array([5.0, 0, 0, 0, 0]), z) == "rejected_gate"  # a 5 m jump
    assert est.measure(t + 100_000, z, np.array([50.0, 0, 0, 0, 0])) == "rejected_gate"  # 50 m/s
    assert est.measure(t + 200_000, np.array([np.nan, 0, 0, 0, 0]), z) == "rejected_nonfinite"
    assert est.measure(t + 300_000, z, z) == "fused"
    assert est.measure(t + 200_000, z, z) == "rejected_old"  # out of order
    c = est.counts()
    assert (c["rej_gate"], c["rej_nonfinite"], c["rej_old"]) == (2, 1, 1)
    assert np.abs(est.estimate(t + 300_000)[0]).max() < 0.01  # never fed to the estimate
    assert est.innovation().max() < 6.0


def test_a_real_jump_restarts_the_filter_after_reset_after_solutions() -> None:
    est = Estimator("double")
    t = _settled(est)
    jump = np.array([5.0, 0, 0, 0, 0])
    results = [est.measure(t + k * 100_000, jump, np.zeros(5)) for k in range(25)]
    n = est.config["reset_after"]
    assert results[:n] == ["rejected_gate"] * n and results[n] == "started"
    assert all(r == "fused" for r in results[n + 1:])
    assert abs(est.estimate(t + 24 * 100_000)[0][0] - 5.0) < 0.01


def test_a_gap_is_counted_and_predicted_through() -> None:
    est = Estimator("double")
    t = _settled(est)
    est.input(t, np.array([50.0, 0, 0, 0, 0]))  # surge thrust from t on
    eta, nu, _ = est.estimate(t + 3_000_000)
    assert nu[0] > 0.2 and eta[0] > 0.3  # predicted through 3 s without navigation
    assert est.measure(t + 3_000_000, eta, nu) == "fused"
    assert est.counts()["gaps"] == 1


# ------------------------------------------------------------------- closed loop


@pytest.fixture(scope="module")
def twins():
    out = {}
    for name in ("paper-none", "paper-current", "paper-random"):
        scn = scenarios.load(f"{name}-nav")
        out[name] = {
            "dlmpc": sil.run(scn, "dlmpc").metrics["position_error"]["mean"],
            "tsmc_raw": sil.run(scn, "tsmc", estimate=False).metrics["position_error"]["mean"],
            "tsmc_est": sil.run(scn, "tsmc", estimate=True).metrics["position_error"]["mean"],
        }
    return out


# measured (make sil-nav): 0.0114 / 0.0113 / 0.0203 m; the bounds are the targets, about twice those
BOUNDS = {"paper-none": 0.020, "paper-current": 0.020, "paper-random": 0.040}


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_nav_twin_with_the_estimate_beats_tsmc_either_way(twins, name) -> None:
    m = twins[name]
    assert m["dlmpc"] < BOUNDS[name], m
    assert m["dlmpc"] < m["tsmc_raw"] and m["dlmpc"] < m["tsmc_est"], m


class _Faulty(nv.Navigation):
    """The navigation with a fault from t0 to t1: 'dropout' (the last solution held), 'outlier'
    (5 m north, one solution), 'bias' (2 cm/s on u and v)."""

    def __init__(self, base: nv.Navigation, kind: str, t0: int, t1: int):
        super().__init__(base.spec, base.noise)
        self.kind, self.t0, self.t1 = kind, t0, t1
        self._held = None

    def seen(self, i):
        eta, nu = super().seen(i)
        if self.t0 <= i < self.t1:
            if self.kind == "dropout":
                if self._held is None:
                    self._held = (eta, nu)
                return self._held[0].copy(), self._held[1].copy()
            if self.kind == "outlier":
                eta[0] += 5.0
            if self.kind == "bias":
                nu[:2] += 0.02
        return eta, nu


class _FaultySpec:
    def __init__(self, spec, kind, t0, t1):
        self.spec, self.kind, self.t0, self.t1 = spec, kind, t0, t1
        self.sigma, self.period_steps, self.latency_steps = spec.sigma, spec.period_steps, spec.latency_steps

    def realize(self, n_steps, seed):
        return _Faulty(self.spec.realize(n_steps, seed), self.kind, self.t0, self.t1)


@pytest.mark.parametrize("kind,length", [("dropout", 0.5), ("dropout", 3.0), ("outlier", 0.1), ("bias", 30.0),
                                         ("latency", 0.0)])
def test_navigation_faults_no_runaway_and_recovery(kind, length) -> None:
    scn = scenarios.load("paper-current-nav")
    dt = scn.dt
    spec = scn.navigation
    t0 = 60.0
    if kind == "latency":
        spec = nv.NavigationSpec(sigma=spec.sigma, period_steps=spec.period_steps, latency_steps=round(0.3 / dt))
        nav = spec
    else:
        nav = _FaultySpec(spec, kind, round(t0 / dt), round((t0 + length) / dt))
    scn = dataclasses.replace(scn, navigation=nav, duration=120.0)
    r = sil.run(scn, "dlmpc")
    t = r.log["t"]
    e = np.linalg.norm(r.log["eta"][:, :3] - r.log["eta_d"][:, :3], axis=1)
    end = t0 + length
    assert e[t >= 20.0].max() < 0.3, e.max()  # no runaway
    assert e[(t >= end + 30.0)].max() < 0.05


# ------------------------------------------------- the C test's fixture (tests/c/est_fixture.h)

FIXTURE = __import__("pathlib").Path(__file__).resolve().parents[1] / "c" / "est_fixture.h"
FIXTURE_SOLUTIONS = 150  # 15 s of 10 Hz solutions


def _fixture_reference(sols, taus, cfg) -> list[np.ndarray]:
    ref = RefEstimator(cfg)
    out, k = [], 0
    for t, eta, nu in sols:
        while k < len(taus) and taus[k][0] <= t:
            ref.inputs.append((taus[k][0], np.asarray(taus[k][1])))
            k += 1
        ref.measure(t, eta, nu)
        out.append(ref.estimate(t + 100_000))
    return out


def _fmt(v) -> str:
    return ", ".join(repr(float(x)) for x in v)


def fixture_text(sols, taus, cfg) -> str:
    """The header of recorded inputs and the numpy reference's estimates (make the C test's data)."""
    est = _fixture_reference(sols, taus, cfg)
    lines = ["/* Generated by tests/python/test_estimator.py (write_fixture): recorded navigation solutions",
             " * and applied tau of paper-current-nav, and the numpy reference filter's estimate 0.1 s after",
             " * each solution (eta, nu, current). Do not edit. */",
             "#define EST_FIX_NS %d" % len(sols), "#define EST_FIX_NT %d" % len(taus),
             "static const long long est_fix_sol_t[EST_FIX_NS] = {%s};" % ", ".join(str(s[0]) for s in sols),
             "static const double est_fix_sol[EST_FIX_NS][10] = {"]
    lines += ["    {%s}," % _fmt(np.concatenate([s[1], s[2]])) for s in sols]
    lines += ["};", "static const long long est_fix_tau_t[EST_FIX_NT] = {%s};" % ", ".join(str(t[0]) for t in taus),
              "static const double est_fix_tau[EST_FIX_NT][5] = {"]
    lines += ["    {%s}," % _fmt(t[1]) for t in taus]
    lines += ["};", "static const double est_fix_ref[EST_FIX_NS][13] = {"]
    lines += ["    {%s}," % _fmt(x) for x in est]
    lines += ["};", ""]
    return "\n".join(lines)


def _parse_fixture(text: str):
    import re

    def arr(name):
        body = re.search(name + r"\[[^=]*= \{(.*?)\};", text, re.S).group(1)
        return [float(x) for x in re.findall(r"[-+0-9.eE]+(?:inf)?", body)]
    st = [int(x) for x in arr("est_fix_sol_t")]
    sv = np.array(arr("est_fix_sol")).reshape(-1, 10)
    tt = [int(x) for x in arr("est_fix_tau_t")]
    tv = np.array(arr("est_fix_tau")).reshape(-1, 5)
    ref = np.array(arr("est_fix_ref")).reshape(-1, 13)
    return [(t, v[:5], v[5:]) for t, v in zip(st, sv)], list(zip(tt, tv)), ref


def write_fixture() -> None:
    sols, taus = _recorded_inputs()
    sols = sols[:FIXTURE_SOLUTIONS]
    taus = [u for u in taus if u[0] <= sols[-1][0]]
    FIXTURE.write_text(fixture_text(sols, taus, Estimator.default_config("double")), encoding="utf-8")


def test_the_c_fixture_holds_the_numpy_reference_of_its_inputs() -> None:
    """tests/c/est_fixture.h's expected estimates are the numpy reference's on its own inputs (with the
    library's default configuration): the C test compares against the reference, not against itself."""
    sols, taus, ref = _parse_fixture(FIXTURE.read_text(encoding="utf-8"))
    assert len(sols) == FIXTURE_SOLUTIONS
    again = np.array(_fixture_reference(sols, taus, Estimator.default_config("double")))
    assert np.allclose(again, ref, rtol=0, atol=1e-12)


if __name__ == "__main__":
    write_fixture()


def test_the_log_carries_estimate_and_navigation_and_the_plot_draws_them(tmp_path) -> None:
    from auvmpc.plots import plot_runs

    r = sil.run(scenarios.load("paper-none-nav"), "dlmpc", duration=40.0)
    lg = r.log
    k = np.searchsorted(lg["t"], lg["t_samples"] - 1e-9)
    truth = lg["eta"][k, :2]
    est = np.linalg.norm(lg["est_eta_samples"][20:, :2] - truth[20:], axis=1)
    nav = np.linalg.norm(lg["nav_eta_samples"][20:, :2] - truth[20:], axis=1)
    assert np.isfinite(est).all() and est.mean() < 0.4 * nav.mean()  # the filter removes most of the noise
    assert r.config["estimator"]["latency"] == pytest.approx(0.1)
    paths = plot_runs([r], tmp_path)
    assert (tmp_path / "paper-none-nav-estimate.png") in paths and (tmp_path / "paper-none-nav-estimate.png").stat().st_size > 0


def test_cli_estimate_switch_gives_the_baseline_the_estimate(tmp_path) -> None:
    import json

    from auvmpc.cli import main

    out = {}
    for flag in ("no", "yes"):
        js = tmp_path / f"{flag}.json"
        assert main(["sil", "--scenario", "paper-none-nav", "--controller", "tsmc", "--duration", "40",
                     "--estimate", flag, "--json", str(js)]) == 0
        out[flag] = json.loads(js.read_text())
    raw, est = (out[f]["metrics"]["position_error"]["mean"] for f in ("no", "yes"))
    assert est < 0.5 * raw
