"""Every system's ``.. pydrake_system::`` docstring block names exactly the ports the system declares, in order."""

import inspect
import textwrap

import pytest
import yaml

from drake_vsadmit.config import Config, replace
from drake_vsadmit.station.diagram import build_diagram


def port_diagram(cls: type) -> dict:
    """The YAML of the ``.. pydrake_system::`` block of a class's docstring."""
    doc = inspect.getdoc(cls) or ""
    marker = ".. pydrake_system::"
    assert marker in doc, f"{cls.__name__}'s docstring has no {marker} block"
    lines = doc[doc.index(marker) + len(marker) :].splitlines()[1:]
    block = []
    for line in lines:
        if line.strip() and not line.startswith(" "):
            break
        block.append(line)
    return yaml.safe_load(textwrap.dedent("\n".join(block)))


def _systems():
    seen = {}
    for controller in ("ltasmc", "asmc", "pvfc"):
        built = build_diagram(replace(Config(), controller=controller), log=False)
        for system in built.systems.values():
            seen.setdefault(type(system), system)
    config = replace(Config(), **{"control.friction_compensation": "measured_wrench"})
    for system in build_diagram(config, log=False).systems.values():
        seen.setdefault(type(system), system)
    return seen


SYSTEMS = _systems()


@pytest.mark.parametrize("cls", sorted(SYSTEMS, key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_docstring_port_diagram_matches_declared_ports(cls):
    system = SYSTEMS[cls]
    diagram = port_diagram(cls)
    assert diagram["name"] == cls.__name__
    inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    assert (diagram.get("input_ports") or []) == inputs
    assert (diagram.get("output_ports") or []) == outputs


def test_every_block_of_the_diagram_is_checked():
    names = {cls.__name__ for cls in SYSTEMS}
    expected = {"DesiredTrajectory", "CameraFeatureSensor", "ForceSensor", "VisionAdmittanceReference"}
    expected |= {"AuxiliaryDynamics", "LTASMC", "ASMC", "PVFC", "TorqueSaturation", "FrictionCompensation"}
    assert names == expected
