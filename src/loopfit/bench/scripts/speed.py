"""Speed benchmarks: NFQ iteration (300 Rprop epochs) and batched policy evaluation.

Run with ``loopfit bench speed`` (or ``python -m loopfit.bench.scripts.speed``). Every figure
is measured on one core (one torch thread) in the same process, beside a plain eager PyTorch
loop (``nn.Sequential`` of ``nn.Linear`` + ``nn.Sigmoid``, autograd, ``torch.optim.Rprop``)
doing the same arithmetic, so the ratio holds across machines even where the seconds do not.
The batched fitting of many networks (``RpropFitter.fit_many``) is timed beside the same fits
one by one and beside a float32 matrix-multiply probe of the core's arithmetic peak.

Writes ``bench/results/speed.json`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import dataclasses
import json
import platform
import pstats
import time
from pathlib import Path

import numpy as np
import torch

from loopfit.bench.arithmetic import fit_flops, matmul_peak, seconds
from loopfit.bench.scripts import nfq_cartpole_regulator, nfq_mountaincar, quadrotor_study
from loopfit.control.baselines import lqr_design
from loopfit.experiment import LearnConfig, learn
from loopfit.experiment.lockstep import learn_many
from loopfit.experiment.rundir import environment_info
from loopfit.learn import MLP, MLPSpec, RpropConfig, RpropFitter
from loopfit.learn.nfq import GreedyQController
from loopfit.metrics import evaluate, evaluate_many
from loopfit.plants.mountain_car import MountainCar
from loopfit.plants.quadrotor import Quadrotor
from loopfit.tasks import Box, make_task


def _eager_reference(
    inputs: np.ndarray, targets: np.ndarray, hidden: tuple[int, ...], epochs: int
) -> float:
    sizes = (inputs.shape[1], *hidden, 1)
    layers: list[torch.nn.Module] = []
    for i, o in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [torch.nn.Linear(i, o), torch.nn.Sigmoid()]
    net = torch.nn.Sequential(*layers)
    x = torch.as_tensor(inputs, dtype=torch.float32)
    y = torch.as_tensor(targets, dtype=torch.float32).reshape(-1, 1)
    opt = torch.optim.Rprop(net.parameters(), lr=0.1, etas=(0.5, 1.2), step_sizes=(1e-6, 50))
    start = time.perf_counter()
    for _ in range(epochs):
        opt.zero_grad()
        torch.nn.functional.mse_loss(net(x), y).backward()
        opt.step()
    return time.perf_counter() - start


def _ours(inputs: np.ndarray, targets: np.ndarray, hidden: tuple[int, ...], epochs: int) -> float:
    net = MLP(MLPSpec(inputs.shape[1], hidden), torch.Generator().manual_seed(0))
    net.set_input_scaling(inputs.mean(0), inputs.std(0), keep_function=False)
    fitter = RpropFitter(RpropConfig(epochs=epochs))
    start = time.perf_counter()
    fitter.fit(net, inputs, targets)
    return time.perf_counter() - start


def fit_timings(
    sizes: list[int], hiddens: list[tuple[int, ...]], epochs: int, repeats: int
) -> list[dict]:
    rng = np.random.default_rng(0)
    rows = []
    for hidden in hiddens:
        for n in sizes:
            inputs = rng.normal(size=(n, 5))
            targets = 1 / (1 + np.exp(-inputs[:, 0] * inputs[:, 2])) * 0.5
            _ours(inputs[:1000], targets[:1000], hidden, 5)  # warm-up
            ours = min(_ours(inputs, targets, hidden, epochs) for _ in range(repeats))
            eager = min(_eager_reference(inputs, targets, hidden, epochs) for _ in range(repeats))
            rows.append(
                {
                    "network": "-".join(map(str, (5, *hidden, 1))),
                    "patterns": n,
                    "epochs": epochs,
                    "loopfit_s": ours,
                    "eager_pytorch_s": eager,
                    "speedup": eager / ours,
                }
            )
    return rows


def batched_fit_timing(n_nets: int, patterns: int, epochs: int, repeats: int) -> dict:
    """``n_nets`` 5-5-5-1 networks, each on its own ``patterns`` patterns, ``epochs`` Rprop
    epochs: ``fit_many`` of all beside ``fit`` one by one, one network each way, and the
    matmul probe; the FLOP rate of each as a fraction of the probe's."""
    rng = np.random.default_rng(1)
    inputs = [rng.normal(size=(patterns, 5)) for _ in range(n_nets)]
    targets = [1 / (1 + np.exp(-x[:, 0] * x[:, 2])) * 0.5 for x in inputs]
    fitter = RpropFitter(RpropConfig(epochs=epochs))

    def nets(k: int) -> list[MLP]:
        out = []
        for x in inputs[:k]:
            net = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(0))
            net.set_input_scaling(x.mean(0), x.std(0), keep_function=False)
            out.append(net)
        return out

    fitter.fit_many(nets(1), [inputs[0][:500]], [targets[0][:500]])  # load the kernel

    def best(run) -> float:
        return min(seconds(run) for _ in range(repeats))

    one, all_nets = nets(1), nets(n_nets)
    timings = {
        "single_fit_s": best(lambda: fitter.fit(one[0].copy(), inputs[0], targets[0])),
        "single_fit_many_s": best(
            lambda: fitter.fit_many([one[0].copy()], inputs[:1], targets[:1])
        ),
        "one_by_one_s": best(
            lambda: [
                fitter.fit(n.copy(), x, y)
                for n, x, y in zip(all_nets, inputs, targets, strict=True)
            ]
        ),
        "batched_s": best(lambda: fitter.fit_many([n.copy() for n in all_nets], inputs, targets)),
    }
    flops = fit_flops((5, 5, 5, 1), patterns, epochs)
    peak = matmul_peak(repeats)
    fraction = {
        "single_fit": flops / timings["single_fit_s"] / peak,
        "single_fit_many": flops / timings["single_fit_many_s"] / peak,
        "one_by_one": n_nets * flops / timings["one_by_one_s"] / peak,
        "batched": n_nets * flops / timings["batched_s"] / peak,
    }
    return {
        "networks": n_nets,
        "patterns": patterns,
        "epochs": epochs,
        **timings,
        "flops_per_fit": flops,
        "matmul_peak_flop_s": peak,
        "fraction_of_peak": fraction,
    }


