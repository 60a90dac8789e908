"""In-process binding of the firmware's C core library (cffi, API mode).

Two builds of the same C sources are loadable side by side: ``"double"`` and
``"float"`` (``AUVMPC_SINGLE_PRECISION``, as on the Cortex-M4F). ``make``
builds them (``make native``); ``load(precision)`` returns the raw
``(ffi, lib)`` pair for callers that need the C API itself.

High-level entry points:

* :func:`solve_qp` -- the firmware's QP solver on numpy data.
* :class:`Controller` -- the double-loop MPC, one ``step`` per sample.
* :func:`build_info` -- the build's compile-time constants (maxima,
  precision, QP infinity, current window, version), asked of the C library
  (``auvmpc_build_info``) rather than copied.

Errors in the caller's data raise :class:`ValueError` naming the argument;
an error code returned by the C library raises :class:`AuvmpcError`, which
carries that code (as python-can's ``CanError`` does).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

PRECISIONS = ("double", "float")
NDOF = 5

_MODULES: dict[str, Any] = {}

# Prediction modes by name: the auvmpc_pred_mode_t enum of mpc.h as the cdef carries it
# (AUVMPC_PRED_LTV -> "ltv"), so that a mode added in C needs no Python copy.
_MODE_PREFIX = "AUVMPC_PRED_"


class AuvmpcError(RuntimeError):
    """An error code returned by the C library.

    Attributes:
        error_code: the ``auvmpc_err_t`` value (negative).
        name: its name, e.g. ``"AUVMPC_ERR_NONFINITE"``.
    """

    def __init__(self, message: str, error_code: int, name: str) -> None:
        super().__init__(f"{message}: {name} ({error_code})")
        self.error_code = error_code
        self.name = name


def load(precision: str = "double") -> tuple[Any, Any]:
    """Return ``(ffi, lib)`` of the build in the given precision.

    Raises:
        ValueError: unknown precision.
        ImportError: the extension is not built (run ``make native``).
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision: expected one of {PRECISIONS}, got {precision!r}")
    mod = _MODULES.get(precision)
    if mod is None:
        try:
            mod = importlib.import_module(f"auvmpc.native._auvmpc_{precision}")
        except ImportError as exc:  # pragma: no cover - depends on the build
            raise ImportError(
                f"the {precision} build of the core library is missing; run `make native` ({exc})"
            ) from exc
        _MODULES[precision] = mod
    return mod.ffi, mod.lib


@dataclass(frozen=True)
class BuildInfo:
    """The constants a build of the core library was compiled with (``auvmpc_build_info``)."""

    version: str
    precision: str
    real_bytes: int
    ndof: int
    np_max: int
    nc_max: int
    soft_steps_max: int
    qp_nv_max: int
    qp_nc_max: int
    current_window_max: int
    qp_inf: float
    eps: float


_BUILD_INFO: dict[str, BuildInfo] = {}


def build_info(precision: str = "double") -> BuildInfo:
    """The compile-time constants of the build in that precision, from the C library itself.

    Raises:
        ValueError: unknown precision.
        ImportError: the extension is not built (run ``make native``).
    """
    info = _BUILD_INFO.get(precision)
    if info is None:
        ffi, lib = load(precision)
        c = ffi.new("auvmpc_build_info_t *")
        lib.auvmpc_build_info(c)
        info = BuildInfo(
            version=ffi.string(lib.auvmpc_version()).decode(),
            precision="float" if int(c.real_bytes) == 4 else "double",
            real_bytes=int(c.real_bytes),
            ndof=int(c.ndof),
            np_max=int(c.np_max),
            nc_max=int(c.nc_max),
            soft_steps_max=int(c.soft_steps_max),
            qp_nv_max=int(c.qp_nv_max),
            qp_nc_max=int(c.qp_nc_max),
            current_window_max=int(c.current_window_max),
            qp_inf=float(c.qp_inf),
            eps=float(c.eps),
        )
        _BUILD_INFO[precision] = info
    return info


def _mode_names(ffi: Any) -> dict[str, int]:
    """Prediction mode name -> value, from the enum in the cdef."""
    elements = ffi.typeof("auvmpc_pred_mode_t").relements
    return {name[len(_MODE_PREFIX):].lower(): int(v) for name, v in elements.items()}


