"""The registered benchmark protocols: every published result loopfit reproduces, by name.

Each :class:`Protocol` names its script module in :mod:`loopfit.bench.scripts`
(``nfq-pole-balancing`` is :mod:`loopfit.bench.scripts.nfq_pole_balancing`), the published
work it is set beside, and how the script names its repetition count (``--trials``,
``--seeds`` or ``--repetitions``), so ``loopfit bench run NAME --trials N`` means the same for
every protocol. ``loopfit bench list`` prints them; a run's trials land in the results store
(:mod:`loopfit.bench.store`) and its compact file in ``bench/results/<name>.json``. The
figures themselves, with the command and the machine, are in docs/benchmarks.md, the tries
beside them in docs/notebook.md.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

SCRIPTS = "loopfit.bench.scripts"
"""The package of the protocols' script modules."""

THESIS = "the quadrotor altitude thesis"
"""A reinforcement learning study for quadrotor altitude control (specialization project
thesis, docs/references.md): several protocols reproduce its chapters 3 and 4."""


@dataclass(frozen=True)
class Protocol:
    """One benchmark: its name, the published source and the script's trial option."""

    name: str
    source: str
    summary: str
    trials_option: str | None = "--trials"
    """The script's option for the number of trials (``None``: it has no repetitions)."""
    workers: bool = True
    """Whether the script takes ``--workers``."""
    quick: bool = True
    """Whether the script has a ``--quick`` smoke-test form."""
    out: bool = True
    """Whether the script takes ``--out``."""

    @property
    def script(self) -> str:
        """The script's file name in :mod:`loopfit.bench.scripts`."""
        return self.name.replace("-", "_") + ".py"

    @property
    def module(self) -> str:
        """The script's module, ``loopfit.bench.scripts.<name with underscores>``."""
        return f"{SCRIPTS}.{self.name.replace('-', '_')}"

    def load(self) -> ModuleType:
        """The imported script module (imported on demand: one protocol's run or table
        needs its own script, not the twenty others and their dependencies)."""
        return importlib.import_module(self.module)


