"""hil_sim's parameter map against the firmware's own table (firmware/app/params.c).

hil_sim.fwview.firmware_parameters writes the host controller's settings into
the firmware's parameters. The names and the settings fields they stand for
come from the table itself, bound through cffi (auvmpc.native._auvmpc_app);
here the binding's table is checked against the firmware build's
(`param_doc --bindings`), and the map against the firmware's own inverse
(auvmpc_params_to_settings, the C that applies a parameter set).
"""

from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path
from typing import Any

import pytest
from auvmpc import scenarios
from auvmpc.native import Controller, struct_to_dict
from auvmpc.scenarios import ScenarioError

from hil_sim.fwview import app_lib, field_paths, firmware_parameters, parameter_table

ROOT = Path(__file__).resolve().parents[2]
PARAM_DOC = ROOT / "build" / "fw" / "param_doc"


def _bindings() -> tuple[int, list[tuple[str, int, int]]]:
    subprocess.run(["make", "-s", "build/fw/param_doc"], cwd=ROOT, check=True, capture_output=True, timeout=300)
    out = subprocess.run([str(PARAM_DOC), "--bindings"], check=True, capture_output=True, text=True).stdout
    lines = out.splitlines()
    size = int(lines[0].split()[1])
    rows = []
    for line in lines[1:]:
        _, name, bind, offset = line.split()
        rows.append((name, int(bind), int(offset)))
    return size, rows


def _get(d: Any, path: tuple) -> Any:
    for key in path:
        d = d[key]
    return d


def _set(d: Any, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        d = d[key]
    d[path[-1]] = value


def test_the_bound_table_is_the_firmware_builds() -> None:
    size, rows = _bindings()
    ffi, lib = app_lib()
    table = parameter_table()
    assert [(d.name, d.bind) for d in table] == [(n, b) for n, b, _ in rows]
    assert ffi.sizeof("auvmpc_settings_t") == size
    paths = field_paths(ffi, ffi.typeof("auvmpc_settings_t"))
    for d, (_, bind, off) in zip(table, rows):
        assert d.path == (paths[off] if bind != lib.AUVMPC_PARAM_BIND_APP else None), d.name


def test_the_firmware_applies_the_map_back_to_the_settings() -> None:
    ffi, lib = app_lib()
    defaults = Controller.default_settings("float")
    settings = Controller.default_settings("float")
    # A distinct value in every real and integer field the table binds, so
    # that a parameter taken from the wrong field shows.
    bound = [d for d in parameter_table() if d.path is not None]
    assert len(bound) > 50
    for k, d in enumerate(bound):
        if d.bind == lib.AUVMPC_PARAM_BIND_REAL:
            _set(settings, d.path, 1000.0 + k)
        elif d.bind == lib.AUVMPC_PARAM_BIND_INT:
            _set(settings, d.path, 2000 + k)
    settings["outer"]["mode"] = "paper"
    settings["inner"]["mode"] = "ltv"
    settings["inner_disc"] = 1
    settings["warm_start"] = not defaults["warm_start"]
    p = firmware_parameters(scenarios.load("paper-current"), settings, defaults, told=True)
    values = ffi.new("auvmpc_params_t *")
    lib.auvmpc_params_defaults(values)
    for name, v in p.items():
        idx = lib.auvmpc_params_find(name.encode())
        assert idx >= 0, f"{name}: not a parameter of the firmware"
        values.value[idx] = v
    out = ffi.new("auvmpc_settings_t *")
    lib.auvmpc_params_to_settings(values, out)  # written even when the combination is refused
    back = struct_to_dict(ffi, out)
    names = {v: k for k, v in ffi.typeof("auvmpc_pred_mode_t").relements.items()}
    for d in bound:
        want, got = _get(settings, d.path), _get(back, d.path)
        if d.path[-1] == "mode":
            got = names[got][len("AUVMPC_PRED_"):].lower()
        assert got == pytest.approx(want), (d.name, d.path)


def test_a_setting_without_a_parameter_is_named() -> None:
    defaults = Controller.default_settings("float")
    settings = Controller.default_settings("float")
    settings["qp"]["primal_tol"] = 2 * defaults["qp"]["primal_tol"]
    scn = scenarios.load("paper-current")
    with pytest.raises(ScenarioError, match=r"qp\.primal_tol = .* has no firmware parameter"):
        firmware_parameters(scn, settings, defaults, told=True)
    with pytest.raises(ScenarioError, match="model overrides"):
        firmware_parameters(dataclasses.replace(scn, controller_vehicle={"mass": 40.0}), defaults, defaults, True)
