"""Fatigue life by eq. (1): closed form in the LRFD's own units, ratio, validation."""

import math

import pytest

from rths_system.fatigue import FatigueParams, compare, fatigue_life_years, stress_range


def test_life_in_ksi_units():
    # Category C: A = 44e8 ksi^3. 100 microstrain on E = 29000 ksi steel -> 2.9 ksi.
    E_pa = 29000 * 6.894757e6
    p = FatigueParams(category="C", R_R=1.0, n_cycles_per_truck=1.0, adtt_sl=1000, E_Pa=E_pa)
    df_ksi = 29000 * 100e-6
    expected = 44e8 / (365 * 1.0 * 1000 * df_ksi ** 3)
    assert fatigue_life_years(100e-6, p) == pytest.approx(expected, rel=1e-9)
    assert stress_range(100e-6, p) == pytest.approx(df_ksi * 6.894757e6, rel=1e-12)


def test_life_in_si_with_explicit_constant():
    # A = 1e12 MPa^3 = 1e30 Pa^3, 50 ue at 200 GPa -> 10 MPa, 2 cycles per truck, 500 trucks, R_R 1.3
    p = FatigueParams(A_Pa3=1e30, R_R=1.3, n_cycles_per_truck=2.0, adtt_sl=500, E_Pa=200e9)
    assert fatigue_life_years(50e-6, p) == pytest.approx(1.3 * 1e12 / (365 * 2 * 500 * 10.0 ** 3), rel=1e-12)


def test_ratio_is_cube_of_stress_ratio_and_independent_of_parameters():
    a = compare(45e-6, 33e-6, FatigueParams())
    b = compare(45e-6, 33e-6, FatigueParams(category="A", R_R=2.8, n_cycles_per_truck=1.5, adtt_sl=20, E_Pa=190e9))
    assert a["life_ratio"] == pytest.approx((45 / 33) ** 3, rel=1e-12)
    assert b["life_ratio"] == pytest.approx(a["life_ratio"], rel=1e-12)
    assert a["controlled_years"] > a["uncontrolled_years"]
    assert a["life_extension_years"] == pytest.approx(a["controlled_years"] - a["uncontrolled_years"])
    assert a["stress_range_MPa"]["uncontrolled"] == pytest.approx(9.0)
    assert a["parameters"]["A_ksi3"] == pytest.approx(3.9e8)


def test_infinite_life_check_and_zero_range():
    p = FatigueParams(category="E'")  # threshold 2.6 ksi = 17.93 MPa; (df)max = 2 df_eff
    r = compare(40e-6, 50e-6, p)  # 8 and 10 MPa -> (df)max 16 and 20 MPa
    assert r["infinite_life"] == {"uncontrolled": True, "controlled": False}
    assert math.isinf(fatigue_life_years(0.0, p))
    z = compare(40e-6, 0.0, p)
    assert z["controlled_years"] is None and z["life_ratio"] is None


@pytest.mark.parametrize("kw, field", [({"R_R": 0}, "R_R"), ({"adtt_sl": -1}, "adtt_sl"), ({"E_Pa": float("nan")}, "E_Pa"),
                                       ({"category": "F"}, "category"), ({"A_Pa3": -1.0}, "A_Pa3")])
def test_bad_parameters_name_the_field(kw, field):
    with pytest.raises(ValueError, match=f"fatigue.{field}"):
        FatigueParams(**kw)
