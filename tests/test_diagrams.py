"""The lecture's diagrams: valid, self-contained SVG that names what the lecture shows, and a
markdown cell with the diagram attached survives ``build-course``."""

import base64
import xml.etree.ElementTree as ET
from pathlib import Path

import nbformat
import pytest

from rlcourse import diagrams
from rlcourse.grading.build import build_notebook

SOLUTIONS = Path(__file__).resolve().parent.parent / "solutions"

# What each diagram must show (the lecture's figure, in our words).
MUST_SHOW = {
    "agent-environment": ["Agent", "Environment", "policy", "learning algorithm", "action A",
                          "observation", "reward R"],
    "actor-critic": ["actor μ(S; θ)", "critic Q(S, A; φ)", "target actor", "target critic",
                     "replay buffer", "y = R + γ·Q_t(S′, A′)", "τ"],
    "acc-schematic": ["ego car", "lead car", "radar", "d_rel", "v_lead", "d_safe",
                      "acceleration a", "v_set"],
}  # fmt: skip

SVG = "{http://www.w3.org/2000/svg}"


@pytest.mark.parametrize("name", diagrams.NAMES)
def test_diagram_is_self_contained_svg_showing_the_lecture_parts(name):
    root = ET.fromstring(diagrams.svg(name))
    assert root.tag == f"{SVG}svg" and root.get("viewBox"), "an SVG with a viewBox scales"
    assert root.find(f"{SVG}title") is not None, "a title for screen readers"
    text = " ".join("".join(t.itertext()) for t in root.iter(f"{SVG}text"))
    missing = [label for label in MUST_SHOW[name] if label not in text]
    assert not missing, f"{name} does not show {missing}"
    tags = {element.tag for element in root.iter()}
    assert f"{SVG}script" not in tags and f"{SVG}image" not in tags
    assert "http" not in diagrams.svg(name).replace("http://www.w3.org/2000/svg", "")


def test_unknown_diagram_is_a_clear_error():
    with pytest.raises(ValueError, match="choose one of agent-environment"):
        diagrams.svg("replay-buffer")
    with pytest.raises(ValueError, match="unknown diagram"):
        diagrams.markdown("replay-buffer")


def test_markdown_attachment_holds_the_file_and_survives_the_course_build():
    name = "actor-critic"
    attachments = diagrams.attachments(name)
    data = attachments[f"{name}.svg"]["image/svg+xml"]
    assert base64.b64decode(data) == diagrams.path(name).read_bytes()
    assert f"(attachment:{name}.svg)" in diagrams.markdown(name)

    nb = nbformat.read(SOLUTIONS / "03_ddpg.ipynb", as_version=4)
    before = sum(1 for c in nb.cells if c.cell_type == "markdown" and "attachments" in c)
    cell = nbformat.v4.new_markdown_cell("A test diagram:\n\n" + diagrams.markdown(name))
    cell["attachments"] = attachments
    nb.cells.insert(1, cell)
    course = build_notebook(nb, "03_ddpg")
    kept = [c for c in course.cells if c.cell_type == "markdown" and "attachments" in c]
    assert len(kept) == before + 1  # the notebook's own diagrams, and this one
    assert course.cells[1].source == cell.source
    assert course.cells[1]["attachments"] == attachments


def test_show_returns_a_displayable_svg():
    shown = diagrams.show("acc-schematic")
    assert "<svg" in shown._repr_svg_()