def _check(lib: Any, ffi: Any, err: int, what: str) -> None:
    if err != 0:
        raise AuvmpcError(what, int(err), ffi.string(lib.auvmpc_err_str(err)).decode())


def _as_array(name: str, value, shape: tuple[int, ...] | None = None, allow_inf: bool = False) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected an array of numbers ({exc})") from None
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if allow_inf:
        if np.isnan(arr).any():
            raise ValueError(f"{name}: contains NaN")
    elif not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or Inf")
    return arr


# --------------------------------------------------------------------------- QP


@dataclass
class QPResult:
    """Outcome of :func:`solve_qp`."""

    x: np.ndarray
    status: str
    iterations: int
    objective: float
    active: list[int] = field(default_factory=list)
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0))


def qp_limits(precision: str = "double") -> tuple[int, int]:
    """Compile-time maxima ``(n_max, m_max)`` of the QP in that build."""
    info = build_info(precision)
    return info.qp_nv_max, info.qp_nc_max


def solve_qp(H: Any, f: Any, A: Any = None, b: Any = None, lb: Any = None, ub: Any = None,
             max_iter: int | None = None, precision: str = "double", warm: Any = None) -> QPResult:
    """Solve min 1/2 x'Hx + f'x s.t. A x <= b, lb <= x <= ub with the firmware's solver.

    Args:
        H: (n, n) symmetric positive definite matrix (only its lower triangle is read).
        f: (n,) linear term.
        A, b: (m, n) rows and (m,) right-hand sides; None for none.
        lb, ub: (n,) simple bounds; -inf / +inf (or None) for none.
        max_iter: iteration cap (None: the solver's automatic cap).
        precision: "double" or "float".
        warm: constraint indices to warm start from (bounds 0..2n-1, rows 2n+j).

    Returns:
        QPResult with ``x`` (numpy, float64), ``status`` ("optimal",
        "iteration_limit", "infeasible", "not_convex"), ``iterations``,
        ``objective``, the final active set and its multipliers.

    Raises:
        ValueError: malformed or non-finite data (names the argument), sizes
            above the build's maxima.
        AuvmpcError: an error code from the C solver.
    """
    ffi, lib = load(precision)
    H = _as_array("H", H)
    if H.ndim != 2 or H.shape[0] != H.shape[1] or H.shape[0] < 1:
        raise ValueError(f"H: expected a square (n, n) matrix with n >= 1, got shape {H.shape}")
    n = H.shape[0]
    f = _as_array("f", f, (n,))
    if (A is None) != (b is None):
        raise ValueError("A, b: give both or neither")
    if A is None:
        A = np.zeros((0, n))
        b = np.zeros(0)
    A = _as_array("A", A)
    if A.ndim != 2 or A.shape[1] != n:
        raise ValueError(f"A: expected shape (m, {n}), got {A.shape}")
    m = A.shape[0]
    b = _as_array("b", b, (m,))
    lb = np.full(n, -np.inf) if lb is None else _as_array("lb", lb, (n,), allow_inf=True)
    ub = np.full(n, np.inf) if ub is None else _as_array("ub", ub, (n,), allow_inf=True)
    n_max, m_max = qp_limits(precision)
    if n > n_max:
        raise ValueError(f"H: n = {n} variables exceeds this build's maximum {n_max}")
    if m > m_max:
        raise ValueError(f"A: m = {m} rows exceeds this build's maximum {m_max}")

    prob = ffi.new("auvmpc_qp_problem_t *")
    prob.n = n
    prob.m = m
    dtype = np.float32 if precision == "float" else np.float64
    big = build_info(precision).qp_inf
    _fill(ffi, prob.H, H.astype(dtype).ravel())
    _fill(ffi, prob.f, f.astype(dtype))
    _fill(ffi, prob.lb, np.maximum(lb, -big).astype(dtype))
    _fill(ffi, prob.ub, np.minimum(ub, big).astype(dtype))
    if m:
        _fill(ffi, prob.A, A.astype(dtype).ravel())
        _fill(ffi, prob.b, b.astype(dtype))

    settings = lib.auvmpc_qp_settings_default()
    if max_iter is not None:
        if int(max_iter) < 1:
            raise ValueError(f"max_iter: expected >= 1, got {max_iter}")
        settings.max_iter = int(max_iter)
    settings_p = ffi.new("auvmpc_qp_settings_t *", settings)

    warm_list = [] if warm is None else [int(i) for i in warm]
    warm_c = ffi.new("int16_t[]", max(1, len(warm_list)))
    for i, idx in enumerate(warm_list):
        warm_c[i] = idx
    work = ffi.new("auvmpc_qp_workspace_t *")
    x = ffi.new("auvmpc_real_t[]", n)
    info = ffi.new("auvmpc_qp_info_t *")
    err = lib.auvmpc_qp_solve(prob, settings_p, warm_c if warm_list else ffi.NULL, len(warm_list),
                              work, x, info)
    _check(lib, ffi, err, "auvmpc_qp_solve")
    status = ffi.string(lib.auvmpc_qp_status_str(info.status)).decode()
    k = int(info.n_active)
    return QPResult(
        x=np.frombuffer(ffi.buffer(x), dtype=dtype).astype(np.float64).copy(),
        status=status,
        iterations=int(info.iterations),
        objective=float(info.objective),
        active=[int(info.active[i]) for i in range(k)],
        multipliers=np.array([float(getattr(info, "lambda")[i]) for i in range(k)]),
    )


