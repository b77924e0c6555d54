"""Controllers: batched ``act(observations) -> plant inputs`` with ``reset``.

A controller sees what the task lets it observe, a batch of shape (B, d), and returns plant
inputs of shape (B, m). Stateful controllers (PID, filters) keep one state per episode of the
batch: :meth:`Controller.reset` starts B new episodes and :meth:`Controller.select` drops the
episodes that have ended, so row i always belongs to the same episode.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np


class Controller(ABC):
    """Base class of every controller, learned or designed."""

    @abstractmethod
    def act(self, observations: np.ndarray) -> np.ndarray:
        """Plant inputs (B, m) for a batch of observations (B, d)."""

    def reset(self, n_episodes: int) -> None:  # noqa: B027  (stateless by default)
        """Start ``n_episodes`` new episodes."""

    def select(self, keep: np.ndarray) -> None:  # noqa: B027  (stateless by default)
        """Keep only the episodes where the boolean mask ``keep`` is True."""

    @classmethod
    def stacked(cls, controllers: Sequence[Controller], sizes: Sequence[int]) -> Controller | None:
        """A faster equivalent of ``StackedController(controllers, sizes)`` for controllers all
        of this class (K greedy-Q networks in one batched forward), or ``None``: no fast path.

        It must give every block the inputs its controller gives alone, to the bit.
        """
        return None


class DiscreteController(Controller):
    """A controller that picks one of a task's K discrete actions (rows of ``actions``)."""

    def __init__(self, actions: np.ndarray) -> None:
        self.actions = np.asarray(actions, dtype=np.float64).reshape(len(actions), -1)

    @abstractmethod
    def act_index(self, observations: np.ndarray) -> np.ndarray:
        """Action indices (B,) in [0, K)."""

    def act(self, observations: np.ndarray) -> np.ndarray:
        return self.actions[self.act_index(observations)]


class ConstantController(Controller):
    """Applies the same input ``u`` in every cycle (useful for tests and open-loop checks)."""

    def __init__(self, u: np.ndarray | float) -> None:
        self.u = np.atleast_1d(np.asarray(u, dtype=np.float64))

    def act(self, observations: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.u, (len(observations), len(self.u))).copy()


class RandomController(DiscreteController):
    """Uniformly random actions from a discrete set, from an explicit Generator."""

    def __init__(self, actions: np.ndarray, rng: np.random.Generator) -> None:
        super().__init__(actions)
        self.rng = rng

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        return self.rng.integers(0, len(self.actions), size=len(observations))


class UniformRandomController(Controller):
    """Inputs drawn uniformly from the box [``low``, ``high``] (per input), from an explicit
    Generator: random exploration for learners with continuous inputs (NFQCA, DDPG)."""

    def __init__(self, low: np.ndarray, high: np.ndarray, rng: np.random.Generator) -> None:
        self.low = np.atleast_1d(np.asarray(low, dtype=np.float64))
        self.high = np.atleast_1d(np.asarray(high, dtype=np.float64))
        if self.low.shape != self.high.shape or not np.all(np.isfinite(self.low)):
            raise ValueError(f"need finite bounds of one shape, got {low!r} and {high!r}")
        if not np.all(np.isfinite(self.high)) or np.any(self.low > self.high):
            raise ValueError(f"need finite bounds with low <= high, got {low!r} and {high!r}")
        self.rng = rng

    def act(self, observations: np.ndarray) -> np.ndarray:
        return self.rng.uniform(self.low, self.high, size=(len(observations), len(self.low)))


class EpsilonGreedy(DiscreteController):
    """With probability ``epsilon`` a uniformly random action, else the wrapped controller's."""

    def __init__(
        self, greedy: DiscreteController, epsilon: float, rng: np.random.Generator
    ) -> None:
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"epsilon must lie in [0, 1], got {epsilon!r}")
        super().__init__(greedy.actions)
        self.greedy, self.epsilon, self.rng = greedy, float(epsilon), rng

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        index = self.greedy.act_index(observations)
        explore = self.rng.random(len(index)) < self.epsilon
        index[explore] = self.rng.integers(0, len(self.actions), size=int(explore.sum()))
        return index

    def reset(self, n_episodes: int) -> None:
        self.greedy.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.greedy.select(keep)

    @classmethod
    def stacked(cls, controllers: Sequence[Controller], sizes: Sequence[int]) -> Controller | None:
        """:class:`StackedEpsilonGreedy`: the greedy controllers stacked by their own fast
        path, each block's random actions drawn from its own Generator."""
        if not all(type(c) is EpsilonGreedy for c in controllers):
            return None
        return StackedEpsilonGreedy(controllers, sizes)  # type: ignore[arg-type]


