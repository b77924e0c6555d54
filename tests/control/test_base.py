"""The controllers of loopfit.control.base that others build on."""

import numpy as np
import pytest

from loopfit.control import UniformRandomController


def test_uniform_random_inputs_cover_the_box_per_input_and_repeat_with_the_seed():
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 255.0])
    draw = UniformRandomController(low, high, np.random.default_rng(0)).act(np.zeros((2000, 3)))
    assert draw.shape == (2000, 2)
    assert np.all(draw >= low) and np.all(draw <= high)
    np.testing.assert_allclose(draw.mean(0), (low + high) / 2, rtol=0.05, atol=0.05)
    again = UniformRandomController(low, high, np.random.default_rng(0)).act(np.zeros((2000, 3)))
    np.testing.assert_array_equal(draw, again)


def test_uniform_random_bounds_must_be_finite_and_ordered():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="low <= high"):
        UniformRandomController(1.0, -1.0, rng)
    with pytest.raises(ValueError, match="finite"):
        UniformRandomController(-np.inf, 1.0, rng)
    with pytest.raises(ValueError, match="one shape"):
        UniformRandomController([0.0, 1.0], [1.0], rng)