def _fill(ffi, dest, values: np.ndarray) -> None:
    """Copy a numpy vector into a C array of matching element type."""
    buf = ffi.buffer(dest)
    itemsize = ffi.sizeof(ffi.typeof(dest).item)
    dtype = np.float32 if itemsize == 4 else np.float64
    view = np.frombuffer(buf, dtype=dtype)
    view[: values.size] = values


# --------------------------------------------------------------- struct <-> dict


def _struct_type(ffi: Any, cdata: Any) -> Any:
    """The struct type of a struct or pointer-to-struct cdata."""
    ctype = ffi.typeof(cdata)
    return ctype.item if ctype.kind == "pointer" else ctype


def struct_to_dict(ffi, cdata) -> dict[str, Any]:
    """Convert a C struct (or pointer to one) into nested dicts, lists and numbers."""
    out: dict[str, Any] = {}
    for name, fld in _struct_type(ffi, cdata).fields:
        value = getattr(cdata, name)
        kind = fld.type.kind
        if kind == "struct":
            out[name] = struct_to_dict(ffi, value)
        elif kind == "array":
            is_real = fld.type.item.cname in ("float", "double")
            out[name] = [float(v) if is_real else int(v) for v in value]
        elif kind == "enum":
            out[name] = int(value)
        elif kind == "primitive" and fld.type.cname in ("float", "double"):
            out[name] = float(value)
        else:
            out[name] = value
    return out


def dict_into_struct(ffi, cdata, values: Mapping[str, Any], path: str = "") -> None:
    """Write nested dict values into a C struct, naming the key on error."""
    if not isinstance(values, Mapping):
        raise ValueError(f"{path or 'settings'}: expected a table of keys, got {type(values).__name__}")
    fields = dict(_struct_type(ffi, cdata).fields)
    for key, value in values.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in fields:
            raise ValueError(f"{where}: unknown key (expected one of {sorted(fields)})")
        ftype = fields[key].type
        if ftype.kind == "struct":
            dict_into_struct(ffi, getattr(cdata, key), value, where)
        elif ftype.kind == "array":
            arr = getattr(cdata, key)
            seq = list(value) if not isinstance(value, (str, bytes)) else None
            if seq is None or len(seq) != len(arr):
                raise ValueError(f"{where}: expected a list of {len(arr)} numbers, got {value!r}")
            for i, v in enumerate(seq):
                arr[i] = _scalar(where, v, ftype.item)
        elif key == "mode":
            if isinstance(value, str):
                names = _mode_names(ffi)
                if value not in names:
                    raise ValueError(f"{where}: expected one of {sorted(names)}, got {value!r}")
                value = names[value]
            setattr(cdata, key, _scalar(where, value, ftype))
        else:
            setattr(cdata, key, _scalar(where, value, ftype))


def _scalar(where: str, value: Any, ctype: Any) -> int | bool | float:
    cname = ctype.cname
    if ctype.kind == "enum" or cname in ("int", "int16_t", "uint32_t", "unsigned int", "short"):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{where}: expected an integer, got {value!r}")
        return int(value)
    if cname in ("_Bool", "bool"):
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return bool(value)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


# ------------------------------------------------------------------- controller