def evaluation_timing(repeats: int) -> dict:
    """One greedy 5-5-5-1 policy on the full test set, 1000 starts x 3000 cycles, no early end.

    The working set is widened so no episode fails: every one of the 3,000,000 plant steps
    (RK4, 10 substeps) and network evaluations is done, the worst case of the paper's protocol.
    """
    task = make_task("cartpole-regulator")
    wide = Box((-np.inf,) * 4, (np.inf,) * 4)
    task = dataclasses.replace(task, working=wide)
    net = MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(0))
    controller = GreedyQController(net, task.actions)
    evaluate(task, controller, task.test_start_states(10), cycles=10)  # compile the kernel
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        evaluate(task, controller)
        times.append(time.perf_counter() - start)
    return {"starts": task.n_test_starts, "cycles": task.test_cycles, "seconds": min(times)}


def bang_bang_q_network(gains: np.ndarray, sharpness: float = 20.0) -> MLP:
    """A 5-5-5-1 Q network whose greedy cart-pole action is 10 N * sign(gains . o).

    Layer 1: p = sigma(M g.o) ~ [g.o > 0], q = sigma(2 a / 10 N) ~ [a > 0]; layer 2 the two
    mismatches [p and not q], [q and not p]; the output is high (costly) on a mismatch. With
    LQR gains it succeeds on the regulator and chatters on the switching surface g.o = 0,
    where the two actions nearly tie: the hard case for a batched forward.
    """
    net = MLP(MLPSpec(5, (5, 5)))
    net.theta.zero_()
    (W1, _), (W2, b2), (W3, b3) = net.layers()
    W1[0, :4] = torch.as_tensor(sharpness * np.asarray(gains), dtype=torch.float32)
    W1[1, 4] = 2.0
    W2[0, 0], W2[0, 1], b2[0] = 20.0, -20.0, -10.0
    W2[1, 0], W2[1, 1], b2[1] = -20.0, 20.0, -10.0
    W3[0, 0], W3[0, 1], b3[0] = 10.0, 10.0, -5.0
    return net


