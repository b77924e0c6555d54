"""Plant.with_parameters: a changed plant steps with its changed parameters, compiled or not."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from loopfit.plants import (
    AircraftPitch,
    BusSuspension,
    BusSuspensionParams,
    CartPole,
    DoubleCartPole,
    MountainCar,
    Pole,
    Quadrotor,
    rk4_step,
)

# (plant, the parameter changed, a start batch): every plant whose step runs a compiled kernel
COMPILED = [
    (CartPole(), "mass_pole_kg", np.array([[0.1, -0.3, 0.2, 0.5], [-1.0, 0.4, -0.1, -1.0]])),
    (
        DoubleCartPole(),
        "mass_pole2_kg",
        np.array([[0.05, 0.1, 0.02, -0.1, -0.03, 0.2], [-0.1, 0.0, -0.02, 0.3, 0.01, 0.0]]),
    ),
    (Quadrotor(), "mass_kg", np.array([[0.5, 0.2, 480.0, 3.0], [-1.0, -0.5, 500.0, 3.0]])),
    (Pole(), "mass_pole_kg", np.array([[0.3, -0.2], [-0.5, 1.0]])),
    # away from p = 0, where the compiled step splits substeps (the plain RK4 does not)
    (MountainCar(), "mass_kg", np.array([[-0.8, 0.1], [-0.6, -0.2]])),
]


@pytest.mark.parametrize(("plant", "parameter", "x"), COMPILED, ids=[c[0].name for c in COMPILED])
def test_a_changed_plant_steps_with_the_changed_parameter(plant, parameter, x):
    value = 1.3 * getattr(plant.params, parameter)
    changed = plant.with_parameters(**{parameter: value})
    assert getattr(changed.params, parameter) == value
    assert getattr(plant.params, parameter) == value / 1.3  # the original is untouched
    u = np.full((len(x), 1), 3.0 if not isinstance(plant, Quadrotor) else 130.0)
    reference = rk4_step(
        type(plant).derivatives, x, u, changed.params, plant.dt_s, plant.integrator.substeps
    )
    np.testing.assert_allclose(changed.step(x, u), reference, rtol=1e-12, atol=1e-12)
    # the change matters, so the comparison above has teeth
    assert np.abs(changed.step(x, u) - plant.step(x, u)).max() > 1e-6


def test_the_cartpole_kernel_reads_parameters_set_after_construction():
    plant = CartPole()
    x, u = np.array([[0.0, 0.0, 0.2, 0.0]]), np.array([[10.0]])
    plant.params = dataclasses.replace(plant.params, mass_pole_kg=0.2)
    reference = rk4_step(CartPole.derivatives, x, u, plant.params, plant.dt_s, 10)
    np.testing.assert_allclose(plant.step(x, u), reference, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(plant.step(x.T.copy().T, u), reference, rtol=1e-12, atol=1e-12)


def test_derived_parameters_are_derived_anew():
    bus = BusSuspension().with_parameters(body_mass_kg=3250.0)
    assert bus.parameters == BusSuspensionParams(body_mass_kg=3250.0)
    assert bus.params == BusSuspensionParams(body_mass_kg=3250.0).linear_params()
    pitch = AircraftPitch()
    scaled = pitch.with_parameters(B=np.array(pitch.params.B) * 1.3)
    np.testing.assert_allclose(scaled.linearize()[1], 1.3 * pitch.linearize()[1])


def test_unknown_or_invalid_parameters_are_named_in_one_line():
    with pytest.raises(ValueError, match=r"plant 'cartpole' has no parameter 'mass'; valid: ") as e:
        CartPole().with_parameters(mass=1.0)
    assert "mass_pole_kg" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="mass_pole_kg must be a positive number"):
        CartPole().with_parameters(mass_pole_kg=-0.1)