@dataclass
class LoopInfo:
    """Report of one loop for one step."""

    status: str
    iterations: int
    cost: float
    n_active: int
    slack: float
    held: bool
    fallback: bool = False  # the QP failed more than hold_max samples in a row: the input ramps to zero
    n_failed: int = 0  # consecutive failed solves up to this one


@dataclass
class StepResult:
    """Outputs of one controller step."""

    tau: np.ndarray
    nu_cmd: np.ndarray
    outer: LoopInfo
    inner: LoopInfo


def _defaults_with(ffi: Any, lib: Any, ctype: str, overrides: Mapping[str, Any] | None = None,
                   path: str = "") -> Any:
    """A new ``ctype`` (``"auvmpc_settings_t"``...) filled by its C default function
    (``auvmpc_settings_default``; the ``_t`` of the type dropped), then the overrides
    written over it (:func:`dict_into_struct`, naming the key on error)."""
    c = ffi.new(f"{ctype} *")
    getattr(lib, ctype[:-2] + "_default")(c)
    if overrides:
        dict_into_struct(ffi, c, overrides, path)
    return c


class _CoreObject:
    """What the in-process objects of the core library share: the build of the
    precision asked for (``ffi``, ``lib``) and the vehicle they model, the C
    library's defaults with ``vehicle``'s fields written over them."""

    def __init__(self, precision: str, vehicle: Mapping[str, Any] | None) -> None:
        self.precision = precision
        self.ffi, self.lib = load(precision)
        self._vehicle = _defaults_with(self.ffi, self.lib, "auvmpc_vehicle_t", vehicle)


def _settings_mode_to_names(d: dict, ffi: Any) -> dict:
    values = {v: k for k, v in _mode_names(ffi).items()}
    for loop in ("outer", "inner"):
        if loop in d and "mode" in d[loop]:
            d[loop]["mode"] = values.get(d[loop]["mode"], d[loop]["mode"])
    return d