class NearestAction(DiscreteController):
    """Maps any controller's continuous input onto the nearest of a discrete action set.

    The saturating wrapper that lets LQR or a PID run on a task with discrete actions (the
    +-10 N cart-pole): outputs beyond the set's range land on its end points.
    """

    def __init__(self, controller: Controller, actions: np.ndarray) -> None:
        super().__init__(actions)
        self.controller = controller

    def reset(self, n_episodes: int) -> None:
        self.controller.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.controller.select(keep)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        u = np.asarray(self.controller.act(observations), dtype=np.float64)
        u = u.reshape(len(observations), self.actions.shape[1])
        distance = np.sum((u[:, None, :] - self.actions[None, :, :]) ** 2, axis=2)
        return distance.argmin(axis=1)


def on_action_set(controller: Controller, actions: np.ndarray) -> DiscreteController:
    """``controller`` itself when it already chooses among discrete actions, else its inputs
    mapped onto the nearest of ``actions`` (:class:`NearestAction`)."""
    if isinstance(controller, DiscreteController):
        return controller
    return NearestAction(controller, actions)


class ClippedController(Controller):
    """Clips any controller's input to [``low``, ``high``] (m,), e.g. a task's input bounds."""

    def __init__(self, controller: Controller, low: np.ndarray, high: np.ndarray) -> None:
        self.controller = controller
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        if self.low.shape != self.high.shape or np.any(self.low > self.high):
            raise ValueError(f"need low <= high of one shape, got {self.low!r}, {self.high!r}")

    def reset(self, n_episodes: int) -> None:
        self.controller.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.controller.select(keep)

    def act(self, observations: np.ndarray) -> np.ndarray:
        u = np.asarray(self.controller.act(observations), dtype=np.float64)
        return np.clip(u.reshape(len(observations), -1), self.low, self.high)


