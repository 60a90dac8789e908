"""The build knows its dependencies: touching a header makes exactly its users out of date.

In a copy of the build files (tmp_path, its own build/), make builds a few
targets for real (a cmocka test, the M4F core library, the cffi binding, an
app test), then a header is touched and `make -q` / `make -n` say what is out
of date: the objects that include the header (through the compiler's .d
files), the libraries, tests and binding that link them, and nothing else.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# What the build reads: make files, sources, the binding's build script.
COPY = ["Makefile", "mk", "firmware", "tests/c", "tests/app", "tools", "bench", "host/auvmpc/native/build_ffi.py",
        "requirements.txt", "requirements-dev.txt", "pyproject.toml"]

TEST_QP = "build/tests/double/test_qp"
M4_QP = "build/obj/arm-float/firmware/src/qp.o"
M4_MODEL = "build/obj/arm-float/firmware/src/model.o"
NATIVE = "build/stamps/native"
APP_TEST = "build/tests/app-double/test_trajectory"
NATIVE_LIBS = ["build/core/native-double/libauvmpc.a", "build/core/native-float/libauvmpc.a"]
TARGETS = [TEST_QP, "build/core/arm-float/libauvmpc.a", NATIVE, APP_TEST]


def _build(tree: Path) -> None:
    """Bring TARGETS up to date. The binding's stamp is touched once its
    prerequisites are built instead of running build_ffi.py (the cffi
    compile costs 20 s and is not what is tested: make's edges are)."""
    _make(tree, "-j2", *[t for t in TARGETS if t != NATIVE], *NATIVE_LIBS)
    if not _up_to_date(tree, NATIVE):
        (tree / NATIVE).touch()


def _make(tree: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = ["make", "-C", str(tree), f"PY={sys.executable}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=check, timeout=900)


def _up_to_date(tree: Path, target: str) -> bool:
    r = _make(tree, "-q", target, check=False)
    assert r.returncode in (0, 1), r.stderr
    return r.returncode == 0


def _touch(path: Path) -> None:
    # Later than anything built so far, whatever the file system's resolution.
    time.sleep(1.1)
    path.touch()


def _compiled(tree: Path, *targets: str) -> set[str]:
    """Objects that `make -n` would compile for the targets."""
    out = _make(tree, "-n", *targets).stdout
    return set(re.findall(r" -c \S+ -o (build/obj/\S+\.o)", out))


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    dst = tmp_path_factory.mktemp("buildgraph")
    for rel in COPY:
        src = ROOT / rel
        if src.is_dir():
            shutil.copytree(src, dst / rel, ignore=shutil.ignore_patterns("__pycache__", "*.so", "_auvmpc_*.c"))
        else:
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / rel)
    # The Debian packages and the venv are there already (this test runs in it).
    stamps = dst / "build" / "stamps"
    stamps.mkdir(parents=True)
    for stamp in ("sysdeps", "venv"):
        (stamps / stamp).touch()
    _build(dst)
    for t in TARGETS:
        assert _up_to_date(dst, t), t
    return dst


def test_touching_linalg_h_rebuilds_its_users_only(tree):
    _touch(tree / "firmware/src/linalg.h")
    assert not _up_to_date(tree, TEST_QP)
    assert not _up_to_date(tree, M4_QP)
    assert not _up_to_date(tree, NATIVE)
    assert _up_to_date(tree, M4_MODEL)  # model.c does not include linalg.h
    # Exactly the objects that include it, in each configuration involved.
    users = {"firmware/src/linalg.o", "firmware/src/linalg_rot.o", "firmware/src/qp.o", "firmware/src/qp_active.o",
             "firmware/src/qp_factor.o", "firmware/src/estimator.o"}
    compiled = _compiled(tree, *TARGETS)
    configs = {"san-double", "arm-float", "native-double", "native-float", "san-fw-double"}
    assert compiled == {f"build/obj/{c}/{u}" for c in configs for u in users}
    _build(tree)
    for t in TARGETS:
        assert _up_to_date(tree, t), t


def test_touching_a_public_header_rebuilds_its_includers(tree):
    _touch(tree / "firmware/include/auvmpc/alloc.h")
    compiled = _compiled(tree, *TARGETS)
    # alloc.h is included by alloc.c and the umbrella header, which the
    # cmocka test of the QP does not use, but the binding's cdef does.
    assert "build/obj/arm-float/firmware/src/alloc.o" in compiled
    assert "build/obj/arm-float/firmware/src/qp.o" not in compiled
    assert "build/obj/san-double/tests/c/test_qp.o" not in compiled
    assert not _up_to_date(tree, NATIVE)
    _build(tree)
    assert _up_to_date(tree, NATIVE)


def test_touching_an_app_header_leaves_the_core_alone(tree):
    _touch(tree / "firmware/app/trajectory.h")
    assert not _up_to_date(tree, APP_TEST)
    compiled = _compiled(tree, *TARGETS)
    assert compiled and all("/firmware/app/" in o or "/tests/app/" in o for o in compiled), compiled
    assert _up_to_date(tree, TEST_QP)
    assert _up_to_date(tree, NATIVE)
    _build(tree)
    assert _up_to_date(tree, APP_TEST)


def test_unlisted_fragments_are_included_after_the_listed_ones(tree):
    frag = tree / "mk" / "zz-probe.mk"
    frag.write_text("probe:\n\t@echo core=$(words $(CORE_SRC)) order=$(MK_ORDER)\n")
    try:
        out = _make(tree, "-s", "probe").stdout
    finally:
        frag.unlink()
    assert re.search(r"core=[1-9]\d* order=core ", out), out
