"""tools/readme_sync.py: README's parameter table is the firmware's own, and a stale one fails the check."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PARAM_DOC = ROOT / "build" / "fw" / "param_doc"
TOOL = ROOT / "tools" / "readme_sync.py"


def run(*args: str) -> subprocess.CompletedProcess:
    subprocess.run(["make", "-s", "build/fw/param_doc"], cwd=ROOT, check=True, capture_output=True, timeout=300)
    return subprocess.run([sys.executable, str(TOOL), "--param-doc", str(PARAM_DOC), *args],
                          capture_output=True, text=True, timeout=60)


def test_readme_holds_every_firmware_parameter() -> None:
    assert run("--check", str(ROOT / "README.md")).returncode == 0
    table = subprocess.run([str(PARAM_DOC)], capture_output=True, text=True, check=True).stdout
    names = [line.split("`")[1] for line in table.splitlines() if line.startswith("| ") and "`" in line]
    readme = (ROOT / "README.md").read_text()
    assert len(names) > 50 and all(f"`{n}`" in readme for n in names)


def test_stale_block_fails_check_then_is_rewritten(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- BEGIN params -->\n| old | table |\n<!-- END params -->\nend\n")
    p = run("--check", str(readme))
    assert p.returncode == 1 and "params" in p.stderr
    assert run(str(readme)).returncode == 0
    text = readme.read_text()
    assert "| old | table |" not in text and "`MPC_TS`" in text and text.endswith("end\n")
    assert run("--check", str(readme)).returncode == 0


def test_missing_markers_are_named(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text("no markers here\n")
    p = run(str(readme))
    assert p.returncode != 0 and "BEGIN params" in p.stderr
