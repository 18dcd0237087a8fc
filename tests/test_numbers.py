"""Every number in README.md and docs/results*.md is found in the artifact it cites
(tests/traceability.py has the rules): a hand-edited or stale number fails here."""

from __future__ import annotations

import pytest

from tests.traceability import ROOT, always_sources, check_doc, matches

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("results*.md")),
        ROOT / "docs" / "distributed.md", ROOT / "docs" / "culdesac.md",
        ROOT / "docs" / "first-hour.md"]


@pytest.fixture(scope="module")
def always():
    return always_sources()


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_number_is_in_its_artifact(doc, always):
    findings = check_doc(doc, always)
    assert not findings, "\n".join(map(str, findings[:40])) + (
        f"\n... and {len(findings) - 40} more" if len(findings) > 40 else "")


def test_matching_is_at_the_printed_precision():
    assert matches("57.9", {57.94})
    assert matches("57.9", {57.86})
    assert not matches("57.9", {57.96})
    assert matches("76", {0.762})  # a percentage of a fraction
    assert matches("1,000", {1000.0})
    assert not matches("554", {731.3})
    assert matches("-0.5", {-0.5})


def test_a_changed_number_is_caught(tmp_path, always):
    art = tmp_path / "a.json"
    art.write_text('{"artifact": "x", "provenance": {}, "raw": {"rate": 3.4173}}')
    rel = art.relative_to(ROOT) if art.is_relative_to(ROOT) else None
    src = str(rel) if rel else str(art)
    doc = tmp_path / "d.md"
    doc.write_text(f"<!-- artifacts: {src} -->\nThe kernel ran 3.42 M robot-steps/s.\n")
    assert check_doc(doc, {"none": set()}, {src: {3.4173}}) == []
    doc.write_text(f"<!-- artifacts: {src} -->\nThe kernel ran 3.52 M robot-steps/s.\n")
    found = check_doc(doc, {"none": set()}, {src: {3.4173}})
    assert [f.number for f in found] == ["3.52"]


def test_references_code_and_links_are_not_measurements(tmp_path):
    doc = tmp_path / "d.md"
    doc.write_text("## Table 5.13 and Figs 8.12-8.17 (§9.3, issue 12)\n"
                   "Run `daedalus batch --runs 50` on 2026-12-16, commit d1dd9af, "
                   "see [the plot](img/fig-5.4.png); a 2-D world.\n"
                   "```\nkernel: 999.9 M/s\n```\n")
    assert check_doc(doc, {"none": set()}) == []
    doc.write_text("## A heading\nWe measured 12.5 ticks/s.\n")
    assert [f.number for f in check_doc(doc, {"none": set()})] == ["12.5"]
