"""Host-side controller configuration: the weights the SIL runs use unless a
scenario overrides them. docs/results.md explains the choice.

Ts, horizons and constraints are the paper's (the C library's defaults) in
both presets; only the weights and the prediction mode differ.

* ``paper``: the paper's prediction (J frozen at the measurement in the outer
  loop, C and D frozen in the inner loop) and the paper's outer weights taken
  as the weight *matrices* Q = 0.01 I, R = I of the condensed cost (the paper's
  Gamma_y1 = 0.01, Gamma_u1 = 1). Taken literally for the inner loop too, the
  force increments (in N) would cost 10^4 times more than velocity errors (in
  m/s) and the vehicle ends metres off (13 m mean error without disturbance,
  measured), so the inner loop keeps the C library's scaled weights
  (q = 100 on velocities, 1000 on rates; r = 1e-4 on forces, 1e-3 on moments).
* ``ltv``: the linear time-varying prediction with weights tuned on the full
  nonlinear plant: position weight 30, angle weight 10, increment weight 3 on
  linear and 1 on angular velocities (outer); 1000 on every velocity error
  (inner). What matters is the ratio of position to increment weight (q/r = 10):
  100 tracks better without disturbance and with an unknown current, 10 rejects
  the random disturbance better (mean over seeds 1-6: 0.0184 m against 0.0210 m).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

_ONES = [1.0] * 5

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "outer": {"mode": "paper", "q": [0.01] * 5, "r": _ONES},
        "inner": {"mode": "paper"},
    },
    "ltv": {
        "outer": {"mode": "ltv", "q": [30.0, 30.0, 30.0, 10.0, 10.0], "r": [3.0, 3.0, 3.0, 1.0, 1.0]},
        "inner": {"mode": "ltv", "q": [1000.0] * 5},
    },
}
DEFAULT_MODE = "ltv"


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Nested dict merge: values of ``over`` win, tables merge key by key."""
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def settings_for(mode: str | None, scenario_table: Mapping[str, Any]) -> dict[str, Any]:
    """The preset of ``mode`` (None: the default), then the scenario's table on top.

    With an explicit ``mode`` the loops' prediction mode is that one even if the
    scenario's table names another."""
    preset = PRESETS[mode or DEFAULT_MODE]
    out = merge(preset, scenario_table)
    if mode is not None:
        out = merge(out, {"outer": {"mode": mode}, "inner": {"mode": mode}})
    return out
