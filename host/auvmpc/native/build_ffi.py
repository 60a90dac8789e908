"""Build the cffi (API mode) extension modules of the core library.

One module per precision, ``_auvmpc_double`` and ``_auvmpc_float``, each
linked with the core library that make built from the very sources of
``firmware/src`` that go into the firmware (``build/core/native-double`` and
``native-float``, position independent; mk/core.mk), so the core is compiled
once per configuration and make's dependency tracking covers it.
The cdef is not written by hand: the public headers are run through the C
preprocessor (with empty stand-ins for the three standard headers they use,
whose types cffi knows natively), so the binding cannot drift from them.

Run from the repository root (``make native`` does):
``python host/auvmpc/native/build_ffi.py --lib double=LIB.a --lib float=LIB.a``.
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys

import cffi

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
INCLUDE = os.path.join(ROOT, "firmware", "include")
FAKEINC = os.path.join(ROOT, "tools", "fakeinc")
# The binding covers every public header (firmware/include/auvmpc/*.h: the
# umbrella's, the build-info call, any added later), so none is copied here.
HEADERS = sorted(os.path.relpath(h, INCLUDE) for h in glob.glob(os.path.join(INCLUDE, "auvmpc", "*.h")))
SOURCE = "".join(f'#include "{h}"\n' for h in HEADERS)
OUT_DIR = os.path.dirname(os.path.abspath(__file__))
TMP_ROOT = os.path.join(ROOT, "build", "cffi")

PRECISIONS = {"double": [], "float": ["-DAUVMPC_SINGLE_PRECISION"]}


def cdef_from_headers(defines: list[str]) -> str:
    """Preprocess the binding's headers into declarations cffi can parse."""
    cmd = ["gcc", "-E", "-P", "-nostdinc", "-I", FAKEINC, "-I", INCLUDE, *defines, "-x", "c", "-"]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, input=SOURCE).stdout
    return text


def build(precision: str, library: str) -> str:
    """Build the module of one precision, linked with the core library ``library``."""
    defines = PRECISIONS[precision]
    if not os.path.isfile(library):
        raise SystemExit(f"build_ffi: {library}: the {precision} core library is missing (run `make native`)")
    ffi = cffi.FFI()
    ffi.cdef(cdef_from_headers(defines))
    module = f"_auvmpc_{precision}"
    ffi.set_source(
        f"auvmpc.native.{module}",
        SOURCE,
        include_dirs=[INCLUDE],
        define_macros=[(d[2:], None) for d in defines],
        extra_compile_args=["-std=c99", "-O2", "-fno-fast-math"],
        extra_objects=[os.path.abspath(library)],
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lib", action="append", default=[], metavar="PRECISION=LIB",
                        help="core library of a precision (double, float); both are required")
    args = parser.parse_args(argv)
    libs: dict[str, str] = {}
    for item in args.lib:
        precision, sep, path = item.partition("=")
        if not sep or precision not in PRECISIONS:
            parser.error(f"--lib: expected PRECISION=LIB with PRECISION in {sorted(PRECISIONS)}, got {item!r}")
        libs[precision] = path
    missing = sorted(set(PRECISIONS) - set(libs))
    if missing:
        parser.error(f"--lib: missing the {', '.join(missing)} library")
    for precision in PRECISIONS:
        print(f"native: built {os.path.relpath(build(precision, libs[precision]), ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
