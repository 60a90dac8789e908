"""Build the cffi (API mode) extension modules of the core library.

One module per precision, ``_auvmpc_double`` and ``_auvmpc_float``, each
compiled from the very sources of ``firmware/src`` that go into the firmware.
The cdef is not written by hand: the public headers are run through the C
preprocessor (with empty stand-ins for the three standard headers they use,
whose types cffi knows natively), so the binding cannot drift from them.

Run from the repository root: ``python host/auvmpc/native/build_ffi.py``.
"""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import sys

import cffi

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
INCLUDE = os.path.join(ROOT, "firmware", "include")
FAKEINC = os.path.join(ROOT, "tools", "fakeinc")
UMBRELLA = os.path.join(INCLUDE, "auvmpc", "auvmpc.h")
# Bound beside the umbrella: the reference trajectories (not part of the controller's API).
EXTRA_HEADERS = ["auvmpc/reference.h"]
SOURCE_INCLUDES = "".join(f'#include "{h}"\n' for h in ["auvmpc/auvmpc.h", *EXTRA_HEADERS])
OUT_DIR = os.path.dirname(os.path.abspath(__file__))
TMP_ROOT = os.path.join(ROOT, "build", "cffi")

PRECISIONS = {"double": [], "float": ["-DAUVMPC_SINGLE_PRECISION"]}


def cdef_from_headers(defines: list[str]) -> str:
    """Preprocess the umbrella header into declarations cffi can parse."""
    cmd = ["gcc", "-E", "-P", "-nostdinc", "-I", FAKEINC, "-I", INCLUDE, *defines, "-x", "c", "-"]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, input=SOURCE_INCLUDES).stdout
    return text


def build(precision: str) -> str:
    defines = PRECISIONS[precision]
    ffi = cffi.FFI()
    ffi.cdef(cdef_from_headers(defines))
    sources = sorted(glob.glob(os.path.join(ROOT, "firmware", "src", "*.c")))
    module = f"_auvmpc_{precision}"
    ffi.set_source(
        f"auvmpc.native.{module}",
        SOURCE_INCLUDES,
        sources=sources,
        include_dirs=[INCLUDE, os.path.join(ROOT, "firmware", "src")],
        define_macros=[(d[2:], None) for d in defines],
        extra_compile_args=["-std=c99", "-O2", "-fno-fast-math"],
        libraries=["m"],
    )
    tmpdir = os.path.join(TMP_ROOT, precision)
    os.makedirs(tmpdir, exist_ok=True)
    built = ffi.compile(tmpdir=tmpdir, verbose=False)
    for old in glob.glob(os.path.join(OUT_DIR, module + ".*")):
        os.remove(old)
    target = os.path.join(OUT_DIR, os.path.basename(built))
    shutil.copy2(built, target)
    return target


def main() -> int:
    for precision in PRECISIONS:
        print(f"native: built {os.path.relpath(build(precision), ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
