"""The docs and the README name no tracker issue numbers: a reader of the
repository has no tracker. Code spans (`udf #0`) and fenced blocks are not
prose and are left out."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TRACKER = re.compile(r"\bissues?\s+(?:no\.?\s*)?#?\d+|(?<![\w&])#\d{1,4}\b|\bPR\s*#?\d+", re.IGNORECASE)


def _prose(text: str) -> str:
    text = re.sub(r"^```.*?^```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.DOTALL | re.MULTILINE)
    return re.sub(r"`[^`\n]*`", "", text)


def tracker_mentions(text: str) -> list[str]:
    return [m.group(0) for m in TRACKER.finditer(_prose(text))]


def test_the_pattern_finds_what_it_must() -> None:
    assert tracker_mentions("as found (issue 13) and in #158, cf. PR 12") == ["issue 13", "#158", "PR 12"]
    assert tracker_mentions("the `udf #0` instruction; C# and &#160;") == []


def test_no_doc_names_a_tracker_number() -> None:
    bad = []
    for p in sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]):
        for n, line in enumerate(_prose(p.read_text()).splitlines(), 1):
            for hit in tracker_mentions(line):
                bad.append(f"{p.relative_to(ROOT)}:{n}: {hit}")
    assert not bad, "tracker numbers in the docs:\n" + "\n".join(bad)