def lockstep_profile(trials: int, episodes: int, kernel: str, out: str | Path) -> dict:
    """Where the time of ``trials`` Table 3 trials in lockstep goes (cProfile, one thread).

    The recorded Table 3 setting with Rprop ``kernel``, seeds 0..trials-1, the first
    ``episodes`` episodes, run directories under ``out``; the wall time and the cumulative
    seconds of the rounds' fits, tests, collection and records, and of torch's Rprop step.
    """
    setting = copy.deepcopy(nfq_cartpole_regulator.SETTING)
    setting["nfq"]["rprop"] = {"kernel": kernel}
    configs = [
        LearnConfig.from_dict(
            {**setting, "task": "cartpole-regulator", "episodes": episodes, "seed": seed}
        )
        for seed in range(trials)
    ]
    profile = cProfile.Profile()
    started = time.perf_counter()
    profile.enable()
    learn_many(configs, [Path(out) / f"seed-{seed}" for seed in range(trials)], force=True)
    profile.disable()
    wall = time.perf_counter() - started
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]

    def cumulative(function: str, module: str = "") -> float:
        return sum(v[3] for k, v in stats.items() if k[2] == function and module in k[0])

    return {
        "trials": trials,
        "episodes": episodes,
        "kernel": kernel,
        "wall_s": wall,
        "fits_s": cumulative("fit_round"),
        "tests_s": cumulative("evaluate_round"),
        "collection_s": cumulative("collect", "run.py")
        + cumulative("collect_round_together", "lockstep.py"),
        "records_s": cumulative("record", "run.py"),
        "torch_rprop_step_s": cumulative("step", "rprop.py"),
    }


def batched_evaluation_timing(n_policies: int = 20, n_starts: int | None = None) -> list[dict]:
    """K = ``n_policies`` greedy 5-5-5-1 policies on the regulator's test set (1000 starts x
    3000 cycles): one by one (:func:`evaluate`) and all at once (:func:`evaluate_many`), same
    process, evaluations checked equal field by field.

    Two sets: random networks with the working set widened (no episode fails, every step is
    done, as :func:`evaluation_timing`), and bang-bang networks of reweighted LQR gains
    (:func:`bang_bang_q_network`) on the task itself, which all succeed, run all 3000 cycles
    and nearly tie often (the rows the batched forward must recompute per network).
    """
    task = make_task("cartpole-regulator")
    wide = dataclasses.replace(task, working=Box((-np.inf,) * 4, (np.inf,) * 4))
    rng = np.random.default_rng(0)
    lqr = -lqr_design(task).K.ravel()
    sets = {
        "random, working set widened": (
            wide,
            [MLP(MLPSpec(5, (5, 5)), torch.Generator().manual_seed(s)) for s in range(n_policies)],
        ),
        "bang-bang, reweighted LQR gains": (
            task,
            [
                bang_bang_q_network(lqr * rng.uniform(0.8, 1.25, 4), rng.uniform(5, 50))
                for _ in range(n_policies)
            ],
        ),
    }
    starts = task.test_start_states(n_starts)
    warm = [
        GreedyQController(net, task.actions) for net in sets["random, working set widened"][1][:2]
    ]
    evaluate_many(wide, warm, starts[:10], cycles=10)  # compile the kernels
    rows = []
    for name, (t, nets) in sets.items():
        policies = [GreedyQController(net, task.actions) for net in nets]
        start = time.perf_counter()
        alone = [evaluate(t, p, starts, stop_on_failure=True) for p in policies]
        one_by_one = time.perf_counter() - start
        start = time.perf_counter()
        together = evaluate_many(t, policies, starts, stop_on_failure=True)
        batched = time.perf_counter() - start
        rows.append(
            {
                "policies": name,
                "k": len(policies),
                "starts": len(starts),
                "cycles": t.test_cycles,
                "successes": sum(e.success for e in alone),
                "one_by_one_s": one_by_one,
                "batched_s": batched,
                "equal": together == alone,
            }
        )
    return rows


def _timed(plant_class: type, compiled: bool, run) -> float:
    """Seconds of ``run()`` with ``plant_class``'s compiled step, or with its numpy step."""
    compiled_step = plant_class.step
    if not compiled:
        plant_class.step = plant_class.numpy_step
    try:
        start = time.perf_counter()
        run()
        return time.perf_counter() - start
    finally:
        plant_class.step = compiled_step


