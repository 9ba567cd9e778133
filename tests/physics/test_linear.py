"""LinearSystem and exact_response: shape checks with named errors, exactness of the discretisation."""
import numpy as np
import pytest

from fmu_mount.physics import LinearSystem, ParameterError, exact_response
from fmu_mount.physics.linear import uniform_step


def _first_order(tau=0.1):
    return LinearSystem([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]], ("y",), ("u",), ("y",))


def test_shape_errors_name_the_matrix():
    with pytest.raises(ParameterError, match="'A'"):
        LinearSystem(np.zeros((2, 3)), np.zeros((2, 1)), np.zeros((1, 2)), np.zeros((1, 1)))
    with pytest.raises(ParameterError, match="'B'"):
        LinearSystem(np.zeros((2, 2)), np.zeros((3, 1)), np.zeros((1, 2)), np.zeros((1, 1)))
    with pytest.raises(ParameterError, match="'C'"):
        LinearSystem(np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 3)), np.zeros((1, 1)))
    with pytest.raises(ParameterError, match="'D'"):
        LinearSystem(np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ParameterError, match="'A'"):
        LinearSystem([[np.nan]], [[1.0]], [[1.0]], [[0.0]])


def test_step_response_of_first_order_lag_is_exact():
    """y = 1 - e^{-t/tau} for a held unit step: exact discretisation is exact to rounding."""
    t = np.linspace(0, 1, 101)
    _, z = exact_response(_first_order(), t, np.ones_like(t), hold="zoh")
    np.testing.assert_allclose(z[:, 0], 1 - np.exp(-t / 0.1), atol=1e-14)


def test_ramp_response_is_exact_for_linear_hold():
    """u = t interpolated linearly is exactly u = t: y = t - tau (1 - e^{-t/tau}) to rounding."""
    t = np.linspace(0, 1, 51)
    _, z = exact_response(_first_order(), t, t, hold="linear")
    np.testing.assert_allclose(z[:, 0], t - 0.1 * (1 - np.exp(-t / 0.1)), atol=1e-14)
    # the ramp hold with the true slope is the same input
    _, z2 = exact_response(_first_order(), t, t, hold="ramp", slope=np.ones_like(t))
    np.testing.assert_allclose(z2, z, atol=1e-14)


def test_grid_must_be_uniform():
    with pytest.raises(ParameterError, match="'t'"):
        uniform_step([0.0, 0.1, 0.3])
    with pytest.raises(ParameterError, match="'t'"):
        uniform_step([0.0])
    with pytest.raises(ParameterError, match="'slope'"):
        exact_response(_first_order(), [0, 1, 2], [0, 1, 2], hold="ramp")
    with pytest.raises(ParameterError, match="'hold'"):
        exact_response(_first_order(), [0, 1, 2], [0, 1, 2], hold="cubic")
    with pytest.raises(ParameterError, match="'u'"):
        exact_response(_first_order(), [0, 1, 2], [0, 1], hold="zoh")
