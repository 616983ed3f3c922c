"""The committed diagrams/ match the builder: every system and connection is named, and the text is current."""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

from drake_vsadmit import cli
from drake_vsadmit.config import CONTROLLERS, Config, replace
from drake_vsadmit.reports.system_diagrams import GraphvizMissingError, diagram_dot_texts, normalize_dot, write_diagrams
from drake_vsadmit.station.diagram import build_diagram

DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams"


@pytest.fixture(scope="module")
def texts() -> dict[str, str]:
    return diagram_dot_texts()


def test_every_configuration_has_committed_files(texts):
    for stem in texts:
        for ext in ("dot", "svg", "png"):
            path = DIAGRAMS / f"{stem}.{ext}"
            assert path.is_file() and path.stat().st_size > 0, f"{path} missing: run `vsadmit diagram`"


def test_committed_dot_text_is_current(texts):
    for stem, text in texts.items():
        committed = (DIAGRAMS / f"{stem}.dot").read_text()
        assert normalize_dot(committed) == normalize_dot(text), f"{stem}.dot is stale: run `vsadmit diagram`"


def test_normalize_dot_hides_ids_but_keeps_who_connects_to_whom():
    def dot(a: int, b: int, edge: str) -> str:
        nodes = f"s{a} [shape=none, label=<\n<B>X</B><BR/>\nname=alpha\n>];\ns{b} [shape=none, label=<\nname=beta\n>];"
        return f"digraph _{a} {{\nsubgraph cluster{a}diagram {{\n{nodes}\n{edge}\n}}"

    assert normalize_dot(dot(2, 7, "s2:y0 -> s7:u1")) == normalize_dot(dot(12, 17, "s12:y0 -> s17:u1"))
    assert normalize_dot(dot(2, 7, "s2:y0 -> s7:u1")) != normalize_dot(dot(2, 7, "s7:y0 -> s2:u1"))
    assert normalize_dot(dot(2, 7, "s2:y0 -> s7:u1")) != normalize_dot(dot(2, 7, "s2:y0 -> s7:u2"))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_svg_names_every_system_and_connected_port(controller):
    built = build_diagram(replace(Config(), controller=controller), log=False)
    svg = html.unescape((DIAGRAMS / f"system_{controller}.svg").read_text())
    words = set(re.findall(r">([^<>]+)<", svg))
    words = {w.strip() for w in words}
    diagram = built.diagram
    for system in diagram.GetSystems():
        assert f"name={system.get_name()}" in words, f"system {system.get_name()} not in the SVG"
    connections = diagram.connection_map()
    assert len(connections) > 20
    for (dst_system, dst_index), (src_system, src_index) in connections.items():
        dst = dst_system.get_input_port(dst_index).get_name()
        src = src_system.get_output_port(src_index).get_name()
        assert dst in words, f"input port {dst_system.get_name()}.{dst} not in the SVG"
        assert src in words, f"output port {src_system.get_name()}.{src} not in the SVG"
    # The edge count of the SVG equals the number of connections (Graphviz titles each edge "a->b").
    edges = re.findall(r'<g id="edge\d+" class="edge">', svg)
    assert len(edges) == len(connections)


def test_missing_graphviz_is_a_clear_message(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr("drake_vsadmit.reports.system_diagrams.shutil.which", lambda name: None)
    with pytest.raises(GraphvizMissingError, match="apt-get install graphviz"):
        write_diagrams(tmp_path)
    assert cli.main(["diagram", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "Graphviz" in err and "Traceback" not in err
    # --dot-only works without Graphviz.
    assert cli.main(["diagram", "--out", str(tmp_path), "--dot-only"]) == 0
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".dot"] * (2 * len(CONTROLLERS))
