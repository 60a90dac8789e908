"""Host-side controller configuration: the weights the SIL runs use unless a
scenario overrides them. docs/results.md explains the choice.

Ts, horizons and constraints are the paper's (the C library's defaults) in
both presets; the weights, the prediction mode and the current's forecast and estimate differ.

* ``paper``: the paper's prediction (J frozen at the measurement in the outer
  loop, C and D frozen in the inner loop) and the paper's outer weights taken
  as the weight *matrices* Q = 0.01 I, R = I of the condensed cost (the paper's
  Gamma_y1 = 0.01, Gamma_u1 = 1). Taken literally for the inner loop too, the
  force increments (in N) would cost 10^4 times more than velocity errors (in
  m/s) and the vehicle ends metres off (13 m mean error without disturbance,
  measured), so the inner loop keeps the C library's scaled weights
  (q = 100 on velocities, 1000 on rates; r = 1e-4 on forces, 1e-3 on moments).
* ``ltv``: both loops linearised along predictions, with weights tuned on
  the full nonlinear plant. The outer loop's kinematics along the attitude
  the previous step's plan flies, shifted one step, from the measured
  attitude (``"rti"``: right far from the reference too, where the
  reference's attitude is not the vehicle's); the inner loop's C, D along
  the velocity plan and its current frame and g along the same attitudes;
  the trapezoidal (Tustin) inner model (``inner_disc = 1``), stable at
  every speed (the Euler model's prediction grows without bound above
  0.9 m/s and its Hessian becomes numerically singular: docs/mpc.md).
  Position weight 30, angle weight 10, increment weight 3 on linear and 1 on
  angular velocities (outer); 600 on the linear and 1000 on the angular
  velocity errors (inner: 200 let a fast sideways transient's Munk moment
  spin the vehicle off its heading under the RTI prediction); and a forecast of the told current over the
  inner horizon: ``current_persistence = "auto"`` is resolved by
  ``sil.controller_config`` from the scenario's disturbance model (0 for the
  paper's draw per sample, exp(-Ts/T) for a Gauss-Markov current, 1 for a
  constant one, where the forecast changes nothing), decaying to the running
  mean of the last 600 told currents. Outer: what matters is the ratio of
  position to increment weight (q/r = 10). Inner: with the current held over
  the horizon, stiff inner weights made the 50 N per sample increment bound
  bind more under the random disturbance and 150 was best; with the forecast
  600 is. Not told, the inner loop estimates the current from its one-step
  prediction error with gain 0.03 per step (offset-free): under the constant
  current the error drops from 0.046 to 0.0021 m; a larger gain follows the
  paper's random draws and gets worse (docs/mpc.md, "Current estimate").
  The outer loop's reference-velocity feedforward (``outer_feedforward``): its
  moves are deviations from the reference's body-velocity profile, so a held
  move follows the reference's speed changes (the lawnmower survey's
  deceleration ramps: 0.92 -> 0.020 m worst error; nothing changes on a
  spiral; docs/mpc.md, "Reference-velocity feedforward"); the paper preset
  leaves it off (paper mode ignores it anyway).
  The same preset is the C library's and the firmware's default for the
  model, the prediction modes and the feedforward (MPC_I_DISC = 1,
  MPC_O_PRED = 2, MPC_O_FF = 1); it costs the Cortex-M4F 247 000 instructions
  per control step (median, PIL), within the 250 000 budget. docs/results.md
  lists what was tried.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

_ONES = [1.0] * 5
AUTO = "auto"  # current_persistence: taken from the scenario's disturbance model (sil.controller_config)

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "outer": {"mode": "paper", "q": [0.01] * 5, "r": _ONES},
        "inner": {"mode": "paper"},
        "inner_disc": 0,  # the paper's explicit Euler model, eq. (32)
        "outer_feedforward": False,  # (ignored in paper mode anyway)
    },
    "ltv": {
        "outer": {"mode": "rti", "q": [30.0, 30.0, 30.0, 10.0, 10.0], "r": [3.0, 3.0, 3.0, 1.0, 1.0]},
        "inner": {"mode": "ltv", "q": [600.0, 600.0, 600.0, 1000.0, 1000.0]},
        "inner_disc": 1,
        "outer_feedforward": True,
        "current_persistence": AUTO,
        "current_mean_window": 600,
        "current_estimate_gain": 0.03,
    },
}
DEFAULT_MODE = "ltv"
#: The loops' prediction modes (auvmpc_pred_mode_t names) of each preset: ``ltv``
#: linearises both loops along predictions, the outer one along the attitude the
#: previous plan flies from the measured attitude ("rti", docs/mpc.md).
PRESET_LOOP_MODES: dict[str, dict[str, str]] = {
    "paper": {"outer": "paper", "inner": "paper"},
    "ltv": {"outer": "rti", "inner": "ltv"},
}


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

    With an explicit ``mode`` the loops' prediction modes are that preset's
    (PRESET_LOOP_MODES) even if the scenario's table names others."""
    preset = PRESETS[mode or DEFAULT_MODE]
    out = merge(preset, scenario_table)
    if mode is not None:
        loops = PRESET_LOOP_MODES[mode]
        out = merge(out, {"outer": {"mode": loops["outer"]}, "inner": {"mode": loops["inner"]}})
    return out
