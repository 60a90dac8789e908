"""hil_sim's parameter map checked against the firmware's own table (firmware/app/params.c).

hil_sim.runner.firmware_parameters writes the host controller's settings into
the firmware's parameters by name. The firmware binds each controller
parameter to a field of auvmpc_settings_t by offset; `param_doc --bindings`
prints that binding, and the cffi build gives every field's offset, so the
field each name stands for comes from the C table, not from a copy. Every
bound parameter must be set by the map, from the field the table binds it to.
"""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import pytest
from auvmpc import scenarios
from auvmpc.native import Controller, load

from hil_sim.runner import firmware_parameters

ROOT = Path(__file__).resolve().parents[2]
PARAM_DOC = ROOT / "build" / "fw" / "param_doc"

# auvmpc_param_bind_t (params.h)
BIND_APP, BIND_REAL, BIND_INT, BIND_BOOL, BIND_PRED, BIND_DISC = range(6)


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


def _field_paths(ffi: Any, ctype: Any, base: int = 0, prefix: str = "") -> dict[int, tuple[str | int, ...]]:
    """Offset -> path (keys and indices into the settings dict) of every scalar field."""
    paths: dict[int, tuple[str | int, ...]] = {}
    for name, fld in ctype.fields:
        off = base + fld.offset
        path = (*prefix, name) if prefix else (name,)
        if fld.type.kind == "struct":
            paths.update(_field_paths(ffi, fld.type, off, path))
        elif fld.type.kind == "array":
            step = ffi.sizeof(fld.type.item)
            for i in range(fld.type.length):
                paths[off + i * step] = (*path, i)
        else:
            paths[off] = path
    return paths


def _get(d: Any, path: tuple[str | int, ...]) -> Any:
    for key in path:
        d = d[key]
    return d


def _set(d: Any, path: tuple[str | int, ...], value: Any) -> None:
    for key in path[:-1]:
        d = d[key]
    d[path[-1]] = value


def test_every_bound_parameter_is_mapped_from_its_field() -> None:
    size, rows = _bindings()
    ffi, lib = load("float")
    if ffi.sizeof("auvmpc_settings_t") != size:
        pytest.skip("the firmware's auvmpc_settings_t differs in layout from the float binding's")
    paths = _field_paths(ffi, ffi.typeof("auvmpc_settings_t"))
    defaults = Controller.default_settings("float")
    settings = Controller.default_settings("float")
    # A distinct value in every real and integer field the table binds, so
    # that a parameter taken from the wrong field shows.
    bound = [(name, bind, paths[off]) for name, bind, off in rows if bind != BIND_APP]
    assert len(bound) > 50
    for k, (_, bind, path) in enumerate(bound):
        if bind == BIND_REAL:
            _set(settings, path, 1000.0 + k)
        elif bind == BIND_INT:
            _set(settings, path, 2000 + k)
    settings["outer"]["mode"] = "paper"
    settings["inner"]["mode"] = "ltv"
    scn = scenarios.load("paper-current")
    p = firmware_parameters(scn, settings, defaults, told=True)
    missing = [name for name, _, _ in bound if name not in p]
    assert not missing, f"bound in params.c but not set by hil_sim.runner.firmware_parameters: {missing}"
    for name, bind, path in bound:
        value = _get(settings, path)
        if bind == BIND_PRED:
            value = {"paper": lib.AUVMPC_PRED_PAPER, "ltv": lib.AUVMPC_PRED_LTV}[value]
        elif bind == BIND_DISC:
            value = {"euler": lib.AUVMPC_DISC_EULER, "tustin": lib.AUVMPC_DISC_TUSTIN}.get(value, value)
        elif bind == BIND_BOOL:
            value = 1.0 if value else 0.0
        assert p[name] == pytest.approx(float(value)), (name, ".".join(map(str, path)))
    # And every name the map writes is one of the firmware's parameters.
    names = {name for name, _, _ in rows}
    assert set(p) <= names, sorted(set(p) - names)