class Controller(_CoreObject):
    """The double closed-loop MPC of the core library, in process.

    Args:
        precision: "double" or "float" build.
        settings: nested dict overriding fields of ``auvmpc_settings_t``
            (e.g. ``{"ts": 0.5, "outer": {"np": 40, "mode": "ltv"}}``).
        vehicle: dict overriding fields of ``auvmpc_vehicle_t``.

    Raises:
        ValueError: unknown key or mistyped value (names the key).
        AuvmpcError: the C library rejected the settings (code carried).
    """

    def __init__(self, precision: str = "double", settings: Mapping[str, Any] | None = None,
                 vehicle: Mapping[str, Any] | None = None) -> None:
        super().__init__(precision, vehicle)
        ffi, lib = self.ffi, self.lib
        self._settings = _defaults_with(ffi, lib, "auvmpc_settings_t", settings)
        self._ctl = ffi.new("auvmpc_controller_t *")
        _check(lib, ffi, lib.auvmpc_controller_init(self._ctl, self._vehicle, self._settings),
               "auvmpc_controller_init")
        self._in = ffi.new("auvmpc_input_t *")
        self._out = ffi.new("auvmpc_output_t *")
        self._np = int(self._settings.outer.np)
        self._ref = ffi.new("auvmpc_real_t[]", NDOF * self._np)
        self._dtype = np.float32 if precision == "float" else np.float64

    # -- introspection -------------------------------------------------
    @staticmethod
    def default_settings(precision: str = "double") -> dict[str, Any]:
        """The C library's default settings as a nested dict (mode as a name)."""
        ffi, lib = load(precision)
        return _settings_mode_to_names(struct_to_dict(ffi, _defaults_with(ffi, lib, "auvmpc_settings_t")), ffi)

    @staticmethod
    def default_vehicle(precision: str = "double") -> dict[str, Any]:
        """The C library's default vehicle parameters as a dict."""
        ffi, lib = load(precision)
        return struct_to_dict(ffi, _defaults_with(ffi, lib, "auvmpc_vehicle_t"))

    @property
    def settings(self) -> dict[str, Any]:
        """Settings in force, as a nested dict."""
        return _settings_mode_to_names(struct_to_dict(self.ffi, self._ctl.settings), self.ffi)

    @property
    def np_outer(self) -> int:
        """Rows of reference that ``step`` needs."""
        return self._np

    @property
    def cdata(self) -> Any:
        """The underlying ``auvmpc_controller_t *`` (for tests and benchmarks)."""
        return self._ctl

    # -- operation -----------------------------------------------------
    def reset(self, nu_prev=None, tau_prev=None) -> None:
        """Reset nu(k-1) and tau(k-1) (default zero) and forget warm starts."""
        ffi, lib = self.ffi, self.lib
        nu_c = ffi.NULL if nu_prev is None else ffi.new("auvmpc_real_t[]", list(_as_array("nu_prev", nu_prev, (NDOF,))))
        tau_c = ffi.NULL if tau_prev is None else ffi.new("auvmpc_real_t[]", list(_as_array("tau_prev", tau_prev, (NDOF,))))
        _check(lib, ffi, lib.auvmpc_controller_reset(self._ctl, nu_c, tau_c), "auvmpc_controller_reset")

    def fill_input(self, eta: Any, nu: Any, eta_ref: Any, current_ned: Any = None) -> Any:
        """Validate and copy one step's inputs into the C input struct; returns it."""
        eta = _as_array("eta", eta, (NDOF,))
        nu = _as_array("nu", nu, (NDOF,))
        eta_ref = _as_array("eta_ref", eta_ref, (self._np, NDOF))
        inp = self._in
        for i in range(NDOF):
            inp.eta[i] = float(eta[i])
            inp.nu[i] = float(nu[i])
        if current_ned is None:
            inp.current_known = False
            for i in range(3):
                inp.current_ned[i] = 0.0
        else:
            cur = _as_array("current_ned", current_ned, (3,))
            inp.current_known = True
            for i in range(3):
                inp.current_ned[i] = float(cur[i])
        _fill(self.ffi, self._ref, eta_ref.astype(self._dtype).ravel())
        inp.eta_ref = self._ref
        return inp

    def step(self, eta, nu, eta_ref, current_ned=None) -> StepResult:
        """Run both loops for one sample.

        Args:
            eta, nu: measured pose [x y z theta psi] and body velocity [u v w q r].
            eta_ref: (np_outer, 5) reference for steps k+1 .. k+np_outer.
            current_ned: NED current (3,) when the controller is told it, else None.
        """
        inp = self.fill_input(eta, nu, eta_ref, current_ned)
        _check(self.lib, self.ffi, self.lib.auvmpc_controller_step(self._ctl, inp, self._out),
               "auvmpc_controller_step")
        return self._result()

    def current(self) -> np.ndarray:
        """The NED current the inner loop used at the last step: told, estimated or zero."""
        buf = self.ffi.new("auvmpc_real_t[3]")
        _check(self.lib, self.ffi, self.lib.auvmpc_controller_current(self._ctl, buf), "auvmpc_controller_current")
        return np.array([float(buf[i]) for i in range(3)])

    def step_outer(self, eta, nu, eta_ref, current_ned=None) -> StepResult:
        """Run the outer (kinematic) loop alone; tau is zero, inner not solved."""
        inp = self.fill_input(eta, nu, eta_ref, current_ned)
        _check(self.lib, self.ffi, self.lib.auvmpc_controller_step_outer(self._ctl, inp, self._out),
               "auvmpc_controller_step_outer")
        return self._result()

    def _loop(self, info) -> LoopInfo:
        return LoopInfo(
            status=self.ffi.string(self.lib.auvmpc_qp_status_str(info.status)).decode(),
            iterations=int(info.iterations),
            cost=float(info.cost),
            n_active=int(info.n_active),
            slack=float(info.slack),
            held=bool(info.held),
            fallback=bool(info.fallback),
            n_failed=int(info.n_failed),
        )

    def _result(self) -> StepResult:
        out = self._out
        return StepResult(
            tau=np.array([float(out.tau[i]) for i in range(NDOF)]),
            nu_cmd=np.array([float(out.nu_cmd[i]) for i in range(NDOF)]),
            outer=self._loop(out.outer),
            inner=self._loop(out.inner),
        )


# ------------------------------------------------------------------ estimator

#: auvmpc_est_result_t by value.
EST_RESULTS = ("fused", "started", "rejected_nonfinite", "rejected_gate", "rejected_old")


