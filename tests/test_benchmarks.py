"""benchmarks/: the skeleton that the benchmark times as the framework's share of our tick (benchmarks/skeleton.py)
must stay the shape of our diagram: the same blocks, named the same, with the same ports."""

import sys
from pathlib import Path

from drake_vsadmit.config import case_path, load_config
from drake_vsadmit.diagram import build_diagram

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import bench  # noqa: E402


def _ports(system) -> tuple[list[str], list[str]]:
    inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    return inputs, outputs


def test_the_skeleton_has_our_blocks_and_ports():
    config = load_config(case_path("case1"))
    ours = build_diagram(config).systems
    diagram, _ = bench._floor_diagram(config, 0.05, skeleton=True)
    skeleton = {s.get_name(): s for s in diagram.GetSystems()}
    for name, system in ours.items():
        assert name in skeleton, f"the skeleton has no {name}"
        assert _ports(skeleton[name]) == _ports(system), name
