"""The names a configuration chooses by: the controllers (``config.controller``) and what a case may be called."""

from dataclasses import dataclass


@dataclass(frozen=True)
class ControllerChoice:
    """What a controller name means: the configuration section its gains come from and whether it has the
    auxiliary dynamic model (the one place the ADM is switched).  How each section's system is built is
    :data:`drake_vsadmit.station.registry.FACTORIES`."""

    section: str
    uses_adm: bool
    label: str
    description: str


#: Every controller, by the name used in configurations and on the command line.
CONTROLLERS: dict[str, ControllerChoice] = {
    "ltasmc": ControllerChoice("ltasmc", True, "LTASMC", "the paper's leakage-type adaptive SMC with the ADM"),
    "ltasmc-noadm": ControllerChoice("ltasmc", False, "LTASMC w/o ADM", "LTASMC without the ADM (Case 2)"),
    "asmc": ControllerChoice("asmc", True, "ASMC", "conventional adaptive SMC baseline, eq. 55, with the ADM"),
    "pvfc": ControllerChoice("pvfc", False, "PVFC", "parallel vision/force control baseline, eqs. 56-57"),
}

#: What a case name may be: it names result folders.
CASE_NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.+-]*"
