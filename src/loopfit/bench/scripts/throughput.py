"""Plant throughput: cart-pole state-steps per second, loopfit beside Gymnasium CartPole-v1.

Run with ``loopfit bench throughput`` (or ``python -m loopfit.bench.scripts.throughput``). In
one process, on one core, with the same explicit Euler update (Gymnasium's ``tau = 0.02``):

* loopfit ``CartPole(integrator=Integrator("euler", 1)).step`` on a batch of B states, and the
  RK4 default (10 substeps, 40 derivative evaluations per step) beside it;
* loopfit's ``TaskVectorEnv`` (the Gymnasium vector API over the same plant, with costs,
  termination and autoreset);
* Gymnasium's single ``CartPole-v1`` environment (unwrapped, and as ``gymnasium.make`` returns
  it), stepped B times;
* Gymnasium's native vector environment (``CartPoleVectorEnv`` through ``make_vec`` with
  ``vectorization_mode="vector_entry_point"``) at the same B.

Each figure is the best of ``--repeats`` timed loops of at least ``--min-steps`` state-steps.
Writes ``bench/results/throughput.json`` and prints a Markdown table with the ratios.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from loopfit.experiment.rundir import environment_info
from loopfit.plants import CartPole, Integrator
from loopfit.tasks import TaskVectorEnv

BATCHES = (1, 64, 4096)


def _rate(step: Callable[[], None], batch: int, min_steps: int, repeats: int) -> float:
    """Best state-steps per second of ``step`` (which advances ``batch`` states)."""
    calls = max(1, min_steps // batch)
    step()  # warm-up (compilation, caches)
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            step()
        best = max(best, calls * batch / (time.perf_counter() - start))
    return best


def _states(batch: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.05, 0.05, size=(batch, 4))
    u = np.where(rng.random((batch, 1)) < 0.5, -10.0, 10.0)
    return x, u


def loopfit_plant(batch: int, method: str, min_steps: int, repeats: int) -> float:
    plant = CartPole(integrator=Integrator(method, 1 if method == "euler" else 10))  # type: ignore[arg-type]
    x, u = _states(batch)
    return _rate(lambda: plant.step(x, u), batch, min_steps, repeats)


def loopfit_vector_env(batch: int, min_steps: int, repeats: int) -> float:
    env = TaskVectorEnv("cartpole-balance", num_envs=batch)
    env.reset(seed=0)
    actions = np.random.default_rng(1).integers(0, 2, size=batch)
    return _rate(lambda: env.step(actions), batch, min_steps, repeats)


def gymnasium_single(batch: int, wrapped: bool, min_steps: int, repeats: int) -> float:
    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    raw = env.unwrapped
    x, _ = _states(batch)
    actions = np.random.default_rng(1).integers(0, 2, size=batch).tolist()

    def step_unwrapped() -> None:  # the same states as loopfit's batch, one after the other
        for i in range(batch):
            raw.state = x[i]
            raw.steps_beyond_terminated = None
            raw.step(actions[i])

    def step_wrapped() -> None:
        for i in range(batch):
            _, _, terminated, truncated, _ = env.step(actions[i])
            if terminated or truncated:
                env.reset()

    return _rate(step_wrapped if wrapped else step_unwrapped, batch, min_steps, repeats)


def gymnasium_vector(batch: int, min_steps: int, repeats: int) -> float:
    env = gym.make_vec("CartPole-v1", num_envs=batch, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    actions = np.random.default_rng(1).integers(0, 2, size=batch)
    return _rate(lambda: env.step(actions), batch, min_steps, repeats)


def parity() -> float:
    """Largest difference between loopfit's Euler step and Gymnasium's over 1000 states."""
    plant = CartPole(integrator=Integrator("euler", 1))
    raw = gym.make("CartPole-v1").unwrapped
    raw.reset(seed=0)
    x, u = _states(1000)
    ours = plant.step(x, u)
    worst = 0.0
    for i in range(len(x)):
        raw.state = x[i]
        raw.steps_beyond_terminated = None
        raw.step(int(u[i, 0] > 0))
        worst = max(worst, float(np.abs(np.asarray(raw.state) - ours[i]).max()))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps, one repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--min-steps", type=int, default=200_000)
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    args = parser.parse_args()
    repeats = 1 if args.quick else args.repeats
    min_steps = 2_000 if args.quick else args.min_steps
    rows = []
    for batch in BATCHES:
        single_steps = min(min_steps, 50_000)  # the Python loops are slow; fewer steps suffice
        row = {
            "batch": batch,
            "loopfit_euler": loopfit_plant(batch, "euler", min_steps, repeats),
            "loopfit_rk4": loopfit_plant(batch, "rk4", min_steps, repeats),
            "loopfit_vector_env": loopfit_vector_env(batch, min_steps, repeats),
            "gymnasium_single_unwrapped": gymnasium_single(batch, False, single_steps, repeats),
            "gymnasium_single_make": gymnasium_single(batch, True, single_steps, repeats),
            "gymnasium_vector": gymnasium_vector(batch, min_steps, repeats),
        }
        rows.append(row)
        print(
            f"batch {batch}: " + ", ".join(f"{k} {v:,.0f}" for k, v in row.items() if k != "batch"),
            flush=True,
        )
    result = {
        "benchmark": "throughput",
        "date": time.strftime("%Y-%m-%d"),
        "environment": environment_info(),
        "quick": args.quick,
        "unit": "state-steps per second, one core",
        "euler_parity_max_abs_difference": parity(),
        "rows": rows,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    name = "throughput-quick.json" if args.quick else "throughput.json"
    (args.out / name).write_text(json.dumps(result, indent=2))
    print(table(result))


def table(result: dict) -> str:
    lines = [
        "| batch | loopfit Euler | loopfit RK4 (10 substeps) | loopfit TaskVectorEnv | "
        "Gymnasium single env (unwrapped / make) | Gymnasium native vector env | "
        "Euler vs single (make) | Euler vs vector |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['batch']} | {r['loopfit_euler']:,.0f} | {r['loopfit_rk4']:,.0f} | "
            f"{r['loopfit_vector_env']:,.0f} | {r['gymnasium_single_unwrapped']:,.0f} / "
            f"{r['gymnasium_single_make']:,.0f} | {r['gymnasium_vector']:,.0f} | "
            f"{r['loopfit_euler'] / r['gymnasium_single_make']:.1f}x | "
            f"{r['loopfit_euler'] / r['gymnasium_vector']:.1f}x |"
        )
    lines.append("")
    lines.append(
        f"Euler parity with Gymnasium over 1000 states: max abs difference "
        f"{result['euler_parity_max_abs_difference']:.1e}"
    )
    return "\n".join(lines)


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
