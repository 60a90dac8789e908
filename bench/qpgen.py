"""Random QPs with a known optimum, and the binary corpus format of bench/qp_harness.c.

A problem is built from its solution: a random SPD Hessian with a chosen
condition number, a point x*, a chosen active set (bounds and general rows)
with positive multipliers, and then f and the right-hand sides derived so that
the KKT conditions hold at x* exactly (in float64). Since H is positive
definite the optimum is unique, so any correct solver must return x*.

Problem dicts use the convention of qp.h: min 1/2 x'Hx + f'x s.t. A x <= b,
lb <= x <= ub (infinite bounds for absent ones).
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np


def random_spd(rng: np.random.Generator, n: int, cond: float) -> np.ndarray:
    """Symmetric positive definite n x n matrix with eigenvalues log-spaced in [1, cond]."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    eig = np.logspace(0.0, np.log10(cond), n) if n > 1 else np.array([1.0])
    rng.shuffle(eig)
    h = (q * eig) @ q.T
    return 0.5 * (h + h.T)


def random_qp(rng: np.random.Generator, n: int, m: int, cond: float,
              active_frac: float | None = None) -> dict:
    """A QP with n variables, m general rows and a known optimum x_star.

    Up to n constraints (bounds and rows mixed) are active at x_star with
    multipliers in [0.1, 2]; the others have slacks in [0.1, 1] or are absent.
    """
    h = random_spd(rng, n, cond)
    x_star = rng.standard_normal(n)
    a = rng.standard_normal((m, n))
    if active_frac is None:
        active_frac = rng.uniform(0.0, 1.0)
    n_act = round(active_frac * min(n, n + m) * rng.uniform(0.3, 1.0))
    # Candidates: bound of variable i (lower or upper) or row j; no variable twice.
    pool = [("row", j) for j in range(m)] + [("bound", i) for i in range(n)]
    order = rng.permutation(len(pool))
    chosen = [pool[k] for k in order[:n_act]]
    lam = rng.uniform(0.1, 2.0, size=len(chosen))
    grad = np.zeros(n)  # sum of lambda * normal (normals of "<=" constraints)
    lb = np.full(n, -np.inf)
    ub = np.full(n, np.inf)
    b = a @ x_star + rng.uniform(0.1, 1.0, size=m)
    active_idx = []
    for (kind, k), lk in zip(chosen, lam):
        if kind == "row":
            b[k] = a[k] @ x_star
            grad += lk * a[k]
            active_idx.append(2 * n + k)
        elif rng.random() < 0.5:
            ub[k] = x_star[k]
            grad[k] += lk
            active_idx.append(n + k)
        else:
            lb[k] = x_star[k]
            grad[k] -= lk
            active_idx.append(k)
    for i in range(n):
        if np.isinf(lb[i]) and rng.random() < 0.7:
            lb[i] = x_star[i] - rng.uniform(0.1, 1.0) if np.isinf(ub[i]) or ub[i] != x_star[i] else lb[i]
        if np.isinf(ub[i]) and rng.random() < 0.7:
            ub[i] = x_star[i] + rng.uniform(0.1, 1.0) if lb[i] != x_star[i] else ub[i]
    f = -h @ x_star - grad
    return {"H": h, "f": f, "A": a, "b": b, "lb": lb, "ub": ub, "x_star": x_star,
            "active": sorted(active_idx), "cond": cond}


