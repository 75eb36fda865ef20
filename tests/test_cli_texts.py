"""What the commands say: every --help text is free of format leftovers, and the paper's tables of a run
shortened by --stop say how long it was and compare nothing with the paper's whole-mission values."""
from __future__ import annotations

import argparse
import re

import pytest

from satfmu.analysis.paper import run_span, table4, table4b, table5, withheld, reference_values
from satfmu.cli import build_parser
from satfmu.ssp.cases import STUDY_CASES


def _parsers():
    root = build_parser()
    yield "satfmu", root
    for action in root._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, p in action.choices.items():
                yield f"satfmu {name}", p


#: what a help text must not show: an escaped percent sign that argparse did not format (a description
#: is printed as written), a %-placeholder or a str.format field left unfilled, a literal backslash-n
STRAY = re.compile(r"%%|%\([a-z_]+\)|\{[a-z_0-9]*\}|\\n")


@pytest.mark.parametrize("name, parser", list(_parsers()), ids=lambda x: x if isinstance(x, str) else "")
def test_help_texts_have_no_stray_format_characters(name, parser):
    text = parser.format_help()
    assert not STRAY.findall(text), (name, STRAY.findall(text))
    assert parser.description or name == "satfmu", f"{name}: no description"


def _metrics(end_s: float) -> dict:
    """Metrics of every study case as a shortened run would give them (values: the prediction's)."""
    pred = reference_values()["prediction"]["table4"]["ffpd"]
    one = {"end_time_s": end_s, "base_pos_extreme_mm": pred["base_pos_mm"], "base_att_extreme_deg": pred["base_att_deg"],
           "target_pos_extreme_mm": [1.0, 2.0, 3.0], "target_att_extreme_deg": [0.1, 0.2, 0.3]}
    return {c.name: dict(one) for c in STUDY_CASES}


def test_a_shortened_study_is_labelled_with_its_duration_and_compared_with_nothing():
    ref = reference_values()
    span, whole = run_span(_metrics(5.0), 60.0)
    assert (span, whole) == ("the first 5 s of the 60 s mission", False)
    assert run_span(_metrics(60.0), 60.0) == ("the 60 s mission", True)
    blank = withheld(ref)
    paper_values = {f"{v:.4g}" for m in ref["paper"]["table4"].values() for q in m.values() for v in q}
    for table in (table4, table4b, table5):
        text = table(_metrics(5.0), blank, span)
        assert "over the first 5 s of the 60 s mission" in text and "over the 60 s mission" not in text
        cells = {c.strip() for line in text.splitlines() if line.startswith("|") for c in line.split("|")}
        shown = {x.strip() for c in cells for x in c.split(",")}
        assert not (shown & paper_values), (table.__name__, shown & paper_values)
