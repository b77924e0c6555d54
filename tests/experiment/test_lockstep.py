"""Lockstep trials: each trial of a batch ends as it would running alone."""

import csv
import json

import numpy as np
import pytest

from loopfit.control import RandomController
from loopfit.data.store import read_transitions
from loopfit.experiment import LearnConfig, learn, learn_many
from loopfit.experiment.lockstep import fit_together, iterate_together
from loopfit.learn import NFQ, NFQConfig, RpropConfig
from loopfit.learn.fitting import FitResult, RpropFitter
from loopfit.learn.network import MLP, MLPSpec
from loopfit.learn.nfqca import NFQCAConfig
from loopfit.loop import run_episodes
from loopfit.tasks import make_task

SMALL = NFQConfig(rprop=RpropConfig(epochs=10))


def _config(seed: int, episodes: int = 6, settings: NFQConfig = SMALL) -> LearnConfig:
    return LearnConfig(task="cartpole-regulator", episodes=episodes, seed=seed, settings=settings)


def _metrics(path):
    with open(path / "metrics.csv", newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def _records(path):
    summary = json.loads((path / "summary.json").read_text())
    return {k: summary[k] for k in ("episodes", "cycles_total", "first_success", "best")}


@pytest.mark.parametrize("kernel", ["torch", "compiled"])
def test_a_trial_of_a_lockstep_batch_equals_it_run_alone(tmp_path, kernel):
    """With the torch kernel the trials are fitted one by one; with the compiled one all
    eight networks of a round in one ``fit_many``, and the solo run fits through it too."""
    settings = NFQConfig(rprop=RpropConfig(epochs=10, kernel=kernel))
    configs = [_config(seed, 3 if seed == 5 else 6, settings) for seed in range(8)]
    outs = [tmp_path / f"seed-{seed}" for seed in range(8)]
    seen = []
    summaries = learn_many(configs, outs, callback=lambda k, r: seen.append((k, r.episode)))
    alone = learn(configs[3], tmp_path / "alone")

    assert _metrics(outs[3]) == _metrics(tmp_path / "alone")
    assert _records(outs[3]) == _records(tmp_path / "alone")
    assert summaries[3].cycles_total == alone.cycles_total
    # the trial with fewer episodes dropped out after its third round
    assert len(_metrics(outs[5])) == 3 and summaries[5].episodes == 3
    assert [e for k, e in seen if k == 0] == [1, 2, 3, 4, 5, 6]
    assert sum(1 for k, _ in seen if k == 5) == 3
    assert len({s.seed for s in summaries}) == 8


@pytest.mark.parametrize(
    ("task", "options"),
    [
        # a designed prior, then rounds of one greedy and two exploring episodes
        ("cartpole-regulator", dict(prior="lqr", prior_episodes=3, epsilon=0.2)),
        # a stochastic task: every trial draws its own noise in the shared closed loop
        ("dcmotor-speed", dict(epsilon=0.3)),
    ],
)
def test_collections_run_together_give_each_trial_its_own_episodes(tmp_path, task, options):
    """The training episodes of the four trials run in one closed loop per round
    (``collect_round_together``), yet trial 2 collects the episodes it collects alone."""
    settings = NFQConfig(rprop=RpropConfig(epochs=5, kernel="compiled"))
    configs = [
        LearnConfig(
            task=task,
            episodes=9,
            seed=seed,
            settings=settings,
            episodes_per_round=3,
            greedy_per_round=1,
            **options,
        )
        for seed in range(4)
    ]
    outs = [tmp_path / f"seed-{seed}" for seed in range(4)]
    learn_many(configs, outs)
    learn(configs[2], tmp_path / "alone")

    assert _metrics(outs[2]) == _metrics(tmp_path / "alone")
    assert _records(outs[2]) == _records(tmp_path / "alone")
    together = read_transitions(outs[2] / "transitions.parquet")
    alone = read_transitions(tmp_path / "alone" / "transitions.parquet")
    for field in ("state", "action_index", "cost", "episode", "time", "failure"):
        np.testing.assert_array_equal(getattr(together, field), getattr(alone, field))
    other = read_transitions(outs[1] / "transitions.parquet")
    assert not np.array_equal(other.state[: len(alone)], alone.state[: len(other)])


def _nfqca_config(seed: int, actor_kernel: str) -> LearnConfig:
    settings = NFQCAConfig(
        critic_rprop=RpropConfig(epochs=10, kernel="compiled"),
        actor_rprop=RpropConfig(epochs=10, kernel=actor_kernel),
        reinitialise=True,
    )
    return LearnConfig(
        task="cartpole-regulator", learner="nfqca", episodes=4, seed=seed, settings=settings
    )


def test_nfqca_trials_in_lockstep_fit_their_critics_together_and_equal_their_solo_runs(
    tmp_path, monkeypatch
):
    """The critics of four NFQCA trials in one ``fit_many`` per iteration, the actors each
    by its own fit (the default kernel), every iteration: trial 1 equals its run alone in
    every column."""
    calls = []
    original = RpropFitter.fit_many
    monkeypatch.setattr(
        RpropFitter,
        "fit_many",
        lambda self, nets, *a, **k: calls.append(len(nets)) or original(self, nets, *a, **k),
    )
    configs = [_nfqca_config(seed, "torch") for seed in range(4)]
    outs = [tmp_path / f"seed-{seed}" for seed in range(4)]
    learn_many(configs, outs)
    assert calls == [4] * 4 * configs[0].iterations_per_episode  # the four critics together
    learn(configs[1], tmp_path / "alone")
    assert _metrics(outs[1]) == _metrics(tmp_path / "alone")
    assert _records(outs[1]) == _records(tmp_path / "alone")


def test_nfqca_actors_of_the_batched_kernel_are_fitted_together(tmp_path, monkeypatch):
    """With ``actor_rprop.kernel="compiled"`` the four actors are one ``fit_actors`` call per
    iteration; its float rounding differs from a fit alone, so the first round's policy and
    test agree with the solo run (later rounds' data may part)."""
    from loopfit.learn import nfqca

    sizes = []
    original = nfqca.fit_actors
    monkeypatch.setattr(
        nfqca, "fit_actors", lambda ls, obs: sizes.append(len(ls)) or original(ls, obs)
    )
    configs = [_nfqca_config(seed, "compiled") for seed in range(4)]
    outs = [tmp_path / f"seed-{seed}" for seed in range(4)]
    learn_many(configs, outs)
    assert sizes == [4] * 4 * configs[0].iterations_per_episode
    sizes.clear()
    learn(configs[2], tmp_path / "alone")
    assert sizes == [1] * 4 * configs[0].iterations_per_episode
    first, solo = _metrics(outs[2])[0], _metrics(tmp_path / "alone")[0]
    for column in ("episode_cycles", "episode_cost", "eval_failures", "eval_success"):
        assert first[column] == solo[column]
    assert float(first["nfq_mse"]) == pytest.approx(float(solo["nfq_mse"]), rel=1e-6)


def test_learn_many_resumes_every_directory(tmp_path):
    outs = [tmp_path / "a", tmp_path / "b"]
    learn_many([_config(0, 2), _config(1, 2)], outs)
    summaries = learn_many([_config(0, 3), _config(1, 3)], outs, resume=True)
    assert [s.episodes for s in summaries] == [3, 3]
    assert [len(_metrics(out)) for out in outs] == [3, 3]
    with pytest.raises(ValueError, match="one output folder per config"):
        learn_many([_config(0)], outs)


class _Batched:
    """A fitter with fit_many and the compiled kernel, recording its calls."""

    config = RpropConfig(kernel="compiled")

    def __init__(self) -> None:
        self.calls = 0

    def fit_many(self, nets, inputs, targets):
        self.calls += 1
        return [FitResult(0.0, float(len(x)), 0) for x in inputs]


class _OneByOne:
    def fit(self, net, inputs, targets):
        return FitResult(0.0, float(len(inputs)), 0)


def test_fit_together_uses_fit_many_with_the_compiled_kernel():
    nets = [MLP(MLPSpec(inputs=2, hidden=(3,), outputs=1)) for _ in range(2)]
    inputs = [np.zeros((4, 2)), np.zeros((5, 2))]
    targets = [np.zeros(4), np.zeros(5)]
    batched = _Batched()
    assert [r.final_mse for r in fit_together(batched, nets, inputs, targets)] == [4.0, 5.0]
    assert batched.calls == 1
    assert [r.final_mse for r in fit_together(_OneByOne(), nets, inputs, targets)] == [4.0, 5.0]


def _random_data(task, seed: int, episodes: int):
    rng = np.random.default_rng(seed)
    starts = task.sample_train_starts(rng, episodes)
    controller = RandomController(task.actions, rng)
    return run_episodes(task, controller, starts, task.train_cycles, rng=rng).transitions


def _state(learner: NFQ) -> list:
    return [
        (name, net.theta.numpy().tobytes(), net.input_mean.numpy().tobytes())
        for name, net in learner.networks().items()
    ]


@pytest.mark.parametrize("kernel", ["torch", "compiled"])
def test_learners_iterated_together_end_as_each_iterated_alone(kernel):
    """Three NFQ learners on data of three sizes (one re-initialising with two restarts, so
    its job fits several networks) after two iterations together: each one's networks are
    bit-equal to a twin's iterated alone, and so are the returned MSEs."""
    task = make_task("pole-balance")
    rprop = RpropConfig(epochs=10, kernel=kernel)
    configs = [
        NFQConfig(rprop=rprop),
        NFQConfig(rprop=rprop, reinitialise=True, restarts=2),
        NFQConfig(rprop=rprop),
    ]
    datasets = [_random_data(task, seed, n) for seed, n in ((0, 4), (1, 9), (2, 15))]
    assert len({len(d) for d in datasets}) == 3

    def learners():
        return [NFQ(task, c, seed=seed) for seed, c in enumerate(configs)]

    together, alone = learners(), learners()
    for _ in range(2):
        mse = iterate_together(together, datasets)
        assert mse == [a.iterate(d, 1) for a, d in zip(alone, datasets, strict=True)]
    for a, b in zip(together, alone, strict=True):
        assert a.iterations == b.iterations == 2
        assert _state(a) == _state(b)
    with pytest.raises(ValueError, match="one dataset per learner"):
        iterate_together(together, datasets[:2])
