"""State-space boxes: angle dimensions are wrapped."""

import numpy as np
import pytest

from loopfit.tasks.regions import Box


def test_angle_dimensions_are_wrapped_before_comparing():
    box = Box.from_bounds(("x", "theta"), {"x": 1.0, "theta": 0.2}, angles=["theta"])
    assert box.angles == (1,)
    inside = np.array([[0.0, 0.1], [0.0, 2 * np.pi - 0.1], [0.5, -6 * np.pi + 0.15]])
    outside = np.array([[0.0, 0.3], [0.0, np.pi], [2.0, 2 * np.pi], [0.0, 2 * np.pi + 0.25]])
    assert box.contains(inside).all() and not box.contains(outside).any()
    with pytest.raises(ValueError, match=r"\[-pi, pi\]"):
        Box((0.0,), (4.0,), angles=(0,))
    with pytest.raises(ValueError, match="not one of"):
        Box((0.0,), (1.0,), angles=(3,))
    with pytest.raises(KeyError, match="unknown state variable"):
        Box.from_bounds(("x",), {"x": 1.0}, angles=["phi"])