def random_corpus(seed: int, count: int, n_range=(5, 40), m_max: int = 200,
                  cond_max: float = 1e6) -> list[dict]:
    """count random QPs: n uniform in n_range, m up to m_max, condition log-uniform in [1, cond_max]."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(n_range[0], n_range[1] + 1))
        m = int(rng.integers(0, m_max + 1))
        cond = float(10.0 ** rng.uniform(0.0, np.log10(cond_max)))
        out.append(random_qp(rng, n, m, cond))
    return out


# ----------------------------------------------------------------- corpus file

QP_INF = 1e30


def write_corpus(path: str | Path, problems: list[dict]) -> None:
    """Write problems in the format read by bench/qp_harness.c (infinite bounds as +-1e30)."""
    with open(path, "wb") as fp:
        fp.write(b"AQPC" + struct.pack("<II", 1, len(problems)))
        for p in problems:
            n = p["H"].shape[0]
            a = np.asarray(p["A"], dtype="<f8").reshape(-1, n)
            fp.write(struct.pack("<ii", n, a.shape[0]))
            parts = (p["H"], p["f"], np.clip(p["lb"], -QP_INF, QP_INF),
                     np.clip(p["ub"], -QP_INF, QP_INF), a, p["b"])
            fp.writelines(np.ascontiguousarray(arr, dtype="<f8").tobytes() for arr in parts)


STATUS_NAMES = {0: "optimal", 1: "iteration_limit", 2: "infeasible", 3: "not_convex", 4: "not_solved"}


def read_results(path: str | Path) -> list[dict]:
    """Read qp_harness results: status name, iterations, seconds (min over repeats), x."""
    data = Path(path).read_bytes()
    if data[:4] != b"AQPR":
        raise ValueError(f"{path}: not a qp_harness result file")
    version, count, real_bytes = struct.unpack_from("<III", data, 4)
    if version != 1:
        raise ValueError(f"{path}: version {version}, expected 1")
    off = 16
    out = []
    for _ in range(count):
        status, iters, n = struct.unpack_from("<iii", data, off)
        off += 12
        (sec,) = struct.unpack_from("<d", data, off)
        off += 8
        x = np.frombuffer(data, dtype="<f8", count=n, offset=off).copy()
        off += 8 * n
        out.append({"status": STATUS_NAMES.get(status, "unknown"), "iterations": iters,
                    "seconds": sec, "x": x, "real_bytes": real_bytes})
    return out


# ---------------------------------------------------------- reference solvers
# The same problem dict handed to independent solvers, each in its own form.

def _finite_bounds(p: dict):
    n = p["H"].shape[0]
    lo = [i for i in range(n) if np.isfinite(p["lb"][i]) and p["lb"][i] > -QP_INF]
    hi = [i for i in range(n) if np.isfinite(p["ub"][i]) and p["ub"][i] < QP_INF]
    return lo, hi


def quadprog_form(p: dict):
    """(G, a, C, b) for quadprog.solve_qp: min 1/2 x'Gx - a'x s.t. C'x >= b."""
    n = p["H"].shape[0]
    lo, hi = _finite_bounds(p)
    eye = np.eye(n)
    c = np.vstack([-np.asarray(p["A"]).reshape(-1, n), eye[lo], -eye[hi]]).T
    b = np.concatenate([-np.asarray(p["b"]), p["lb"][lo], -p["ub"][hi]])
    return np.ascontiguousarray(p["H"]), -np.asarray(p["f"]), np.ascontiguousarray(c), b


def solve_quadprog(p: dict, form=None) -> np.ndarray:
    import quadprog

    g, a, c, b = form if form is not None else quadprog_form(p)
    if c.shape[1] == 0:  # quadprog wants C = None rather than an empty matrix
        return quadprog.solve_qp(g, a)[0]
    return quadprog.solve_qp(g, a, c, b)[0]


def daqp_form(p: dict):
    """(H, f, A, bupper, blower) for daqp.solve: the first n bounds are simple bounds."""
    n = p["H"].shape[0]
    a = np.ascontiguousarray(np.asarray(p["A"], dtype=float).reshape(-1, n))
    m = a.shape[0]
    bu = np.concatenate([np.clip(p["ub"], -QP_INF, QP_INF), p["b"]])
    bl = np.concatenate([np.clip(p["lb"], -QP_INF, QP_INF), np.full(m, -QP_INF)])
    return np.ascontiguousarray(p["H"]), np.asarray(p["f"], dtype=float), a, bu, bl


def solve_daqp(p: dict, form=None, **settings):
    """(x, exitflag) from daqp (settings such as primal_tol passed on); exitflag 1 is optimal."""
    import daqp

    h, f, a, bu, bl = form if form is not None else daqp_form(p)
    x, _fval, flag, _info = daqp.solve(h, f, a, bu, bl, **settings)
    return np.asarray(x), flag


def osqp_form(p: dict):
    from scipy import sparse

    n = p["H"].shape[0]
    a = np.vstack([np.asarray(p["A"]).reshape(-1, n), np.eye(n)])
    m = a.shape[0] - n
    lo = np.concatenate([np.full(m, -np.inf), np.where(p["lb"] <= -QP_INF, -np.inf, p["lb"])])
    hi = np.concatenate([p["b"], np.where(p["ub"] >= QP_INF, np.inf, p["ub"])])
    return sparse.csc_matrix(np.triu(p["H"])), np.asarray(p["f"], dtype=float), sparse.csc_matrix(a), lo, hi


def solve_osqp(p: dict, form=None, eps: float = 1e-6):
    """(x, status string) from OSQP at its given tolerance (setup + solve: a new QP every call)."""
    import osqp

    P, q, a, lo, hi = form if form is not None else osqp_form(p)
    solver = osqp.OSQP()
    solver.setup(P=P, q=q, A=a, l=lo, u=hi, verbose=False, eps_abs=eps, eps_rel=eps, polishing=True)
    res = solver.solve()
    return np.asarray(res.x), str(res.info.status)
