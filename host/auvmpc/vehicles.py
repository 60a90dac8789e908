"""Vehicle presets: the C library's table (``firmware/src/vehicles.c``, ``auvmpc/vehicles.h``)
read through the binding, so that the plant, the thrusters and the controllers' model take
one vehicle's numbers from one place (docs/vehicles.md).

``preset(name)`` gives a :class:`Preset`: the 5-DOF model's fields (``auvmpc_vehicle_t``), the
thruster layout and curve, the roll terms of the 6-DOF plant and whether the plant simulates
roll for it. The double build of the library is read (the table's literals are exact there).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .native import load, struct_to_dict

DEFAULT = "paper"


@dataclass(frozen=True)
class Preset:
    """One row of the C table."""

    name: str
    model: dict[str, Any]
    positions: np.ndarray  # 8 x 3, m, body frame from the centre of gravity
    directions: np.ndarray  # 8 x 3, unit thrust directions
    curve: dict[str, Any]
    roll: dict[str, float]
    six_dof: bool


def names() -> list[str]:
    """The presets' names in table order ("paper" first)."""
    ffi, lib = load("double")
    out: list[str] = []
    while lib.auvmpc_vehicle_preset(len(out)) != ffi.NULL:  # the table ends where the lookup gives NULL
        out.append(ffi.string(lib.auvmpc_vehicle_preset(len(out)).name).decode())
    return out


def preset(name: str = DEFAULT) -> Preset:
    """The preset called ``name``.

    Raises:
        ValueError: no preset has that name (the message lists the names).
    """
    ffi, lib = load("double")
    if not isinstance(name, str):
        raise ValueError(f"vehicle: expected a preset name (one of {', '.join(names())}), got {name!r}")  # noqa: TRY004 - the callers report ValueErrors
    idx = int(lib.auvmpc_vehicle_preset_find(name.encode()))
    if idx < 0:
        raise ValueError(f"vehicle = {name!r}: expected one of {', '.join(names())}")
    p = lib.auvmpc_vehicle_preset(idx)
    return Preset(
        name=name,
        model=struct_to_dict(ffi, p.model),
        positions=np.array([[float(p.thr[i].pos[k]) for k in range(3)] for i in range(8)]),
        directions=np.array([[float(p.thr[i].dir[k]) for k in range(3)] for i in range(8)]),
        curve=struct_to_dict(ffi, p.curve),
        roll={k: float(v) for k, v in struct_to_dict(ffi, p.roll).items()},
        six_dof=bool(p.six_dof),
    )


def preset_cdata(lib: Any, name: str) -> Any:
    """The C table's row ``name`` in that binding's precision (``const auvmpc_vehicle_preset_t *``).

    Raises:
        ValueError: no preset has that name.
    """
    idx = int(lib.auvmpc_vehicle_preset_find(str(name).encode()))
    if idx < 0:
        raise ValueError(f"vehicle = {name!r}: expected one of {', '.join(names())}")
    return lib.auvmpc_vehicle_preset(idx)
