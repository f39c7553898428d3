
import pytest

from rths_system.scenario import apply_overrides, load_scenario, parse_override


def test_defaults_without_a_file():
    s = load_scenario(None, [])
    assert s.bridge.length == 23.05 and s.truck.name == "section2" and s.run.dt == 1 / 1024
    assert s.dampers.n_dampers(s.bridge.length) == 14
    assert s.plant is not None and s.controller is not None


def test_overrides_are_yaml_parsed_and_applied_before_validation(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("truck:\n  speed: 20\nbridge:\n  modes: 12\n")
    s = load_scenario(p, ["truck.speed=25.5", "bridge.length=30", "dampers.x=[3, 27]", "truck.name=section3"])
    assert s.truck.speed == 25.5 and s.bridge.length == 30 and s.bridge.modes == 12
    assert s.dampers.x == (3.0, 27.0) and s.truck.name == "section3"
    assert s.source == str(p)


def test_parse_override():
    assert parse_override("a.b=3") == (["a", "b"], 3)
    assert parse_override("a.b=[1, 2]") == (["a", "b"], [1, 2])
    assert parse_override("a=x") == (["a"], "x")
    with pytest.raises(ValueError, match="key=value"):
        parse_override("truck.speed")
    with pytest.raises(ValueError, match="bad key"):
        parse_override("truck..speed=3")
    assert apply_overrides({"a": {"b": 1}}, ["a.c=2"]) == {"a": {"b": 1, "c": 2}}


@pytest.mark.parametrize(
    "overrides, field",
    [
        (["truck.speed=-3"], "truck.speed"),
        (["truck.speed=0"], "truck.speed"),
        (["bridge.modes=0"], "bridge.modes"),
        (["run.dt=0"], "run.dt"),
        (["bridge.length=.nan"], "bridge.length"),
        (["bridge.E=nan"], "bridge.E"),
        (["dampers.x=[3, 40]"], "dampers.x[1]"),
        (["bridge.length=5", "dampers.position_fraction=0.15"], "dampers.brace_length"),
        (["bridge.colour=red"], "bridge.colour"),
        (["weather.rain=1"], "weather"),
        (["plant.bogus=1"], "plant.bogus"),
        (["controller.bogus=1"], "controller.bogus"),
    ],
)
def test_bad_fields_raise_naming_the_dotted_field(overrides, field):
    with pytest.raises(ValueError) as exc:
        load_scenario(None, overrides)
    assert str(exc.value).startswith(field), str(exc.value)


def test_unknown_section_in_file(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("trucks:\n  speed: 20\n")
    with pytest.raises(ValueError, match="^trucks: unknown section"):
        load_scenario(p)
    with pytest.raises(FileNotFoundError):
        load_scenario(tmp_path / "missing.yaml")


def test_section_must_be_a_mapping():
    with pytest.raises(ValueError, match="^truck: must be a mapping"):
        load_scenario(None, ["truck=3"])