PROTOCOLS: tuple[Protocol, ...] = (
    Protocol(
        "nfq-pole-balancing",
        "Riedmiller 2005, Neural fitted Q iteration (ECML), Table 1",
        "pole balancing learned offline from random episodes, success over repetitions",
        trials_option="--repetitions",
    ),
    Protocol(
        "nfq-mountaincar",
        "Riedmiller 2005, Neural fitted Q iteration (ECML), Table 2",
        "mountain car, episodes to the first success and best-policy cost",
    ),
    Protocol(
        "nfq-cartpole-regulator",
        "Riedmiller 2005, Neural fitted Q iteration (ECML), Table 3",
        "cart-pole regulator, first successful and best policy, beside the linear controller",
    ),
    Protocol(
        "nfq-dcmotor-offline",
        "Riedmiller et al. 2009, Reinforcement learning for robot soccer, case study II",
        "DC motor speed learned offline from random episodes, against a GA-tuned PI",
    ),
    Protocol(
        "nfq-cstr",
        "Riedmiller, Neural RL for Control (lecture slides): control of a chemical reactor",
        "CSTR temperature, NFQ against the analytical nonlinear and the linear controller",
    ),
    Protocol(
        "nfqca-maglev",
        "Riedmiller, Neural RL for Control (lecture slides): magnetic levitation with NFQCA",
        "maglev regulator with NFQCA, episodes to a good controller, beside a scheduled LQR",
    ),
    Protocol(
        "peers-pole-balancing",
        "Riedmiller 2005 Table 1 datasets; d3rlpy 2.8.1 NFQ and DQN (peers)",
        "Table 1's random-episode datasets fitted by loopfit NFQ and d3rlpy, tested alike",
        trials_option="--repetitions",
    ),
    Protocol(
        "peers-mountaincar",
        "Riedmiller 2005 Table 2; MushroomRL 1.10.2 FQI with extra trees (peer)",
        "the iterative mountain car with loopfit NFQ and MushroomRL's FQI, one run",
    ),
    Protocol(
        "nfq-double-cartpole",
        "Riedmiller, Neural RL for Control (lecture slides): double cart-pole, NFQ and NFQCA",
        "double cart-pole balancing, episodes until it balances",
    ),
    Protocol(
        "nfq-cartpole-swingup",
        "NFQ2.0 (Lange, Hafner & Riedmiller 2025)",
        "cart-pole swing-up with NFQ, episodes to the first success",
    ),
    Protocol(
        "online-cartpole-study",
        "Ali, cart-pole dissertation: SARSA, Q-learning and RBF Q-learning",
        "SARSA, Q-learning and RBF Q-learning beside NFQ, episodes until 200 steps balance",
        trials_option="--seeds",
    ),
    Protocol(
        "online-taxi",
        f"{THESIS}, sect. 3.1 (Taxi)",
        "tabular Q-learning on Taxi under three exploration schedules",
        trials_option="--seeds",
    ),
    Protocol(
        "online-reinforce-cartpole",
        f"{THESIS}, sect. 3.2",
        "REINFORCE on the 200-step cart-pole, with and without return normalisation",
        trials_option="--seeds",
    ),
    Protocol(
        "online-ddpg-pendulum",
        f"{THESIS}, sect. 3.3; rl-baselines3-zoo (about -150)",
        "DDPG on the pendulum, gamma 0.99 and 0.999, beside Stable-Baselines3 (--peers)",
        trials_option="--seeds",
    ),
    Protocol(
        "quadrotor-study",
        f"{THESIS}, ch. 4",
        "quadrotor altitude: DDPG R2/R3/R4, NFQ, NFQCA and the GA-tuned PID on three cases",
        trials_option=None,
    ),
    Protocol(
        "quadrotor-transients",
        f"{THESIS}, ch. 4 (the GA-tuned PID)",
        "which step responses the pwm increments allow: pulses beside the PID's rise and TV",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "pid-tuning",
        f"{THESIS}, sect. 4.3.2",
        "the genetic algorithm tunes the PIDs of the cart-pole, quadrotor, DC motor, underwater "
        "vehicle and mobile robot",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "mountaincar-optimum",
        "Riedmiller 2005 Table 2's best cost (28.7), checked",
        "near-optimal mountain-car cost by exhaustive search over bang-bang switching times",
        trials_option=None,
        workers=False,
        quick=False,
    ),
    Protocol(
        "physical-limit",
        "Riedmiller 2005, Neural fitted Q iteration (ECML), Table 3's task; Pontryagin 1962",
        "per test start, the fewest cycles outside the goal any bounded input can reach",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "quality",
        "Riedmiller 2005, Neural fitted Q iteration (ECML), Table 3's linear controller; "
        "Riedmiller, Neural RL for Control (lecture slides)",
        "per task the best designed controller beside loopfit's learned one, with robustness",
    ),
    Protocol(
        "speed",
        "loopfit's own speed figures",
        "NFQ iteration (300 Rprop epochs) and batched policy evaluation timings",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "throughput",
        "Gymnasium CartPole-v1 (same run)",
        "cart-pole plant steps per second, loopfit beside Gymnasium",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "scaling",
        "issue 8 (the same benchmark on 1 and 2 workers)",
        "wall time and per-trial time of one protocol with 1, 2, ... worker processes",
        workers=False,
    ),
    Protocol(
        "kill-resume",
        "loopfit's own run-integrity check",
        "learning and collection runs killed with SIGKILL at random moments, then resumed",
        trials_option="--kills",
        workers=False,
    ),
    Protocol(
        "input-probe",
        "loopfit's own robustness probe",
        "bad inputs and faults tried one by one, each outcome classified (docs/bad-inputs.md)",
        trials_option=None,
        workers=False,
    ),
    Protocol(
        "report-screenshot",
        "issue 7 (headless Chromium)",
        "open a run's report.html in headless Chromium and check its images render",
        trials_option=None,
        workers=False,
        quick=False,
    ),
)


def protocol(name: str) -> Protocol:
    """The registered protocol ``name``; a clear error naming the registered ones otherwise."""
    for p in PROTOCOLS:
        if p.name == name:
            return p
    raise KeyError(
        f"no benchmark protocol {name!r}; registered: {', '.join(p.name for p in PROTOCOLS)}"
    )


def script_arguments(
    p: Protocol,
    *,
    trials: int | None = None,
    workers: int | None = None,
    out: str | None = None,
    quick: bool = False,
    extra: list[str] | None = None,
) -> list[str]:
    """The command-line arguments of ``p``'s script for ``loopfit bench run``'s options."""
    args: list[str] = []
    if trials is not None:
        if p.trials_option is None:
            raise ValueError(f"benchmark {p.name!r} has no trials to count; drop --trials")
        if trials < 1:
            raise ValueError(f"--trials must be >= 1, got {trials}")
        args += [p.trials_option, str(trials)]
    if workers is not None:
        if not p.workers:
            raise ValueError(f"benchmark {p.name!r} runs in one process; drop --workers")
        if workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        args += ["--workers", str(workers)]
    if out is not None:
        if not p.out:
            raise ValueError(f"benchmark {p.name!r} writes no files; drop --out")
        args += ["--out", out]
    if quick:
        if not p.quick:
            raise ValueError(f"benchmark {p.name!r} has no --quick form")
        args.append("--quick")
    return args + list(extra or [])
