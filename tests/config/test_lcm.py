"""The ``lcm`` section: defaults as the drivers have them, one-line refusals naming the field."""

import pytest

from drake_vsadmit.config import Config, ConfigError, replace


def test_defaults_are_valid_and_the_drivers_expiry():
    config = Config().validate()
    assert config.lcm.command_expiry_s == 0.05  # drake-iiwa-driver's
    assert config.lcm.url.startswith("udpm://") and config.lcm.url.endswith("ttl=0")
    assert config.robot.driver_adds_gravity is False


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("lcm.command_expiry_s", 0.0, "lcm.command_expiry_s = 0.0; allowed: a finite number > 0"),
        ("lcm.command_channel", "VSADMIT_STATUS", "four different channel names"),
        ("lcm.url", "", "lcm.url = ''; allowed: a non-empty string"),
        ("lcm.hold_damping_Nm_s_per_rad", -1.0, "lcm.hold_damping_Nm_s_per_rad = -1.0"),
        ("robot.driver_adds_gravity", 1, "robot.driver_adds_gravity = 1; allowed: true or false"),
    ],
)
def test_bad_values_are_refused_by_name(field, value, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        replace(Config(), **{field: value}).validate()


@pytest.mark.parametrize(
    "url, ok",
    [("udpm://239.255.76.67:7667?ttl=0", True), ("udpm://", True), ("mpudpm://224.0.0.1:1", True),
     ("memq://", True), ("udpm://300.1.1.1:1", False), ("udpm://10.0.0.5:7667", False),
     ("udpm://239.255.76.67:0", False), ("udpm://239.255.76.67:70000", False), ("udpm://239.255.76.67", False),
     ("udpm://host:7667", False)],  # fmt: skip
)
def test_a_udp_multicast_url_needs_a_multicast_group_and_a_port(url, ok):
    """LCM itself accepts any of them and then hears nothing: the two processes waited their start timeout."""
    from drake_vsadmit.config.lcm import check_lcm_url  # noqa: PLC0415

    if ok:
        check_lcm_url("--lcm-url", url)
    else:
        with pytest.raises(ConfigError, match=r"^invalid configuration: --lcm-url = .*; allowed: udpm://GROUP:PORT"):
            check_lcm_url("--lcm-url", url)
