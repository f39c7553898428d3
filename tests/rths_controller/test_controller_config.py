import pytest

from rths_controller.config import ControllerConfig


def test_defaults_match_report():
    c = ControllerConfig()
    assert c.max_current_A == 7.5
    assert c.passive_off_current_A == 0.0
    assert c.passive_on_current_A == 2.5
    assert c.mode == "semiactive"


def test_from_dict_overrides_and_types():
    c = ControllerConfig.from_dict({"mode": "passive-on", "design_modes": "3", "strain_weight": 2})
    assert (c.mode, c.design_modes, c.strain_weight) == ("passive-on", 3, 2.0)
    assert ControllerConfig.from_dict(None) == ControllerConfig()
    assert ControllerConfig.from_dict(c.to_dict()) == c


@pytest.mark.parametrize(
    "mapping, field",
    [
        ({"nope": 1}, "controller.nope"),
        ({"mode": "active"}, "controller.mode"),
        ({"design_modes": 0}, "controller.design_modes"),
        ({"design_modes": 2.5}, "controller.design_modes"),
        ({"strain_weight": -1}, "controller.strain_weight"),
        ({"force_weight": 0}, "controller.force_weight"),
        ({"force_weight": "x"}, "controller.force_weight"),
        ({"measurement_noise_ue": float("nan")}, "controller.measurement_noise_ue"),
        ({"process_noise_kN": -2}, "controller.process_noise_kN"),
        ({"backdrive_current_A": 1.0}, "controller.backdrive_current_A"),
        ({"hold_current_max_A": 9.0}, "controller.hold_current_max_A"),
        ({"hold_band": 1.0}, "controller.hold_band"),
        ({"hold_band_N": -1}, "controller.hold_band_N"),
        ({"passive_on_current_A": 8.0}, "controller.passive_on_current_A"),
        ({"output_weighting": "max"}, "controller.output_weighting"),
        ({"mode": 3}, "controller.mode"),
    ],
)
def test_bad_values_name_the_dotted_field(mapping, field):
    with pytest.raises(ValueError) as e:
        ControllerConfig.from_dict(mapping, where="controller")
    assert str(e.value).startswith(field + ":")


def test_where_prefix_is_used():
    with pytest.raises(ValueError, match=r"^scenario\.controller\.mode:"):
        ControllerConfig.from_dict({"mode": "x"}, where="scenario.controller")


def test_direct_construction_validates():
    with pytest.raises(ValueError, match="controller.force_weight"):
        ControllerConfig(force_weight=-1.0)
