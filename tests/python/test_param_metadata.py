"""Parameter metadata in ArduPilot's formats (build/fw/apm.pdef.xml and .json,
`make fw-params-meta`, generated from firmware/app/params.c): every parameter
of the table with its range and unit, read by MAVProxy's own metadata reader
(MAVProxy.modules.lib.param_help, what `param help` uses) and as the JSON
Cockpit loads."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
XML = REPO / "build" / "fw" / "apm.pdef.xml"
JSON = REPO / "build" / "fw" / "apm.pdef.json"


@pytest.fixture(scope="module")
def table() -> dict[str, tuple[str, str]]:
    """The parameter table as the firmware's doc tool prints it: name -> (min, max)."""
    subprocess.run(["make", "-s", "fw-params-meta"], cwd=REPO, check=True, capture_output=True)
    rows = {}
    for line in (REPO / "docs" / "parameters.md").read_text().splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) > 8 and cells[2].startswith("`"):
            rows[cells[2].strip("`")] = (cells[5], cells[6], cells[7])
    assert len(rows) > 100
    return rows


def test_mavproxy_reads_every_parameter(table: dict) -> None:
    from MAVProxy.modules.lib.param_help import ParamHelp
    helper = ParamHelp()
    helper.param_use_xml_filepath(str(XML))
    tree = helper.param_help_tree()
    assert tree is not None and set(tree) == set(table)
    for name, (lo, hi, unit) in table.items():
        fields = {f.get("name"): str(f) for f in getattr(tree[name], "field", [])}
        assert [float(v) for v in fields["Range"].split()] == pytest.approx([float(lo), float(hi)], rel=1e-6), name
        assert fields.get("Units", "") == unit, name
        assert tree[name].get("documentation")
    values = helper.get_Values_from_help(tree["MPC_USE_CUR"])
    assert [(int(v.get("code")), str(v)) for v in values] == [(0, "Disabled"), (1, "Enabled")]


def test_json_has_every_parameter(table: dict) -> None:
    meta = json.loads(JSON.read_text())["ArduSub"]
    assert set(meta) == set(table)
    for name, (lo, hi, unit) in table.items():
        m = meta[name]
        assert float(m["Range"]["low"]) == pytest.approx(float(lo), rel=1e-6)
        assert float(m["Range"]["high"]) == pytest.approx(float(hi), rel=1e-6)
        assert m.get("Units", "") == unit and m["Description"]
