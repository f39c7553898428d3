import numpy as np
import pytest

from rths_controller.clipped import BACKDRIVE, HOLD, OVERDRIVE, ClippedOptimal, clipped_action
from rths_controller.config import ControllerConfig

BAND, BAND_N = 0.1, 50.0


@pytest.mark.parametrize(
    "f_des, f_meas, action",
    [
        (0.0, 5000.0, BACKDRIVE),  # no force wanted
        (40.0, 30.0, BACKDRIVE),  # below the absolute band: no force wanted
        (10e3, -5e3, BACKDRIVE),  # opposite signs: the damper cannot push that way
        (-10e3, 5e3, BACKDRIVE),
        (10e3, 0.0, BACKDRIVE),  # no measured force: sign unknown, stay off
        (10e3, 5e3, OVERDRIVE),  # same sign, too small
        (-10e3, -5e3, OVERDRIVE),
        (10e3, 10e3, HOLD),  # on target
        (10e3, 9.0e3, HOLD),  # inside tol = 0.1 * 10e3 + 50 = 1050 N
        (-10e3, -11.0e3, HOLD),
        (10e3, 8.9e3, OVERDRIVE),  # just outside the band, below
        (10e3, 11.1e3, BACKDRIVE),  # just outside the band, above
        (-10e3, -12e3, BACKDRIVE),
    ],
)
def test_truth_table(f_des, f_meas, action):
    assert clipped_action(np.array([f_des]), np.array([f_meas]), BAND, BAND_N)[0] == action


def test_classical_clipped_optimal_is_the_zero_band_case():
    rng = np.random.default_rng(1)
    fd = rng.normal(0, 1e4, 500)
    fm = rng.normal(0, 1e4, 500)
    act = clipped_action(fd, fm, 0.0, 0.0)
    classical = np.where((fd - fm) * fm > 0, OVERDRIVE, BACKDRIVE)
    # with a zero band, hold only happens for exactly equal magnitudes (measure zero here)
    assert np.array_equal(act, classical)


def test_commands_and_hold_memory():
    cfg = ControllerConfig(hold_band=BAND, hold_band_N=BAND_N, backdrive_current_A=-1.0)
    sec = ClippedOptimal(cfg, 2)
    # damper 0 over-driven, damper 1 back-driven
    i = sec.command([10e3, -10e3], [5e3, 5e3])
    assert i.tolist() == [7.5, -1.0]
    # both on target: hold at the level last driven to (2.5 A after over-drive, 0 after back-drive)
    i = sec.command([10e3, 5e3], [10e3, 5e3])
    assert i.tolist() == [2.5, 0.0]
    assert sec.last_action.tolist() == [HOLD, HOLD]
    i = sec.command([10e3, 5e3], [10e3, 5e3])
    assert i.tolist() == [2.5, 0.0]
    # overshoot: back-drive, then a hold keeps 0 A
    i = sec.command([10e3, 5e3], [12e3, 5e3])
    assert i.tolist() == [-1.0, 0.0]
    assert sec.command([10e3, 5e3], [10e3, 5e3]).tolist() == [0.0, 0.0]


def test_commands_stay_within_limits():
    cfg = ControllerConfig()
    sec = ClippedOptimal(cfg, 3)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        i = sec.command(rng.normal(0, 1e4, 3), rng.normal(0, 1e4, 3))
        assert np.all(i <= cfg.max_current_A) and np.all(i >= cfg.backdrive_current_A)
        hold = sec.last_action == HOLD
        assert np.all(i[hold] <= cfg.hold_current_max_A) and np.all(i[hold] >= 0)


def test_shape_errors():
    sec = ClippedOptimal(ControllerConfig(), 2)
    with pytest.raises(ValueError, match="expected 2 forces"):
        sec.command([1.0, 2.0, 3.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="dampers.count"):
        ClippedOptimal(ControllerConfig(), 0)


def test_hold_uses_the_measured_current_clipped_to_the_fitted_range():
    cfg = ControllerConfig(hold_band=BAND, hold_band_N=BAND_N)
    sec = ClippedOptimal(cfg, 3)
    i = sec.command([10e3, 10e3, 10e3], [10e3, 10e3, 10e3], i_meas=[1.2, 3.1, -0.2])
    assert i.tolist() == [1.2, 2.5, 0.0]
    with pytest.raises(ValueError, match="expected 3 currents"):
        sec.command([1.0] * 3, [1.0] * 3, i_meas=[1.0])


def test_overdrive_stops_at_the_top_of_the_fitted_range():
    cfg = ControllerConfig()
    sec = ClippedOptimal(cfg, 3)
    i = sec.command([10e3] * 3, [5e3] * 3, i_meas=[1.0, 2.49, 2.6])
    assert sec.last_action.tolist() == [OVERDRIVE] * 3
    assert i.tolist() == [7.5, 7.5, 2.5]


def reference_command(cfg, hold_level, f_des, f_meas, i_meas):
    """The truth table written as the plain where-cascade (module docstring)."""
    act = clipped_action(f_des, f_meas, cfg.hold_band, cfg.hold_band_N)
    if i_meas is None:
        hold = hold_level
        over = np.full(f_des.shape, cfg.max_current_A)
    else:
        hold = np.clip(i_meas, 0.0, cfg.hold_current_max_A)
        over = np.where(i_meas >= cfg.hold_current_max_A, cfg.hold_current_max_A, cfg.max_current_A)
    i_cmd = np.where(act == OVERDRIVE, over, np.where(act == HOLD, hold, cfg.backdrive_current_A))
    level = np.where(act == OVERDRIVE, cfg.hold_current_max_A, np.where(act == BACKDRIVE, 0.0, hold_level))
    return i_cmd, act, level


@pytest.mark.parametrize("band, band_N, backdrive", [(0.1, 50.0, 0.0), (0.0, 0.0, -1.0), (0.3, 0.0, 0.0)])
def test_vectorised_command_is_the_truth_table_exactly(band, band_N, backdrive):
    """Random and edge inputs (band edges, zeros, non-finite values), with and without i_meas."""
    cfg = ControllerConfig.from_dict(
        {"hold_band": band, "hold_band_N": band_N, "backdrive_current_A": backdrive}
    )
    n = 16
    sec = ClippedOptimal(cfg, n)
    rng = np.random.default_rng(7)
    level = np.zeros(n)
    seen = set()
    for step in range(600):
        fd = rng.normal(0, 1e4, n)
        fm = fd * rng.choice([-1.0, 0.0, 0.5, 0.95, 1.0, 1.05, 1.5, 1.0 + band, 1.0 - band], n)
        fm += rng.choice([0.0, band_N, -band_N], n) * np.sign(fd)
        fd[rng.random(n) < 0.05] = rng.choice([0.0, band_N, np.inf, -np.inf, np.nan])
        fm[rng.random(n) < 0.05] = rng.choice([0.0, np.inf, -np.inf, np.nan, 1e-310])
        im = None
        if step % 3:
            im = rng.choice([-0.5, 0.0, 1.0, 2.5, 2.4999, 3.0, 7.5, np.nan], n)
        with np.errstate(invalid="ignore", over="ignore"):  # inf * 0, inf - inf on purpose
            want, act, level = reference_command(cfg, level, fd, fm, im)
            got = sec.command(fd, fm, im)
        assert np.array_equal(got, want, equal_nan=True)
        assert np.array_equal(sec.last_action, act)
        assert np.array_equal(sec.hold_level, level)
        seen |= set(act.tolist())
    assert seen == {OVERDRIVE, HOLD, BACKDRIVE}
