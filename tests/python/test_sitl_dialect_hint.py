"""The dialect hints of mk/sitl.mk and docs/sitl.md work as written.

Every hint that sets MAVLINK_DIALECT in the environment is run as written
(its variables, nothing else of the caller's MAVLink environment) with a
script that imports pymavlink.mavutil: the dialect it gets must know the
project's messages. `MAVLINK_DIALECT=auvmpc` alone (the old hint) fails:
pymavlink looks in its MAVLink 1 directory unless MAVLINK20 is set."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HINT = re.compile(r"((?:\b[A-Z][A-Z0-9_]*=\S+\s+)*MAVLINK_DIALECT=\w+(?:\s+[A-Z][A-Z0-9_]*=\S+)*)")
PROBE = ("from pymavlink import mavutil; import sys; "
         "sys.exit(0 if hasattr(mavutil.mavlink, 'MAVLINK_MSG_ID_AUVMPC_MPC_STATUS') else 3)")


def _hints() -> list[tuple[str, str]]:
    found = []
    for rel in ("mk/sitl.mk", "docs/sitl.md"):
        for m in HINT.finditer((ROOT / rel).read_text()):
            found.append((rel, m.group(1)))
    return found


def _run_hint(hint: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAVLINK")}
    for word in hint.split():
        k, _, v = word.partition("=")
        env[k] = v
    return subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=120,
                          check=False)


def test_every_environment_hint_gives_the_auvmpc_dialect() -> None:
    subprocess.run(["make", "-s", "--no-print-directory", "sitl-dialect"], cwd=ROOT, check=True,
                   capture_output=True, timeout=600)
    hints = _hints()
    assert any(rel == "mk/sitl.mk" for rel, _ in hints), "mk/sitl.mk has no MAVLINK_DIALECT hint"
    for rel, hint in hints:
        proc = _run_hint(hint)
        assert proc.returncode == 0, f"{rel}: `{hint}` does not give the auvmpc dialect: {proc.stderr[-400:]}"


def test_the_dialect_variable_alone_does_not_work() -> None:
    """What the old hint said: the check above can fail."""
    subprocess.run(["make", "-s", "--no-print-directory", "sitl-dialect"], cwd=ROOT, check=True,
                   capture_output=True, timeout=600)
    assert _run_hint("MAVLINK_DIALECT=auvmpc").returncode != 0
