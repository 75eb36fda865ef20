"""The user documents (docs/) and the citations pointing into them.

* no tracked file points at the design folder that users of the repository do not have;
* every "§N" / "§N.M" that names the reference model is a heading of docs/reference-model.md;
* every relative link of README.md and docs/*.md reaches a file of the repository;
* the complete example of docs/campaign.md is accepted by the campaign loader and sets what the
  document says it sets.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
REFERENCE_DOC = DOCS / "reference-model.md"

#: the design folder of the team, outside the repository (spelt in two parts so that this file
#: does not mention it)
FORBIDDEN = ("shared" + "/design", "../" + "shared")
#: the files whose § citations are checked
CITING = (".py", ".c", ".h", ".md", ".json")

SECTION = r"§\s?\d+(?:\.\d+)?"
#: "§8.2", "§6.2 / §6.3", "§6, §8", "§8.2 and §9.5"
CHAIN = rf"{SECTION}(?:\s*(?:,|/|and|or)\s*{SECTION})*"
#: a chain of sections that names the reference model: "docs/reference-model.md §8.2",
#: "reference model (docs/reference-model.md) §6.3", "the reference model's §9.5"
NAMED = re.compile(rf"(?:docs/reference-model\.md|reference[ -]model(?:\.md)?(?:'s)?"
                   rf"(?:\s*\(docs/reference-model\.md\))?)[\s,()\]]*({CHAIN})", re.IGNORECASE)
NUMBER = re.compile(r"§\s?(\d+(?:\.\d+)?)")
HEADING = re.compile(r"^#{1,6}\s+(\d+(?:\.\d+)?)\.?\s", re.MULTILINE)
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def tracked_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files are unknown")
    paths = [ROOT / name for name in out.decode("utf-8").split("\0") if name]
    return [p for p in paths if p.is_file()]       # a tracked file being deleted is not read


def text_of(path: Path) -> str:
    text = path.read_bytes().decode("utf-8", errors="replace")
    return text.replace("\\u00a7", "§") if path.suffix == ".json" else text


def reference_sections() -> set[str]:
    assert REFERENCE_DOC.is_file(), f"{REFERENCE_DOC.relative_to(ROOT)} is missing"
    return set(HEADING.findall(REFERENCE_DOC.read_text()))


def cited_sections(text: str) -> list[str]:
    """The section numbers of every citation in ``text`` that names the reference model."""
    return [n for chain in NAMED.finditer(text) for n in NUMBER.findall(chain.group(1))]


def test_citation_parser_reads_the_forms_in_use():
    text = ("see docs/reference-model.md §8.2; reference model (docs/reference-model.md) §6.3, the "
            "reference model's §8.2 / §9.5 and docs/reference-model.md §6, §8; FMI 2.0.4 §3.2.3 and the "
            "paper §3 are other documents")
    assert cited_sections(text) == ["8.2", "6.3", "8.2", "9.5", "6", "8"]


def test_no_file_points_at_the_design_folder():
    found = [f"{p.relative_to(ROOT)}: {word}" for p in tracked_files()
             if not p.relative_to(ROOT).as_posix().startswith("tests/data/")
             for word in FORBIDDEN if word in text_of(p)]
    assert not found, "files that point outside the repository:\n" + "\n".join(found)


def test_the_reference_model_is_named_by_its_path_in_the_repository():
    """Outside docs/ (whose own links are relative) the reference model is docs/reference-model.md."""
    bare = re.compile(r"(?<!docs/)reference-model\.md")
    found = []
    for p in tracked_files():
        rel = p.relative_to(ROOT).as_posix()
        if rel.startswith(("docs/", "tests/data/")) or rel == "tests/test_docs.py" or p.suffix not in CITING:
            continue      # docs/ links relatively; this file names the document to check it
        found += [f"{rel}: ...{m.string[max(0, m.start() - 30):m.end()]}" for m in bare.finditer(text_of(p))]
    assert not found, "\n".join(found)


def test_every_reference_model_citation_is_a_heading():
    sections = reference_sections()
    for number in ("0", "8.2", "9.5", "11.1", "11.6", "12"):
        assert number in sections, f"docs/reference-model.md has no section {number}"
    missing = []
    for p in tracked_files() + [p for p in DOCS.glob("*.md") if p.is_file()]:
        if p.suffix not in CITING or p.relative_to(ROOT).as_posix().startswith("tests/data/"):
            continue
        text = text_of(p)
        # inside docs/ a bare § is always the reference model's
        numbers = NUMBER.findall(text) if p.parent == DOCS else cited_sections(text)
        missing += [f"{p.relative_to(ROOT)}: §{n}" for n in numbers if n not in sections]
    assert not missing, "citations of sections docs/reference-model.md does not have:\n" + "\n".join(missing)


def test_relative_links_reach_files_of_the_repository():
    broken = []
    for doc in [ROOT / "README.md"] + sorted(DOCS.glob("*.md")):
        for target in LINK.findall(doc.read_text()):
            if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue                                   # a URL or an anchor of the same page
            path = (doc.parent / target.split("#", 1)[0]).resolve()
            if not path.exists() or ROOT.resolve() not in path.parents:
                broken.append(f"{doc.relative_to(ROOT)}: ({target})")
    assert not broken, "links to nothing in the repository:\n" + "\n".join(broken)


# --------------------------------------------------------------------------
# docs/campaign.md: the complete example
# --------------------------------------------------------------------------

def campaign_example(kind: str) -> str:
    text = (DOCS / "campaign.md").read_text()
    section = text.split("## A complete example", 1)[1].split("\n## ", 1)[0]
    return re.search(rf"```{kind}\n(.*?)```", section, re.DOTALL).group(1)


def catalogue() -> dict:
    """Every parameter of the package's plant and controller FMUs, as the campaign loader sees it
    (``component.variable`` -> (SSP type, nominal value)), from the FMUs' variable tables."""
    from satfmu.fmu_src.controller_c_fmu.generate import start_values
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES
    from satfmu.fmu_src.plant_fmu.generate import scalars
    from satfmu.plant import load_parameters

    params = load_parameters()
    ssp_type = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean"}
    out = {f"plant.{s.name}": (ssp_type[s.group.type], s.start) for s in scalars(params)
           if s.group is not None and s.group.causality == "parameter"}
    out.update({f"controller.{v.name}": (v.type, start) for v, start in zip(VARIABLES, start_values(params))
                if v.causality == "parameter"})
    return out