class IncrementalOutput(Controller):
    """Runs a controller of the absolute input on a plant that integrates its input.

    With the integrating output of Riedmiller et al. 2009, case study II the plant input is a step
    delta U and the applied voltage U is a state the controller observes. A controller
    designed for U itself (a PI on the speed error, say) is turned into one for delta U by
    returning ``u_cmd - observations[:, index]``, clipped to ``[-max_step, max_step]``.
    """

    def __init__(self, controller: Controller, index: int, max_step: float = np.inf) -> None:
        if not max_step > 0:
            raise ValueError(f"max_step must be positive (inf: no limit), got {max_step!r}")
        self.controller, self.index, self.max_step = controller, int(index), float(max_step)

    def reset(self, n_episodes: int) -> None:
        self.controller.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.controller.select(keep)

    def act(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        u_cmd = np.asarray(self.controller.act(obs), dtype=np.float64).reshape(len(obs), -1)
        return np.clip(u_cmd - obs[:, [self.index]], -self.max_step, self.max_step)


class StackedController(Controller):
    """K controllers side by side: rows of consecutive blocks go to controller 0, 1, ..., K-1.

    How K policies run in one closed loop (:func:`loopfit.metrics.evaluate_many`): block k
    starts with ``sizes[k]`` episodes; :meth:`select` drops rows within each block, so block k
    always holds controller k's still-running episodes, in order. Each controller sees exactly
    the observations (B_k, d) it would see alone, so its inputs are those of a run of its own.
    Use :func:`stack_controllers` to get the fast path where there is one.
    """

    def __init__(self, controllers: Sequence[Controller], sizes: Sequence[int]) -> None:
        self.controllers = list(controllers)
        self.sizes = [int(s) for s in sizes]
        if len(self.sizes) != len(self.controllers) or any(s < 0 for s in self.sizes):
            raise ValueError(
                f"need one block size >= 0 per controller ({len(self.controllers)}), "
                f"got {list(sizes)}"
            )
        if len({id(c) for c in self.controllers}) != len(self.controllers):
            raise ValueError(
                "a controller appears twice; stack distinct objects (copy.deepcopy), as each "
                "keeps the state of its own block"
            )
        self.counts = np.array(self.sizes, np.int64)

    def reset(self, n_episodes: int) -> None:
        self._reset_counts(n_episodes)
        for c, s in zip(self.controllers, self.sizes, strict=True):
            c.reset(s)

    def _reset_counts(self, n_episodes: int) -> None:
        """Every block back to its full size, for ``n_episodes`` (all blocks) new episodes."""
        if n_episodes != sum(self.sizes):
            raise ValueError(
                f"this stack runs {sum(self.sizes)} episodes (blocks {self.sizes}), "
                f"asked for {n_episodes}"
            )
        self.counts = np.array(self.sizes, np.int64)

    def _block_masks(self, keep: np.ndarray) -> list[np.ndarray]:
        """The boolean mask ``keep`` of all rows split into each block's part."""
        return np.split(np.asarray(keep, bool), np.cumsum(self.counts)[:-1])

    def select(self, keep: np.ndarray) -> None:
        parts = self._block_masks(keep)
        for k, part in enumerate(parts):
            if self.counts[k] > 0:
                self.controllers[k].select(part)
                self.counts[k] = int(part.sum())

    def blocks(self, observations: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """(k, controller k's rows of ``observations``) for the blocks with rows left."""
        if len(observations) != self.counts.sum():
            raise ValueError(
                f"the stack holds {self.counts.sum()} episodes, got {len(observations)} rows"
            )
        blocks, end = [], 0
        for k, c in enumerate(self.counts):
            if c:
                blocks.append((k, observations[end : end + c]))
            end += c
        return blocks

    def act(self, observations: np.ndarray) -> np.ndarray:
        parts = [
            np.asarray(self.controllers[k].act(obs), dtype=np.float64).reshape(len(obs), -1)
            for k, obs in self.blocks(observations)
        ]
        return np.concatenate(parts) if parts else np.zeros((0, 0))


class StackedDiscreteController(StackedController, DiscreteController):
    """:class:`StackedController` of discrete controllers over one action set."""

    def __init__(self, controllers: Sequence[DiscreteController], sizes: Sequence[int]) -> None:
        StackedController.__init__(self, controllers, sizes)
        DiscreteController.__init__(self, controllers[0].actions)
        for c in controllers:
            if not np.array_equal(c.actions, self.actions):
                raise ValueError("stacked discrete controllers must share one action set")

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        parts = [self.controllers[k].act_index(obs) for k, obs in self.blocks(observations)]
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)

    def act(self, observations: np.ndarray) -> np.ndarray:
        return self.actions[self.act_index(observations)]


class StackedEpsilonGreedy(StackedDiscreteController):
    """K epsilon-greedy controllers over consecutive row blocks: their greedy controllers as
    one :func:`stack_controllers` (a batched forward where their class has one), then for
    each block the draws its :class:`EpsilonGreedy` makes alone, from its own Generator, in
    the same order; so every block acts as its controller alone does, to the bit."""

    def __init__(self, controllers: Sequence[EpsilonGreedy], sizes: Sequence[int]) -> None:
        super().__init__(controllers, sizes)
        self.greedy = stack_controllers([c.greedy for c in controllers], sizes)
        if not isinstance(self.greedy, DiscreteController):
            raise ValueError("stacked epsilon-greedy controllers need discrete greedy ones")

    def reset(self, n_episodes: int) -> None:
        self._reset_counts(n_episodes)
        self.greedy.reset(n_episodes)

    def select(self, keep: np.ndarray) -> None:
        self.counts = np.array([int(p.sum()) for p in self._block_masks(keep)], np.int64)
        self.greedy.select(keep)

    def act_index(self, observations: np.ndarray) -> np.ndarray:
        index = np.asarray(self.greedy.act_index(observations)).copy()  # type: ignore[union-attr]
        end = 0
        for k, count in enumerate(self.counts):
            if count:
                c: EpsilonGreedy = self.controllers[k]  # type: ignore[assignment]
                block = index[end : end + count]
                explore = c.rng.random(count) < c.epsilon
                block[explore] = c.rng.integers(0, len(c.actions), size=int(explore.sum()))
            end += count
        return index


def stack_controllers(controllers: Sequence[Controller], sizes: Sequence[int]) -> Controller:
    """K controllers as one over consecutive row blocks of ``sizes``: the class's fast path
    (:meth:`Controller.stacked`) when all are of one class that has one, else a
    :class:`StackedDiscreteController` (all discrete, one action set) or a
    :class:`StackedController`."""
    controllers = list(controllers)
    if not controllers:
        raise ValueError("need at least one controller to stack")
    kinds = {type(c) for c in controllers}
    if len(kinds) == 1:
        fast = kinds.pop().stacked(controllers, sizes)
        if fast is not None:
            return fast
    first = controllers[0]
    if all(
        isinstance(c, DiscreteController) and np.array_equal(c.actions, first.actions)
        for c in controllers
    ):
        return StackedDiscreteController(controllers, sizes)  # type: ignore[arg-type]
    return StackedController(controllers, sizes)
