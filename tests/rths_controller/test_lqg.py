import numpy as np
import pytest

from ctrl_beam import beam_model
from rths_controller.config import ControllerConfig
from rths_controller.lqg import LQGController, design_lqg, dlqe, dlqr, zoh

DT = 1.0 / 1024.0


def scalar_dare(a, b, q, r):
    """Positive root of b^2 P^2 + (r - q b^2 - a^2 r) P - q r = 0 (scalar discrete Riccati)."""
    beta = r - q * b * b - a * a * r
    return (-beta + np.sqrt(beta * beta + 4 * b * b * q * r)) / (2 * b * b)


@pytest.mark.parametrize("a, b, q, r", [(0.9, 1.0, 1.0, 1.0), (1.2, 0.5, 2.0, 0.3), (-0.7, 2.0, 0.1, 5.0)])
def test_dlqr_scalar_closed_form(a, b, q, r):
    K, P = dlqr([[a]], [[b]], [[q]], [[r]])
    P0 = scalar_dare(a, b, q, r)
    assert P[0, 0] == pytest.approx(P0, rel=1e-10)
    assert K[0, 0] == pytest.approx(a * b * P0 / (r + b * b * P0), rel=1e-10)
    assert abs(a - b * K[0, 0]) < 1.0  # stabilising


@pytest.mark.parametrize("a, c, g, w, v", [(0.95, 1.0, 1.0, 0.5, 0.2), (1.1, 2.0, 0.3, 1.0, 4.0)])
def test_dlqe_scalar_closed_form(a, c, g, w, v):
    M, L, Pp = dlqe([[a]], [[g]], [[c]], [[w]], [[v]])
    # a-priori covariance: the same Riccati with b -> c, q -> g^2 w, r -> v
    P0 = scalar_dare(a, c, g * g * w, v)
    assert Pp[0, 0] == pytest.approx(P0, rel=1e-10)
    assert M[0, 0] == pytest.approx(P0 * c / (c * c * P0 + v), rel=1e-10)  # measurement update
    assert L[0, 0] == pytest.approx(a * M[0, 0], rel=1e-12)  # predictor gain L = A M
    # the posterior covariance is smaller than the prior
    assert (1 - M[0, 0] * c) * P0 < P0


def test_zoh_scalar():
    Ad, Bd = zoh(np.array([[-2.0]]), np.array([[3.0]]), 0.1)
    assert Ad[0, 0] == pytest.approx(np.exp(-0.2))
    assert Bd[0, 0] == pytest.approx(3.0 / 2.0 * (1 - np.exp(-0.2)))


@pytest.mark.parametrize(
    "Q, R, match",
    [
        ([[1.0, 0.0], [0.0, -1.0]], [[1.0]], "positive semi-definite"),
        ([[1.0, 2.0], [0.0, 1.0]], [[1.0]], "symmetric"),
        ([[1.0, 0.0], [0.0, 1.0]], [[0.0]], "positive definite"),
        ([[1.0, 0.0], [0.0, 1.0]], [[-1.0]], "positive definite"),
    ],
)
def test_dlqr_refuses_indefinite_weights(Q, R, match):
    A = np.array([[1.0, 0.01], [-0.1, 0.99]])
    B = np.array([[0.0], [0.01]])
    with pytest.raises(ValueError, match=match):
        dlqr(A, B, Q, R)


