"""Host-side controller configuration: the weights the SIL runs use unless a
scenario overrides them (docs/results.md explains the choice).

Ts, horizons and constraints are the paper's and are left to the C library's
defaults; only weights and the prediction mode are set here.
"""

from __future__ import annotations

import copy
from typing import Any, Mapping

#: Overrides of auvmpc_settings_t for ``dlmpc`` (merged under a scenario's [controller.dlmpc]).
DLMPC_SETTINGS: dict[str, Any] = {}

#: Overrides for the ``mpc`` baseline's outer loop (its inner loop is not used).
MPC_SETTINGS: dict[str, Any] = {}


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Nested dict merge: values of ``over`` win, tables merge key by key."""
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def with_mode(settings: Mapping[str, Any], mode: str | None) -> dict[str, Any]:
    """Settings with both loops' prediction mode set (None: unchanged)."""
    if mode is None:
        return dict(settings)
    return merge(settings, {"outer": {"mode": mode}, "inner": {"mode": mode}})