def _learning_both_ways(plant_class: type, settings: dict) -> dict:
    """One learning run (``settings``, a LearnConfig mapping) with the compiled step and with
    the numpy step: both timings, and whether the metrics agree in every column but the wall
    time (the two steps give the same bits, so they must)."""
    import tempfile

    config = LearnConfig.from_dict(settings)
    seconds, metrics = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for compiled in (True, False):
            out = Path(tmp) / str(compiled)
            seconds[compiled] = _timed(
                plant_class, compiled, lambda out=out: learn(config, out, force=True)
            )
            rows = (out / "metrics.csv").read_text().splitlines()
            metrics[compiled] = [row.rsplit(",", 1)[0] for row in rows]  # less the wall time
    return {
        "episodes": config.episodes,
        "compiled_s": seconds[True],
        "numpy_s": seconds[False],
        "metrics_equal": metrics[True] == metrics[False],
    }


def mountaincar_timing(episodes: int) -> dict:
    """The car on the hill with its compiled plant step beside the numpy one, in one process.

    (1) One greedy 3-5-5-1 policy on Table 2's 1000 test starts for the task's 300 test
    cycles, the goal and failure switched off so every step is done. (2) The first
    ``episodes`` episodes of a Table 2 trial (the recorded setting,
    ``bench/configs/nfq-mountaincar.yaml``, seed 0), whose metrics must agree to the bit: the
    two steps give the same states (tests/plants/test_mountain_car.py).
    """
    task = make_task("mountaincar")
    unbounded = Box((-np.inf,) * 2, (np.inf,) * 2)
    endless = dataclasses.replace(task, working=unbounded, goal=None, failure_regions=())
    net = MLP(MLPSpec(3, (5, 5)), torch.Generator().manual_seed(0))
    controller = GreedyQController(net, task.actions)
    evaluate(endless, controller, endless.test_start_states(10), cycles=10)  # compile
    evaluation = {
        c: _timed(MountainCar, c, lambda: evaluate(endless, controller)) for c in (True, False)
    }
    overrides = copy.deepcopy(nfq_mountaincar.SETTING)
    trial = _learning_both_ways(
        MountainCar, {**overrides, "task": "mountaincar", "episodes": episodes, "seed": 0}
    )
    return {
        "starts": task.n_test_starts,
        "cycles": task.test_cycles,
        "evaluation_compiled_s": evaluation[True],
        "evaluation_numpy_s": evaluation[False],
        "trial_episodes": trial["episodes"],
        "trial_compiled_s": trial["compiled_s"],
        "trial_numpy_s": trial["numpy_s"],
        "trial_metrics_equal": trial["metrics_equal"],
    }


def quadrotor_timing(episodes: int) -> dict:
    """The first ``episodes`` episodes of the quadrotor study's ``NFQ delta precise`` learner
    (seed 0, its 20 PID episodes first) with the compiled quadrotor step and the numpy one."""
    task, settings = quadrotor_study.LEARNERS["NFQ delta precise"]
    return {
        "learner": "NFQ delta precise",
        **_learning_both_ways(
            Quadrotor, {**settings, "task": task, "episodes": episodes, "seed": 0}
        ),
    }


def table(result: dict) -> str:
    """The stored timings as Markdown: one row per network and pattern count, then the
    evaluation of one policy on the full test set."""
    lines = [
        "| network | patterns | loopfit [s] | eager PyTorch [s] | speed-up |",
        "|---|---|---|---|---|",
    ]
    for r in result["fit"]:
        lines.append(
            f"| {r['network']} | {r['patterns']:,} | {r['loopfit_s']:.3f} | "
            f"{r['eager_pytorch_s']:.3f} | {r['speedup']:.1f}x |"
        )
    ev = result["evaluation"]
    epochs = sorted({r["epochs"] for r in result["fit"]})
    lines += [
        "",
        f"({', '.join(map(str, epochs))} Rprop epochs per fit; evaluation of one policy, "
        f"{ev['starts']} starts x {ev['cycles']} cycles: {ev['seconds']:.2f} s; measured "
        f"{result['date']})",
    ]
    lines += _batched_fit_table(result.get("batched_fit"))  # absent before 2026-12-19
    car = result.get("mountaincar")  # absent from results of before 2026-12-18
    if car:
        lines += [
            "",
            "| plant step | compiled [s] | numpy [s] | speed-up |",
            "|---|---|---|---|",
            f"| one policy, {car['starts']} starts x {car['cycles']} cycles | "
            f"{car['evaluation_compiled_s']:.2f} | {car['evaluation_numpy_s']:.2f} | "
            f"{car['evaluation_numpy_s'] / car['evaluation_compiled_s']:.1f}x |",
            f"| Table 2 trial, first {car['trial_episodes']} episodes (seed 0) | "
            f"{car['trial_compiled_s']:.1f} | {car['trial_numpy_s']:.1f} | "
            f"{car['trial_numpy_s'] / car['trial_compiled_s']:.1f}x |",
        ]
        equal = [car["trial_metrics_equal"]]
        quad = result.get("quadrotor")
        if quad:
            lines.append(
                f"| quadrotor study, {quad['learner']}, first {quad['episodes']} episodes "
                f"(seed 0) | {quad['compiled_s']:.1f} | {quad['numpy_s']:.1f} | "
                f"{quad['numpy_s'] / quad['compiled_s']:.1f}x |"
            )
            equal.append(quad["metrics_equal"])
        lines += [
            "",
            "each learning run's metrics with both steps equal to the bit: "
            + ("yes" if all(equal) else "**no**"),
        ]
    lines += _batched_evaluation_table(result.get("batched_evaluation"))
    return "\n".join(lines)