def test_dlqe_refuses_bad_noise():
    with pytest.raises(ValueError, match="measurement noise covariance: must be positive definite"):
        dlqe([[0.9]], [[1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="process noise covariance: must be positive semi-definite"):
        dlqe([[0.9]], [[1.0]], [[1.0]], [[-1.0]], [[1.0]])


def test_design_shapes_and_stability(beam):
    d = design_lqg(beam, ControllerConfig(design_modes=4), DT)
    assert d.Ad.shape == (8, 8) and d.Bd.shape == (8, 2) and d.Cy.shape == (3, 8)
    assert d.K.shape == (2, 8) and d.M.shape == (8, 3)
    assert np.max(np.abs(np.linalg.eigvals(d.Ad - d.Bd @ d.K))) < 1.0
    # estimator error dynamics of the measurement-update form: e+ = (I - M C) A e
    assert np.max(np.abs(np.linalg.eigvals((np.eye(8) - d.M @ d.Cy) @ d.Ad))) < 1.0
    assert np.allclose(d.L_predictor, d.Ad @ d.M)
    assert d.mode_indices == (0, 1, 2, 3)


def test_lqr_reduces_the_strain_cost(beam):
    """Closed-loop H2 norm from process noise to the weighted strain sum is below open loop."""
    cfg = ControllerConfig(design_modes=4, strain_weight=1.0, force_weight=1e-6)
    d = design_lqg(beam, cfg, DT)
    row = d.Cz.sum(axis=0, keepdims=True)
    import scipy.linalg

    G = np.eye(8)

    def h2(Acl):
        X = scipy.linalg.solve_discrete_lyapunov(Acl, G @ G.T)
        return float(np.trace(row @ X @ row.T))

    assert h2(d.Ad - d.Bd @ d.K) < 0.9 * h2(d.Ad)


def test_estimator_converges_on_noise_free_data():
    model = beam_model(n_modes=4)
    cfg = ControllerConfig(design_modes=4)
    d = design_lqg(model, cfg, DT)
    ctl = LQGController(d)
    rng = np.random.default_rng(3)
    x = rng.normal(0, 1e-3, d.n_states)  # unknown initial state
    f_prev = np.zeros(2)
    errs = []
    for k in range(3000):
        y = d.Cy @ x
        ctl.desired(k, y, f_prev)
        errs.append(np.linalg.norm(ctl.estimate() - x) / np.linalg.norm(x))
        f = rng.normal(0, 5e3, 2)  # known, arbitrary input
        x = d.Ad @ x + d.Bd @ f
        f_prev = f
    assert errs[0] > 1e-2
    assert errs[-1] < 1e-6


def test_controller_is_deterministic_and_checks_steps(beam):
    d = design_lqg(beam, ControllerConfig(), DT)
    runs = []
    for _ in range(2):
        ctl = LQGController(d)
        out = [ctl.desired(k, [1e-6 * k, 2e-6, 3e-6], [10.0 * k, -5.0]) for k in range(50)]
        runs.append(np.array(out))
    assert np.array_equal(runs[0], runs[1])
    ctl = LQGController(d)
    with pytest.raises(ValueError, match="first step must be k = 0"):
        ctl.desired(3, [0, 0, 0], [0, 0])
    ctl.desired(0, [0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="consecutive"):
        ctl.desired(2, [0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="expected 3 strains"):
        ctl.desired(1, [0, 0], [0, 0])


def test_sensors_outside_the_span_refused():
    model = beam_model(ctrl=(0.25, 0.5, 1.2))
    with pytest.raises(ValueError, match=r"strain.ctrl2 at x = 27.66 m lies outside the span \(0, 23.05\) m"):
        design_lqg(model, ControllerConfig(), DT)
    model = beam_model(ctrl=(0.25, 0.5))
    with pytest.raises(ValueError, match="'strain.ctrl2' is not an output of the bridge model"):
        design_lqg(model, ControllerConfig(), DT)


def test_design_refuses_wrong_damper_count(beam):
    with pytest.raises(ValueError, match="2 damper inputs, but 3 dampers"):
        design_lqg(beam, ControllerConfig(), DT, n_dampers=3)


def test_line_mass_of_the_noise_model():
    from rths_controller.lqg import line_mass_kg

    model = beam_model()
    assert line_mass_kg(model) == pytest.approx(11.7e3 * 23.05)
    # without the beam's meta: from the midspan displacement of mode 1, exact for the beam
    bare = beam_model()
    object.__setattr__(bare, "meta", {"ctrl_x_m": bare.meta["ctrl_x_m"], "span_m": 23.05})
    assert line_mass_kg(bare) == pytest.approx(11.7e3 * 23.05, rel=1e-12)


def test_fused_step_is_the_two_step_estimator(beam):
    """The one-product step equals time update + measurement update + LQR to round-off."""
    d = design_lqg(beam, ControllerConfig(), DT)
    ctl = LQGController(d)
    rng = np.random.default_rng(11)
    x_post = np.zeros(d.n_states)
    worst = 0.0
    for k in range(400):
        y = rng.normal(0, 2e-5, 3)
        f_prev = rng.normal(0, 1e4, 2)  # nonzero at k = 0 too: the first prior ignores it
        x_prior = np.zeros(d.n_states) if k == 0 else d.Ad @ x_post + d.Bd @ f_prev
        x_post = x_prior + d.M @ (y - d.Cy @ x_prior)
        want = -(d.K @ x_post)
        got = ctl.desired(k, y, f_prev)
        worst = max(worst, np.abs(got - want).max() / np.abs(want).max())
        assert np.allclose(ctl.estimate(), x_post, rtol=1e-10, atol=1e-12 * np.abs(x_post).max())
    assert worst < 1e-10
    first = LQGController(d).desired(0, [1e-6, 0, 0], [1e4, 1e4])
    assert np.array_equal(first, LQGController(d).desired(0, [1e-6, 0, 0], [0, 0]))
