"""`make sitl` from a fresh clone builds everything the SITL imports.

The SITL's plant runs in process through the core's cffi binding (both
precisions); without it `python -m hil_sim sitl` ends in an ImportError
("the float build of the core library is missing"). In a copy of the build
files with no build/ (the Debian packages and the venv taken as present),
`make -n sitl` must build the binding before it starts the SITL."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COPY = ["Makefile", "mk", "firmware", "tests/c", "tests/app", "tools", "bench", "host/auvmpc/native/build_ffi.py",
        "requirements.txt", "requirements-dev.txt", "pyproject.toml"]


def test_make_sitl_builds_the_binding_before_it_starts(tmp_path: Path) -> None:
    for rel in COPY:
        src = ROOT / rel
        if src.is_dir():
            shutil.copytree(src, tmp_path / rel, ignore=shutil.ignore_patterns("__pycache__", "*.so", "_auvmpc_*.c"))
        else:
            (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, tmp_path / rel)
    stamps = tmp_path / "build" / "stamps"
    stamps.mkdir(parents=True)
    for stamp in ("sysdeps", "venv"):
        (stamps / stamp).touch()
    out = subprocess.run(["make", "-n", "-C", str(tmp_path), f"PY={sys.executable}", "sitl"], capture_output=True,
                         text=True, check=True, timeout=300).stdout
    lines = out.splitlines()
    start = [i for i, line in enumerate(lines) if "-m hil_sim sitl" in line]
    ffi = [i for i, line in enumerate(lines) if "build_ffi.py" in line]
    fw = [i for i, line in enumerate(lines) if "build/posix/auvmpc-fw" in line and " -o " in line]
    assert start, out[-2000:]
    assert ffi and ffi[0] < start[0], "make sitl does not build the cffi binding (make native) before the SITL"
    assert "native-float/libauvmpc.a" in out and "native-double/libauvmpc.a" in out
    assert fw and fw[0] < start[0], "make sitl does not build the POSIX firmware"