def _batched_fit_table(b: dict | None) -> list[str]:
    """The batched fitting's rows: seconds, speed-up over ``fit`` and fraction of peak."""
    if not b:
        return []
    n, share = b["networks"], b["fraction_of_peak"]
    base = b["single_fit_s"]
    rows = [
        ("one network, `fit` (torch)", base, base, share["single_fit"]),
        ("one network, `fit_many`", b["single_fit_many_s"], base, share["single_fit_many"]),
        (f"{n} networks, `fit` one by one", b["one_by_one_s"], n * base, share["one_by_one"]),
        (f"{n} networks, one `fit_many`", b["batched_s"], n * base, share["batched"]),
    ]
    lines = [
        "",
        f"| 5-5-5-1, {b['patterns']:,} patterns each, {b['epochs']} Rprop epochs | seconds "
        "| speed-up over `fit` | share of the matmul peak |",
        "|---|---|---|---|",
    ]
    for name, took, reference, fraction in rows:
        lines.append(f"| {name} | {took:.3f} | {reference / took:.1f}x | {100 * fraction:.1f} % |")
    lines += [
        "",
        f"({b['flops_per_fit'] / 1e9:.2f} GFLOP of matrix products per fit; the core's "
        f"float32 peak by a 1024 x 1024 matrix product: {b['matmul_peak_flop_s'] / 1e9:.1f} "
        "GFLOP/s)",
    ]
    return lines


def _batched_evaluation_table(rows: list[dict] | None) -> list[str]:
    """The section of :func:`batched_evaluation_timing` (absent from results before
    2026-12-19)."""
    if not rows:
        return []
    lines = [
        "",
        "| K policies, test set | successes | one by one [s] | batched [s] | speed-up | equal |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['k']} {r['policies']}, {r['starts']} starts x {r['cycles']} cycles | "
            f"{r['successes']} | {r['one_by_one_s']:.1f} | {r['batched_s']:.1f} | "
            f"{r['one_by_one_s'] / r['batched_s']:.1f}x | {'yes' if r['equal'] else '**no**'} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, one repeat")
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    sizes = [1000, 3000] if args.quick else [1000, 10_000, 30_000, 100_000]
    hiddens = [(5, 5)] if args.quick else [(5, 5), (20, 20)]
    epochs = 20 if args.quick else 300
    repeats = 1 if args.quick else 3
    result = {
        "benchmark": "speed",
        "date": time.strftime("%Y-%m-%d"),
        "machine": platform.processor() or platform.machine(),
        "environment": environment_info(),
        "quick": args.quick,
        "fit": fit_timings(sizes, hiddens, epochs, repeats),
        "batched_fit": batched_fit_timing(
            4 if args.quick else 20, 3000 if args.quick else 30_000, epochs, repeats
        ),
        "evaluation": evaluation_timing(1 if args.quick else 3),
        "mountaincar": mountaincar_timing(3 if args.quick else 40),
        "quadrotor": quadrotor_timing(2 if args.quick else 25),
        "batched_evaluation": batched_evaluation_timing(*((3, 100) if args.quick else (20,))),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / ("speed-quick.json" if args.quick else "speed.json")).write_text(
        json.dumps(result, indent=2)
    )
    print(table(result))


render = table
"""The table of the stored results (the registry's renderer: :mod:`loopfit.bench.tables`)."""


if __name__ == "__main__":
    main()
