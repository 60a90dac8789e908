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
  linear and 1 on angular velocities (outer); 150 on the linear and 200 on the
  angular velocity errors (inner). Outer: what matters is the ratio of position
  to increment weight (q/r = 10): 100 tracks better without disturbance and
  with an unknown current; 3 (r = 10) rejects the random disturbance 3 %
  better but raises the error under an unknown current by a fifth and weakens
  the conventional-MPC baseline, which shares these outer weights. Inner:
  with 1000 on every velocity (the earlier preset) the inner loop chases every
  velocity error at once and its 50 N per sample increment bound binds in 14 %
  (surge) and 19 % (sway) of the samples under the random disturbance; with
  150 in 11 % and 17 %, and the mean error (told, seeds 1-10) drops from
  0.0162 to 0.0155 m, for a larger offset under an unknown current (0.054
  against 0.045 m). The trapezoidal inner discretisation (``inner_disc = 1``)
  would reject the random disturbance better still (0.0139 m over seeds 1-10,
  with inner q 200 / 50 and outer r 5) but has no firmware parameter, so a
  preset using it could not run through HIL;
  docs/results.md lists what was tried.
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
        "inner": {"mode": "ltv", "q": [150.0, 150.0, 150.0, 200.0, 200.0]},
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
