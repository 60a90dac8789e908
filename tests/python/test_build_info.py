"""The build-info call (firmware/src/build_info.c) through cffi, against what the library does.

The Python side no longer copies C constants; these tests check that what the
call reports is what the library enforces (the horizon maxima that
auvmpc_settings_check accepts, the QP arrays' sizes, the current window the
settings check accepts) and that the copies' users read it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from auvmpc import controllers
from auvmpc.native import Controller, build_info, load, qp_limits, solve_qp

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_build_info_matches_what_the_library_enforces(precision):
    info = build_info(precision)
    ffi, lib = load(precision)
    assert info.precision == precision
    assert info.real_bytes == ffi.sizeof("auvmpc_real_t")
    assert info.ndof == 5
    # The QP's arrays are sized by the maxima.
    prob = ffi.new("auvmpc_qp_problem_t *")
    assert (len(prob.f), len(prob.b)) == (info.qp_nv_max, info.qp_nc_max) == qp_limits(precision)
    assert info.qp_nv_max == 5 * info.nc_max + 1
    # The settings check accepts the maxima and rejects one more.
    s = ffi.new("auvmpc_settings_t *")
    for loop in ("outer", "inner"):
        lib.auvmpc_settings_default(s)
        getattr(s, loop).np = info.np_max
        getattr(s, loop).nc = info.nc_max
        assert lib.auvmpc_settings_check(s) == lib.AUVMPC_OK
        getattr(s, loop).np = info.np_max + 1
        assert lib.auvmpc_settings_check(s) == lib.AUVMPC_ERR_DIMENSION
        lib.auvmpc_settings_default(s)
        getattr(s, loop).nc = info.nc_max + 1
        getattr(s, loop).np = info.np_max
        assert lib.auvmpc_settings_check(s) == lib.AUVMPC_ERR_DIMENSION
    lib.auvmpc_settings_default(s)
    s.current_mean_window = info.current_window_max
    assert lib.auvmpc_settings_check(s) == lib.AUVMPC_OK
    s.current_mean_window = info.current_window_max + 1
    assert lib.auvmpc_settings_check(s) != lib.AUVMPC_OK
    # QP infinity: the precision's rounding of 1e30; eps that of the scalar type.
    dtype = np.float32 if precision == "float" else np.float64
    assert info.qp_inf == float(dtype(1e30))
    assert info.eps == float(np.finfo(dtype).eps)


def test_version_is_the_package_version():
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert build_info("double").version == build_info("float").version == version


def test_python_users_read_the_library():
    info = build_info("double")
    assert controllers.horizon_limits("double") == (info.np_max, info.nc_max)
    assert controllers.CURRENT_WINDOW_MAX == info.current_window_max
    u_max = Controller.default_settings("double")["inner"]["u_max"]
    assert list(controllers.TAU_MAX) == u_max
    with pytest.raises(AttributeError):
        _ = controllers.NOT_A_CONSTANT
    with pytest.raises(controllers.ConfigError, match=f"1..{info.current_window_max}"):
        controllers.check_current_forecast({"current_mean_window": info.current_window_max + 1})


@pytest.mark.parametrize("precision", ["double", "float"])
def test_infinite_bounds_become_absent(precision):
    # +-inf bounds are clamped to the build's QP infinity, i.e. absent: the
    # unconstrained minimum of 1/2 x'x - x is x = 1.
    res = solve_qp(np.eye(2), [-1.0, -1.0], lb=[-np.inf, -np.inf], ub=[np.inf, np.inf], precision=precision)
    assert res.status == "optimal"
    assert np.allclose(res.x, [1.0, 1.0])
    assert res.active == []
