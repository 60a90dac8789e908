"""tools/coverage.py (make coverage): the unit tests' line coverage with a floor
that can fail. Tried on a small C file compiled with --coverage here."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "coverage.py"

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("gcov") is None,
                                reason="needs gcc and gcov")

SRC = """int half(int x)
{
    if (x > 0) {
        return x / 2;
    }
    x = -x;
    x = x * 3;
    return x;
}
int main(void) { return half(4) == 2 ? 0 : 1; }
"""


def _build(tmp: Path, run: bool) -> subprocess.CompletedProcess[str]:
    (tmp / "src").mkdir(exist_ok=True)
    (tmp / "src" / "a.c").write_text(SRC)
    obj = tmp / "obj" / "src"
    obj.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-O0", "--coverage", "-c", "src/a.c", "-o", str(obj / "a.o")], cwd=tmp, check=True)
    subprocess.run(["gcc", "--coverage", str(obj / "a.o"), "-o", str(tmp / "a.out")], cwd=tmp, check=True)
    if run:
        subprocess.run([str(tmp / "a.out")], cwd=tmp, check=True)
    return subprocess.CompletedProcess([], 0)


def _cov(tmp: Path, floor: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), "--objdir", "obj", "--floor", str(floor), "src/a.c"], cwd=tmp,
                          capture_output=True, text=True, check=False)


def test_the_floor_passes_and_fails_around_the_measured_value(tmp_path: Path) -> None:
    _build(tmp_path, run=True)
    ok = _cov(tmp_path, 50)
    assert ok.returncode == 0, ok.stdout
    line = ok.stdout.strip().splitlines()[-1]
    pct = float(line.split("=")[1].split("%")[0])
    assert 50 < pct < 100  # the negative branch never ran
    assert _cov(tmp_path, pct - 0.1).returncode == 0
    bad = _cov(tmp_path, pct + 0.5)
    assert bad.returncode == 1 and "FAILED" in bad.stdout


def test_a_source_without_data_fails(tmp_path: Path) -> None:
    _build(tmp_path, run=False)  # compiled, never run: no .gcda
    r = _cov(tmp_path, 0)
    assert r.returncode == 1 and "no coverage data" in r.stdout


def test_the_make_floor_is_just_under_a_measured_value() -> None:
    text = (ROOT / "mk" / "matrix.mk").read_text()
    floor = float(text.split("COVERAGE_FLOOR ?=")[1].split()[0])
    assert 50 <= floor < 100
