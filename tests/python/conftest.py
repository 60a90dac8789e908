"""Shared fixtures and the markers of the Python suite.

Markers, assigned here by file name (so that a new test file gets one without
saying so; a module may add its own marks on top):

* ``firmware``: builds or runs the POSIX firmware (test_fw_*, test_sitl*,
  test_fuzz*, test_build_graph).
* ``hil``: hil_sim closed loops against the POSIX firmware (test_hil_*).
* ``pil``: the Cortex-M4F image under QEMU (test_m4_*, test_pil*).
* ``unit``: everything else: in-process tests of the host package, the cffi
  binding and the C code through it (``make test-fast`` runs these alone).

Fixtures: ``posix_fw`` (the POSIX firmware built, session-wide; every
test_fw_* module gets it automatically), ``fw`` (a running firmware on free
ports with its own storage under tmp_path) and ``conn`` (a pymavlink
connection to it that has seen a heartbeat).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

MARKERS = {
    "unit": "in-process tests of the host package and the C core through cffi (make test-fast)",
    "firmware": "builds or runs the POSIX firmware",
    "hil": "hil_sim closed loops against the POSIX firmware",
    "pil": "the Cortex-M4F image under QEMU",
}

# File name prefixes -> marker; the first match wins, the default is "unit".
_BY_PREFIX = (
    ("test_fw_", "firmware"),
    ("test_sitl", "firmware"),
    ("test_fuzz", "firmware"),
    ("test_build_graph", "firmware"),
    ("test_hil_", "hil"),
    ("test_m4_", "pil"),
    ("test_pil", "pil"),
)


def marker_for(filename: str) -> str:
    """The marker a test file gets from its name."""
    for prefix, marker in _BY_PREFIX:
        if filename.startswith(prefix):
            return marker
    return "unit"


def pytest_configure(config: pytest.Config) -> None:
    for name, doc in MARKERS.items():
        config.addinivalue_line("markers", f"{name}: {doc}")
    _serialise_make()


# ------------------------------------------------------------ make, one at a time

_REPO = Path(__file__).resolve().parents[2]


def _serialise_make() -> None:
    """Every ``make`` a test starts waits for the others: the suite runs in parallel
    (pytest-xdist, ``make test``) and tests build shared targets of the work tree
    (the firmware images, the parameter table) on demand. A ``make`` found first on
    PATH takes an exclusive lock (flock) on build/.make.lock and runs the real one;
    its recursive makes (and theirs) see AUVMPC_MAKE_LOCKED and go straight through."""
    import os
    import shutil
    import stat

    if os.environ.get("AUVMPC_MAKE_SHIM"):
        return
    real = shutil.which("make")
    flock = shutil.which("flock")
    if real is None or flock is None:
        return
    shim_dir = _REPO / "build" / "pytest-make"
    shim_dir.mkdir(parents=True, exist_ok=True)
    shim = shim_dir / "make"
    text = (
        "#!/bin/sh\n"
        "# written by tests/python/conftest.py: one make of the test suite at a time\n"
        f'if [ -n "$AUVMPC_MAKE_LOCKED" ]; then exec "{real}" "$@"; fi\n'
        "export AUVMPC_MAKE_LOCKED=1\n"
        f'exec "{flock}" "{_REPO / "build" / ".make.lock"}" "{real}" "$@"\n'
    )
    if not shim.exists() or shim.read_text() != text:
        tmp = shim.with_suffix(f".{os.getpid()}")
        tmp.write_text(text)
        tmp.chmod(tmp.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        tmp.replace(shim)
    os.environ["AUVMPC_MAKE_SHIM"] = str(shim)
    os.environ["PATH"] = f"{shim_dir}{os.pathsep}{os.environ.get('PATH', '')}"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        item.add_marker(getattr(pytest.mark, marker_for(item.path.name)))


# ------------------------------------------------------------ POSIX firmware


@pytest.fixture(scope="session")
def posix_fw() -> Path:
    """The POSIX firmware, built (make posix-fw) once per session."""
    from fw_harness import FW, ensure_built

    ensure_built()
    return FW


@pytest.fixture(autouse=True)
def _posix_fw_for_fw_modules(request: pytest.FixtureRequest) -> None:
    # The test_fw_* modules start the firmware themselves as well as through
    # the fw fixture: build it for every one of them.
    if request.node.path.name.startswith("test_fw_"):
        request.getfixturevalue("posix_fw")


@pytest.fixture
def fw(posix_fw: Path, tmp_path: Path) -> Iterator[Any]:
    """A running POSIX firmware on free ports with its own storage file."""
    from fw_harness import FirmwareProcess

    f = FirmwareProcess(tmp_path / "fw.storage")
    yield f
    f.stop()


@pytest.fixture
def conn(fw: Any) -> Iterator[Any]:
    """A pymavlink connection to ``fw`` that has seen its first heartbeat."""
    from fw_harness import connect

    c = connect(fw)
    yield c
    c.close()
