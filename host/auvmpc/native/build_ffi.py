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

``--app LIB.a`` builds ``_auvmpc_app`` instead: the firmware application's
parameter table (``firmware/app/params.c``, compiled into the module), its
failed-thruster detector (``firmware/app/thruster_health.c``, which SIL runs) and its
ODOMETRY attitude decode (``firmware/app/attitude.h``), in float, linked with
the float core library ``LIB.a``; hil_sim takes the firmware's parameter map
and its view of the navigation from it (hil_sim/fwview.py), not from copies.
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
APP_DIR = os.path.join(ROOT, "firmware", "app")
# The application's attitude decode (static inline in attitude.h) as a function the binding calls:
# returns the quaternion's squared norm, writes pitch, yaw, roll.
APP_SOURCE = """#include "params.h"
#include "attitude.h"
#include "thruster_health.h"
static float auvmpc_app_attitude(const float q[4], float att[3])
{
    const float qn = auvmpc_attitude_norm2(q);
    auvmpc_attitude_decode(q, qn, att);
    return qn;
}
"""
# The allocation's roll row (firmware/app/roll_alloc.c), compiled into the core modules of both
# precisions: the host's thruster chain runs it beside the core allocation.
ROLL_SOURCE = '#include "roll_alloc.h"\n'
APP_CDEF_EXTRA = "float auvmpc_app_attitude(const float q[4], float att[3]);\n"


def cdef_from_headers(defines: list[str], source: str = SOURCE, include: tuple[str, ...] = (),
                      skip_core: bool = False) -> str:
    """Preprocess the binding's headers into declarations cffi can parse (skip_core: without what the
    core's headers declare, for a header added to the core's cdef)."""
    extra = [a for d in include for a in ("-I", d)]
    cmd = ["gcc", "-E", "-P", "-nostdinc", "-I", FAKEINC, *extra, "-I", INCLUDE, *defines, "-x", "c", "-"]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, input=source).stdout
    if skip_core:  # the core's headers first, then the new one's declarations after theirs
        core = subprocess.run(cmd, check=True, capture_output=True, text=True, input=SOURCE).stdout
        both = subprocess.run(cmd, check=True, capture_output=True, text=True, input=SOURCE + source).stdout
        if not both.startswith(core):
            raise SystemExit("build_ffi: the core headers' declarations changed with the added header")
        text = both[len(core):]
    return text


def _compile(ffi: cffi.FFI, module: str, tmpdir: str) -> str:
    os.makedirs(tmpdir, exist_ok=True)
    built = ffi.compile(tmpdir=tmpdir, verbose=False)
    for old in glob.glob(os.path.join(OUT_DIR, module + ".*")):
        os.remove(old)
    target = os.path.join(OUT_DIR, os.path.basename(built))
    shutil.copy2(built, target)
    return target


def build_app(library: str) -> str:
    """Build ``_auvmpc_app`` (float): params.c and the attitude decode, linked with the float core ``library``."""
    if not os.path.isfile(library):
        raise SystemExit(f"build_ffi: {library}: the float core library is missing (run `make native`)")
    defines = PRECISIONS["float"]
    ffi = cffi.FFI()
    ffi.cdef(cdef_from_headers(defines, '#include "params.h"\n#include "thruster_health.h"\n', (APP_DIR,))
             + APP_CDEF_EXTRA)
    ffi.set_source(
        "auvmpc.native._auvmpc_app",
        APP_SOURCE,
        sources=[os.path.join(APP_DIR, "params.c"), os.path.join(APP_DIR, "thruster_health.c")],
        include_dirs=[APP_DIR, INCLUDE],
        define_macros=[(d[2:], None) for d in defines],
        extra_compile_args=["-std=c99", "-O2", "-fno-fast-math"],
        extra_objects=[os.path.abspath(library)],
        libraries=["m"],
    )
    return _compile(ffi, "_auvmpc_app", os.path.join(TMP_ROOT, "app"))


def build(precision: str, library: str) -> str:
    """Build the module of one precision, linked with the core library ``library``."""
    defines = PRECISIONS[precision]
    if not os.path.isfile(library):
        raise SystemExit(f"build_ffi: {library}: the {precision} core library is missing (run `make native`)")
    ffi = cffi.FFI()
    ffi.cdef(cdef_from_headers(defines) + cdef_from_headers(defines, ROLL_SOURCE, (APP_DIR,), skip_core=True))
    module = f"_auvmpc_{precision}"
    ffi.set_source(
        f"auvmpc.native.{module}",
        SOURCE + ROLL_SOURCE,
        sources=[os.path.join(APP_DIR, "roll_alloc.c")],
        include_dirs=[INCLUDE, APP_DIR],
        define_macros=[(d[2:], None) for d in defines],
        extra_compile_args=["-std=c99", "-O2", "-fno-fast-math"],
        extra_objects=[os.path.abspath(library)],
        libraries=["m"],
    )
    return _compile(ffi, module, os.path.join(TMP_ROOT, precision))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lib", action="append", default=[], metavar="PRECISION=LIB",
                        help="core library of a precision (double, float); both are required")
    parser.add_argument("--app", metavar="LIB",
                        help="build the application module (_auvmpc_app) alone, with this float core library")
    args = parser.parse_args(argv)
    if args.app:
        print(f"native: built {os.path.relpath(build_app(args.app), ROOT)}")
        return 0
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