def test_the_campaign_example_is_what_the_document_says(tmp_path):
    from satfmu.analysis.montecarlo import SEED_MAX, Campaign, draw_parameters, resolve

    (tmp_path / "c.json").write_text(campaign_example("json"))
    (tmp_path / "c.toml").write_text(campaign_example("toml"))
    c = Campaign.from_file(tmp_path / "c.json")
    assert (c.runs, c.seed, c.methods, c.stop, c.step, c.master, c.fmi, c.controller) == \
        (200, 7, ("ffpd", "pd"), 60.0, 0.01, "jacobi", 2, "c")
    assert Campaign.from_file(tmp_path / "c.toml").to_dict() == c.to_dict()   # "the same campaign in TOML"

    variables = {v.name: v for v in resolve(c, catalogue())}
    errors = [n for n in variables if n.startswith("controller.model.") and n.endswith(("_error", "]"))]
    assert len(errors) == 24                                            # "24 variables"
    assert variables["controller.model.target.mass_error"].spec.dist == "uniform"     # the later key wins
    assert {variables[n].spec.dist for n in errors} - {"normal"} == {"uniform"}
    assert all(variables[f"controller.sensor.r_std[{k}]"].spec.value == 1e-5 for k in (1, 2, 3))
    assert variables["controller.sensor.seed"].spec.args == {"low": 0, "high": SEED_MAX}   # drawn, not set
    drawn = [n for n, v in variables.items() if v.spec.dist is not None]
    assert not any(n.startswith("controller.sensor.r_std") for n in drawn)   # fixed: not a column

    nominal_T0 = np.array([variables[f"plant.dist.T0[{k}]"].nominal for k in (1, 2, 3)])
    np.testing.assert_allclose(nominal_T0, [0.09, 0.30, 0.57], rtol=1e-15)
    for index in range(20):
        x = draw_parameters(variables.values(), c.seed, index)
        factor = np.array([x[f"plant.dist.T0[{k}]"] for k in (1, 2, 3)]) / nominal_T0
        np.testing.assert_allclose(factor, factor[0], rtol=1e-15)     # one common factor ...
        assert 0.5 <= factor[0] <= 1.5                                # ... in 0.5 .. 1.5
        assert x["controller.sensor.delay"] in (0, 1, 3)
        assert all(abs(x[f"controller.sensor.euler_bias[{k}]"]) <= 2e-5 for k in (1, 2, 3))
        assert -0.2 <= x["controller.model.target.mass_error"] <= 0.2
        assert 20.0 <= x["plant.dist.period"] <= 80.0
        assert 0 <= x["controller.sensor.seed"] <= SEED_MAX


#: a path the documents name in backticks, from a top-level folder of the repository
NAMED_PATH = re.compile(r"`((?:plant|controller|ssp|analysis|fmu_src|tests|bench|docs|satfmu)/[A-Za-z0-9_./*-]+)`")


def test_the_files_the_documents_name_exist():
    """Every `folder/file` the README and docs/ name exists (a module moved, a document renamed: the
    text must follow). Glob patterns are allowed if they match something."""
    missing = []
    for doc in [ROOT / "README.md", ROOT / "controller" / "README.md", *sorted(DOCS.glob("*.md"))]:
        for name in NAMED_PATH.findall(doc.read_text()):
            name = name.rstrip(".")
            if not (list(ROOT.glob(name)) if "*" in name else (ROOT / name).exists()):
                missing.append(f"{doc.relative_to(ROOT)}: {name}")
    assert not missing, "\n".join(missing)
