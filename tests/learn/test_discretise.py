import json
import math

import numpy as np
import pytest

from loopfit.learn.discretise import DiscretiserSettings, StateDiscretiser

# seed 004's cart-pole bounds (appendix I): x, x_dot, theta, theta_dot
LOWER = (-4.8, -0.5, -math.radians(24.0), -math.radians(50.0))
UPPER = (4.8, 0.5, math.radians(24.0), math.radians(50.0))


def seed004_discretize(obs, buckets, lower, upper):
    """Seed 004's ``discretize_state``, transcribed literally (one observation)."""
    discretized = []
    for i in range(len(obs)):
        scaling = (obs[i] + abs(lower[i])) / (upper[i] - lower[i])
        new_obs = int(round((buckets[i] - 1) * scaling))  # noqa: RUF046  (as in the seed)
        new_obs = min(buckets[i] - 1, max(0, new_obs))
        discretized.append(new_obs)
    return tuple(discretized)


def test_bounds_rule_by_hand_and_the_flat_index():
    d = StateDiscretiser.from_bounds((3, 3, 6, 3), LOWER, UPPER)
    obs = np.array(
        [
            [0.0, 0.0, 0.0, 0.0],  # 1, 1, round(2.5) = 2 (half to even, as Python), 1
            [-3.0, 0.3, 0.1, 0.5],  # round(0.375)=0, round(1.6)=2, round(3.097)=3, round(1.573)=2
            [1.2, -0.2, -0.2, -0.5],  # round(1.25)=1, round(0.6)=1, round(1.306)=1, round(0.427)=0
        ]
    )
    expected = np.array([[1, 1, 2, 1], [0, 2, 3, 2], [1, 1, 1, 0]])
    np.testing.assert_array_equal(d.buckets(obs), expected)
    # C order over (3, 3, 6, 3): ((b0 * 3 + b1) * 6 + b2) * 3 + b3
    assert d(obs).tolist() == [((1 * 3 + 1) * 6 + 2) * 3 + 1, ((0 * 3 + 2) * 6 + 3) * 3 + 2, 75]
    np.testing.assert_array_equal(d.unravel(d(obs)), expected)
    assert d.n_cells == 162


def test_bounds_rule_matches_seed_004_code_and_clips_out_of_range_values():
    buckets = (3, 3, 3, 6)
    d = StateDiscretiser.from_bounds(buckets, LOWER, UPPER)
    rng = np.random.default_rng(4)
    obs = rng.uniform(-2, 2, size=(500, 4)) * np.array(UPPER)  # half of them out of bounds
    obs[:5] = [[0, 0, 0, 0], [100, 100, 100, 100], [-100, -100, -100, -100], UPPER, LOWER]
    ours = d.buckets(obs)
    theirs = np.array([seed004_discretize(o, buckets, LOWER, UPPER) for o in obs])
    np.testing.assert_array_equal(ours, theirs)
    assert ours[1].tolist() == [2, 2, 2, 5] and ours[2].tolist() == [0, 0, 0, 0]


def test_a_variable_with_one_bucket_is_left_out():
    d = StateDiscretiser.from_bounds((1, 1, 6, 3), (math.nan, -math.inf, *LOWER[2:]), UPPER)
    a = np.array([[0.0, 0.0, 0.05, 0.1], [2.0, -9.0, 0.05, 0.1]])
    assert d.buckets(a)[:, :2].tolist() == [[0, 0], [0, 0]]
    assert d(a)[0] == d(a)[1] and d.n_cells == 18


def test_explicit_edges():
    d = StateDiscretiser.from_edges(((-1.0, 0.0, 1.0), ()))
    obs = np.array([[-2.0, 5.0], [-1.0, 0.0], [0.5, 1.0], [1.0, 2.0], [7.0, -3.0]])
    assert d.buckets(obs)[:, 0].tolist() == [0, 1, 2, 3, 3]  # [e_j, e_j+1), beyond: edge buckets
    assert d.buckets(obs)[:, 1].tolist() == [0] * 5 and d.shape == (4, 1)


def test_onehot_observations_are_their_argmax():
    d = StateDiscretiser.onehot(500)
    cells = np.array([3, 0, 499, 42])
    assert d(np.eye(500)[cells]).tolist() == cells.tolist()
    assert d.n_cells == 500 and d.unravel(cells)[:, 0].tolist() == cells.tolist()


def test_settings_round_trip_through_json():
    for settings in (
        DiscretiserSettings("bounds", (3, 3, 6, 3), LOWER, UPPER),
        DiscretiserSettings("edges", edges=((-1.0, 1.0), ())),
        DiscretiserSettings("onehot", categories=500),
    ):
        again = DiscretiserSettings.from_dict(json.loads(json.dumps(settings.to_dict())))
        assert again == settings


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(mode="boxes"), "must be one of bounds, edges, onehot; got 'boxes'"),
        (dict(buckets=(3, 0), lower=(0, 0), upper=(1, 1)), "buckets[1] must be >= 1"),
        (dict(buckets=(3, 3), lower=(0, 1), upper=(1, 1)), "lower 1.0, upper 1.0"),
        (dict(buckets=(3, 3), lower=(0,), upper=(1, 1)), "got 2 buckets, 1 lower"),
        (dict(buckets=(3.5,), lower=(0,), upper=(1,)), "list of integers, got [3.5]"),
        (dict(buckets=(3,), lower=("a",), upper=(1,)), "lower must be a list of numbers"),
        (dict(buckets=()), "needs buckets for at least one variable"),
        (dict(mode="edges", edges=((1.0, 0.0),)), "edges[0] must be finite and strictly"),
        (dict(mode="edges"), "needs a list of inner bin edges"),
        (dict(mode="onehot", categories=1), "categories >= 2"),
    ],
)
def test_bad_settings_name_the_value_and_what_is_valid(kwargs, message):
    with pytest.raises(ValueError) as error:
        DiscretiserSettings(**kwargs)
    assert message in str(error.value)


def test_bad_observations_are_clear_errors():
    d = StateDiscretiser.from_bounds((3, 3), (-1, -1), (1, 1))
    with pytest.raises(ValueError, match=r"shape \(B, 2\), got \(3, 4\)"):
        d(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="observation 1 is not finite"):
        d(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match=r"cells must lie in \[0, 9\)"):
        d.unravel(np.array([9]))
