"""Every key of the scenario schema, set to an odd value, through both command lines' main():
1e308, -1e308, NaN, inf, 0, -1, 1e-300, a string, a bool, a list, a table. Each case must end
with exit status 0 (a value that makes sense) or 2 with one line; never a traceback. A key added
to the schema is probed here without being listed.

In process (each case costs milliseconds; an accepted one runs 2 s of simulated time): the
scenario is handed to the command line by replacing auvmpc.scenarios.load, so that everything
after the TOML parser is the real path.
"""

from __future__ import annotations

import copy
import io
import math
import tomllib
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from auvmpc import cli as host_cli
from auvmpc import scenarios
from auvmpc.scenarios import _SCHEMA

from hil_sim import cli as hil_cli

ROOT = Path(__file__).resolve().parents[2]
PAPER = tomllib.loads((ROOT / "host" / "auvmpc" / "scenarios" / "paper-current.toml").read_text())
PAPER.update(duration=2.0, metric_start=1.0)
WAY = {"name": "way", "duration": 2.0, "metric_start": 1.0,
       "trajectory": {"type": "waypoints", "points": [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]], "speed": 0.5}}
STATION = {"name": "st", "duration": 2.0, "metric_start": 1.0,
           "trajectory": {"type": "station", "position": [1.0, 0.0, 0.0]}}
SPIRAL_KEYS = {"trajectory.radius", "trajectory.omega", "trajectory.z_rate", "trajectory.center"}
VALUES: list[Any] = [1e308, -1e308, math.nan, math.inf, 0, 0.0, -1.0, 1e-300, "x", True, [1.0], {"a": 1}]


def _leaves(schema: dict, pre: str = ""):
    for k, v in schema.items():
        key = f"{pre}.{k}" if pre else k
        if isinstance(v, dict):
            yield from _leaves(v, key)
        elif v != "table":  # controller settings tables: the C library's checks (test_cli_inputs)
            yield key, v


def _cases() -> list[tuple[str, dict]]:
    out = []
    for key, kind in _leaves(_SCHEMA):
        if key.startswith("trajectory.") and key != "trajectory.type":
            bases = [("paper", PAPER)] if key in SPIRAL_KEYS else [("way", WAY), ("station", STATION)]
        else:
            bases = [("paper", PAPER)]
        for name, base in bases:
            for v in VALUES:
                val = v
                if isinstance(kind, tuple) and not isinstance(v, (list, dict)):
                    val = [v] + [0.0] * (kind[1] - 1)
                if kind == "points" and not isinstance(v, (list, dict)):
                    val = [[0.0, 0.0, 0.0], [v, 0.0, 0.0]]
                d = copy.deepcopy(base)
                cur = d
                parts = key.split(".")
                for p in parts[:-1]:
                    cur = cur.setdefault(p, {})
                cur[parts[-1]] = val
                out.append((f"{name}:{key}={v!r}", d))
    return out


CASES = _cases()


@pytest.mark.parametrize("which", ["auvmpc sil", "hil_sim --target sil"])
def test_every_key_with_odd_values_gives_exit_0_or_one_line(monkeypatch, which: str) -> None:
    argv = (["sil", "--scenario", "x", "--controller", "dlmpc"] if which == "auvmpc sil"
            else ["--target", "sil", "--scenario", "x"])
    main = host_cli.main if which == "auvmpc sil" else hil_cli.main
    bad = []
    refused = 0
    for label, data in CASES:
        monkeypatch.setattr(scenarios, "load", lambda name, d=data: scenarios.from_dict(copy.deepcopy(d), "probe.toml"))
        err = io.StringIO()
        try:
            with redirect_stderr(err), redirect_stdout(io.StringIO()), np.errstate(all="ignore"):
                rc = main(argv)
        except BaseException as exc:  # noqa: BLE001 - what the probe looks for
            bad.append(f"{label}: {type(exc).__name__}: {exc}")
            continue
        lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
        if rc == 2 and len(lines) == 1 and "probe.toml" in lines[0]:
            refused += 1
        elif rc != 0:
            bad.append(f"{label}: exit {rc}: {lines[-3:]}")
    assert not bad, f"{len(bad)} of {len(CASES)}:\n" + "\n".join(bad[:20])
    assert refused > len(CASES) // 2  # most odd values are refused: the probe does reach the checks
