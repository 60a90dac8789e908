"""tools/check_size.py: the size limits of the C sources hold for the
directories make checks (SIZE_CHECK_DIRS), and the checker sees what it must."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "check_size.py"
sys.path.insert(0, str(ROOT / "tools"))

import check_size


def _make_var(name: str) -> str:
    out = subprocess.run(["make", "-s", "--no-print-directory", "-f", "Makefile", "-f", "-", "probe"], cwd=ROOT,
                         input=f"probe:\n\t@echo $({name})\n", capture_output=True, text=True, check=True)
    return out.stdout.strip()


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, check=False)


def _body(n: int) -> str:
    """A function of exactly n lines, name line to closing brace."""
    assert n >= 3
    return "int f(int x)\n{\n" + "    x += 1;\n" * (n - 3) + "}\n"


def test_checked_directories_are_within_the_limits():
    dirs = _make_var("SIZE_CHECK_DIRS").split()
    assert "firmware/src" in dirs
    proc = _run("--file-max", _make_var("SIZE_FILE_MAX"), "--func-max", _make_var("SIZE_FUNC_MAX"),
                *[str(ROOT / d) for d in dirs])
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"check_size: \d+ files, \d+ functions", proc.stdout)


def test_counts_a_function_from_its_name_to_its_closing_brace(tmp_path):
    src = tmp_path / "a.c"
    src.write_text("/* a { comment } with braces */\n"
                   "static const int table[3] = {1, 2, 3};\n"
                   "struct s { int a; };\n"
                   "#define BRACES { }\n"
                   "static int\n" + _body(5) + "\n"
                   "const char *g(void)\n{\n    return \"}}}\";\n}\n")
    fns = check_size.functions(src)
    assert [(f.name, f.line, f.lines) for f in fns] == [("f", 6, 5), ("g", 12, 4)]


def test_a_function_over_the_limit_fails(tmp_path):
    (tmp_path / "ok.c").write_text(_body(100))
    assert _run("--func-max", "100", str(tmp_path)).returncode == 0
    (tmp_path / "long.c").write_text(_body(101))
    proc = _run("--func-max", "100", str(tmp_path))
    assert proc.returncode == 1
    assert "long.c:1: f is 101 lines (limit 100)" in proc.stderr


def test_a_file_over_the_limit_fails(tmp_path):
    (tmp_path / "big.h").write_text("/* line */\n" * 701)
    proc = _run("--file-max", "700", str(tmp_path))
    assert proc.returncode == 1
    assert "big.h: 701 lines (limit 700)" in proc.stderr
    (tmp_path / "big.h").write_text("/* line */\n" * 700)
    assert _run("--file-max", "700", str(tmp_path)).returncode == 0


def test_a_missing_directory_is_an_error(tmp_path):
    proc = _run(str(tmp_path / "nowhere"))
    assert proc.returncode != 0
    assert "no such file or directory" in proc.stderr


@pytest.mark.parametrize("lines", [3, 50])
def test_every_function_of_a_file_is_found(tmp_path, lines):
    src = tmp_path / "many.c"
    src.write_text("\n".join(_body(lines).replace("int f(", f"int f{k}(") for k in range(4)))
    fns = check_size.functions(src)
    assert [f.name for f in fns] == ["f0", "f1", "f2", "f3"]
    assert all(f.lines == lines for f in fns)