class Estimator(_CoreObject):
    """The state estimator of the core library (auvmpc/estimator.h, docs/estimator.md), in process.

    Times are integer microseconds (the firmware's control clock). config: dict overriding fields
    of ``auvmpc_est_config_t``; vehicle: dict overriding ``auvmpc_vehicle_t``.

    Raises:
        ValueError: unknown key or mistyped value (names the key).
        AuvmpcError: the C library rejected the configuration (code carried).
    """

    def __init__(self, precision: str = "double", config: Mapping[str, Any] | None = None,
                 vehicle: Mapping[str, Any] | None = None) -> None:
        super().__init__(precision, vehicle)
        ffi, lib = self.ffi, self.lib
        self._cfg = _defaults_with(ffi, lib, "auvmpc_est_config_t", config, "estimator")
        self._e = ffi.new("auvmpc_est_t *")
        _check(lib, ffi, lib.auvmpc_est_init(self._e, self._vehicle, self._cfg), "auvmpc_est_init")
        self._a = ffi.new("auvmpc_real_t[5]")
        self._b = ffi.new("auvmpc_real_t[5]")
        self._c = ffi.new("auvmpc_real_t[3]")

    @staticmethod
    def default_config(precision: str = "double") -> dict[str, Any]:
        """The C library's default configuration as a dict."""
        ffi, lib = load(precision)
        return struct_to_dict(ffi, _defaults_with(ffi, lib, "auvmpc_est_config_t"))

    @property
    def config(self) -> dict[str, Any]:
        return struct_to_dict(self.ffi, self._e.cfg)

    @property
    def cdata(self) -> Any:
        """The underlying ``auvmpc_est_t *``."""
        return self._e

    def reset(self) -> None:
        _check(self.lib, self.ffi, self.lib.auvmpc_est_reset(self._e), "auvmpc_est_reset")

    def input(self, t_us: int, tau: Any) -> None:
        """tau applied from t_us on."""
        self._a[0:5] = [float(v) for v in np.asarray(tau, dtype=float).reshape(NDOF)]
        _check(self.lib, self.ffi, self.lib.auvmpc_est_input(self._e, int(t_us), self._a), "auvmpc_est_input")

    def tell_current(self, current_ned: Any | None) -> None:
        """The told NED current, or None: estimate it."""
        if current_ned is None:
            err = self.lib.auvmpc_est_tell_current(self._e, False, self.ffi.NULL)
        else:
            self._c[0:3] = [float(v) for v in np.asarray(current_ned, dtype=float).reshape(3)]
            err = self.lib.auvmpc_est_tell_current(self._e, True, self._c)
        _check(self.lib, self.ffi, err, "auvmpc_est_tell_current")

    def measure(self, t_us: int, eta: Any, nu: Any) -> str:
        """A solution measured at t_us; returns what was done with it (one of EST_RESULTS)."""
        self._a[0:5] = [float(v) for v in np.asarray(eta, dtype=float).reshape(NDOF)]
        self._b[0:5] = [float(v) for v in np.asarray(nu, dtype=float).reshape(NDOF)]
        return EST_RESULTS[int(self.lib.auvmpc_est_measure(self._e, int(t_us), self._a, self._b))]

    def estimate(self, t_us: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """eta, nu and the NED current predicted to t_us; None before the first solution."""
        err = int(self.lib.auvmpc_est_estimate(self._e, int(t_us), self._a, self._b, self._c))
        if err == int(self.lib.AUVMPC_ERR_STATE):
            return None
        _check(self.lib, self.ffi, err, "auvmpc_est_estimate")
        return (np.array([float(v) for v in self._a]), np.array([float(v) for v in self._b]),
                np.array([float(v) for v in self._c]))

    def counts(self) -> dict[str, int]:
        """The filter's counters (auvmpc_est_counts_t)."""
        return {k: int(v) for k, v in struct_to_dict(self.ffi, self._e.cnt).items()}

    def innovation(self) -> np.ndarray:
        """The last gated or fused solution's innovations, in standard deviations."""
        return np.array([float(v) for v in self._e.innov])

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The filter's state (13) and covariance (13 x 13) at its own time."""
        x = np.array([float(v) for v in self._e.x])
        p = np.array([float(v) for v in self._e.p]).reshape(13, 13)
        return x, p


__all__ = [
    "AuvmpcError",
    "EST_RESULTS",
    "Estimator",
    "BuildInfo",
    "Controller",
    "LoopInfo",
    "QPResult",
    "StepResult",
    "build_info",
    "dict_into_struct",
    "load",
    "qp_limits",
    "solve_qp",
    "struct_to_dict",
]
