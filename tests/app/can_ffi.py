"""Test binding of the firmware's CAN code (firmware/app/dronecan.c, dronecan_msg.c, slcan.c).

A cffi extension module in API mode, compiled from the very sources that go
into the firmware and placed in build/tests/can_ffi/. The cdef is the headers
run through the C preprocessor (with empty stand-ins for the standard headers,
whose types cffi knows), so it cannot drift from them.

    python tests/app/can_ffi.py        # build (what `make can-ffi` runs)
    from can_ffi import load; lib, ffi = load()   # build if stale, import
"""

from __future__ import annotations

import glob
import importlib.util
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
APP = os.path.join(ROOT, "firmware", "app")
INCLUDE = os.path.join(ROOT, "firmware", "include")
FAKEINC = os.path.join(ROOT, "tools", "fakeinc")
OUT_DIR = os.path.join(ROOT, "build", "tests", "can_ffi")
MODULE = "_auvmpc_can_test"
# util.c: auvmpc_err_str of config.h, which the app links from the core anyway
SOURCES = [os.path.join(APP, "dronecan.c"), os.path.join(APP, "dronecan_msg.c"), os.path.join(APP, "slcan.c"), os.path.join(ROOT, "firmware", "src", "util.c")]
HEADERS = [os.path.join(APP, "can_frame.h"), os.path.join(APP, "dronecan.h"), os.path.join(APP, "slcan.h"), os.path.join(INCLUDE, "auvmpc", "config.h")]


def _cdef() -> str:
    cmd = ["gcc", "-E", "-P", "-nostdinc", "-I", FAKEINC, "-I", INCLUDE, "-I", APP, os.path.join(APP, "slcan.h")]
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def build() -> str:
    """Compile the module into OUT_DIR and return the path of the .so."""
    import cffi

    ffi = cffi.FFI()
    ffi.cdef(_cdef())
    ffi.set_source(
        MODULE,
        '#include "dronecan.h"\n#include "slcan.h"\n',
        sources=SOURCES,
        include_dirs=[APP, INCLUDE],
        extra_compile_args=["-std=c99", "-O1", "-g", "-fno-fast-math"],
    )
    os.makedirs(OUT_DIR, exist_ok=True)
    return ffi.compile(tmpdir=OUT_DIR, verbose=False)


def _stale(so_path: str | None) -> bool:
    if so_path is None:
        return True
    built = os.path.getmtime(so_path)
    return any(os.path.getmtime(p) > built for p in SOURCES + HEADERS + [__file__])


def load():
    """(lib, ffi) of the test module, rebuilt first when a source is newer."""
    found = sorted(glob.glob(os.path.join(OUT_DIR, MODULE + ".*.so")) + glob.glob(os.path.join(OUT_DIR, MODULE + ".so")))
    so_path = found[0] if found else None
    if _stale(so_path):
        so_path = build()
    spec = importlib.util.spec_from_file_location(MODULE, so_path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.lib, module.ffi


if __name__ == "__main__":
    print(f"can_ffi: built {os.path.relpath(build(), ROOT)}")
    sys.exit(0)
