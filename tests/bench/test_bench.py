"""The Table 3 benchmark: a trial, reuse of a finished trial, a failing trial, the table."""

import importlib

import pytest


def _load(name="nfq_cartpole_regulator"):
    return importlib.import_module(f"loopfit.bench.scripts.{name}")


def test_trial_batches_run_are_reused_resumed_and_failures_are_reported(tmp_path):
    from loopfit.bench.executors import guarded
    from loopfit.bench.nfq_tables import batches, finished_trials, run_trials
    from loopfit.experiment import RunDirectory

    assert batches(range(3, 8), 2) == [[3, 4], [5, 6], [7]]
    overrides = {"nfq": {"rprop": {"epochs": 5}}}
    task = "cartpole-regulator"
    [first] = run_trials(task, [0], 2, str(tmp_path), overrides)["trials"]
    assert "summary" in first and not first["reused"] and first["summary"]["episodes"] == 2
    # seed 0 is reused; seed 2 runs 1 episode, then resumes to 2 in a batch beside seed 0
    run_trials(task, [2], 1, str(tmp_path), overrides)
    again = run_trials(task, [0, 2], 2, str(tmp_path), overrides)["trials"]
    assert again[0]["reused"] and again[0]["summary"] == first["summary"]
    assert not again[1]["reused"] and again[1]["summary"]["episodes"] == 2
    metrics = RunDirectory(tmp_path / "trial-002").metrics.read_text().splitlines()
    assert len(metrics) == 1 + 2  # header and one row per episode, none repeated
    broken = guarded(run_trials, "1-1", task, [1], 2, str(tmp_path), {"nfq": {"hidden": [0]}})
    assert broken["key"] == "1-1" and "layer sizes" in broken["error"]
    found = finished_trials(tmp_path, range(0, 3), 2)
    assert [o["seed"] for o in found] == [0, 2]


def test_parallel_trials_run_in_worker_processes_and_keep_going_after_a_failure():
    from loopfit.bench.executors import run_parallel

    records = run_parallel(_square_or_fail, [(k, (k,)) for k in range(4)], workers=2)
    by_key = {r["key"]: r for r in records}
    assert sorted(by_key) == [0, 1, 2, 3]
    assert by_key[2]["value"] == 4 and "ValueError: three" in by_key[3]["error"]


SLEEPY_JOBS = """
import os, time
from pathlib import Path

def write_pid_and_sleep(folder):
    (Path(folder) / f"{os.getpid()}.pid").write_text("")
    time.sleep(120)
    return {}
"""

RUN_SLEEPY_JOBS = """
import sys
sys.path.insert(0, sys.argv[1])
from sleepy_jobs import write_pid_and_sleep
from loopfit.bench.executors import run_parallel
if __name__ == "__main__":
    run_parallel(write_pid_and_sleep, [(k, (sys.argv[1],)) for k in range(4)], workers=2)
"""


def test_a_plain_kill_of_a_parallel_benchmark_stops_its_workers_too(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "sleepy_jobs.py").write_text(SLEEPY_JOBS)
    (tmp_path / "run.py").write_text(RUN_SLEEPY_JOBS)

    def started_workers() -> list[int]:
        return [int(p.stem) for p in tmp_path.glob("*.pid")]

    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True

    parent = subprocess.Popen([sys.executable, str(tmp_path / "run.py"), str(tmp_path)])
    try:
        deadline = time.monotonic() + 120
        while len(started_workers()) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(started_workers()) == 2, "the two workers did not start their jobs"
        parent.send_signal(signal.SIGTERM)
        assert parent.wait(timeout=60) == 128 + signal.SIGTERM
        time.sleep(0.5)
        assert [pid for pid in started_workers() if alive(pid)] == []
        assert len(started_workers()) == 2, "queued jobs started after the kill"
    finally:
        parent.kill()
        for pid in started_workers():
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_ray_executor_runs_trials_on_a_local_cluster_of_two_cpus():
    import os

    import pytest

    ray = pytest.importorskip("ray")
    from loopfit.bench.executors import run_parallel

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        seen = []
        jobs = [(k, (k,)) for k in range(4)]
        records = run_parallel(_square_or_fail, jobs, 2, on_result=seen.append, executor="ray")
        assert ray.is_initialized()  # the test's cluster is left to the test
    finally:
        ray.shutdown()
    by_key = {r["key"]: r for r in records}
    assert sorted(by_key) == [0, 1, 2, 3] and len(seen) == 4
    assert by_key[2]["value"] == 4 and "ValueError: three" in by_key[3]["error"]
    assert {r["pid"] for r in records if "pid" in r} - {os.getpid()}  # ran in Ray's workers


def test_executor_names_are_checked(monkeypatch):
    import pytest

    from loopfit.bench.executors import run_parallel

    with pytest.raises(ValueError, match="'local', 'ray' or 'ray:ADDRESS'"):
        run_parallel(_square_or_fail, [], 1, executor="dask")
    monkeypatch.setenv("LOOPFIT_EXECUTOR", "local")
    assert run_parallel(_square_or_fail, [(2, (2,))], 1)[0]["value"] == 4


def _square_or_fail(k: int) -> dict:
    import os

    if k == 3:
        raise ValueError("three")
    return {"value": k * k, "pid": os.getpid()}


def test_table_sets_ours_beside_the_paper():
    from loopfit.bench.nfq_tables import policy_statistics, table

    bench = _load()
    record = {"episode": 40, "cycles": 3000, "interaction_time_s": 60.0, "cost": 150.0}
    results = {
        "ours": {"first": policy_statistics([record, {**record, "episode": 60}]), "best": None},
        "successful_trials": 2,
        "trials": 3,
        "errors": [],
        "baselines": {"LQR": {"success": True, "failures": 0, "mean_cycles_outside_goal": 81.8}},
    }
    text = table(results, bench.PAPER)
    assert "197.3 / 75 / 309" in text and "50.0 / 40 / 60" in text
    assert "no successful trial" in text and "successful trials: 2 / 3" in text
    assert "LQR (loopfit) | yes | 0 | 81.8" in text
    # a source with only some published figures: its label, blanks, no "best" row of its own
    partial = table(results, {"source": "seed 000", "first": {"episodes": "about 50,000"}})
    assert "| first successful policy | seed 000 | about 50,000 |  |  |  |" in partial
    assert "NFQ 2005" not in partial and partial.count("best policy") == 1


def test_throughput_benchmark_measures_both_libraries_and_checks_parity(tmp_path, monkeypatch):
    bench = _load("throughput")
    monkeypatch.setattr(bench, "BATCHES", (1, 8))
    monkeypatch.setattr("sys.argv", ["throughput", "--quick", "--out", str(tmp_path)])
    bench.main()
    import json

    result = json.loads((tmp_path / "throughput-quick.json").read_text())
    assert result["euler_parity_max_abs_difference"] < 1e-9
    assert [r["batch"] for r in result["rows"]] == [1, 8]
    assert all(v > 0 for r in result["rows"] for k, v in r.items() if k != "batch")


def test_recorded_trials_are_reused_only_for_the_same_budget(tmp_path):
    from loopfit.bench.executors import recorded

    calls = []

    def compute(episodes):
        calls.append(episodes)
        return {"episodes": episodes, "value": len(calls)}

    path = tmp_path / "trial" / "record.json"
    first = recorded(path, 5, lambda: compute(5))
    again = recorded(path, 5, lambda: compute(5))
    longer = recorded(path, 8, lambda: compute(8))
    assert first == {"episodes": 5, "value": 1} and again == {**first, "reused": True}
    assert longer["value"] == 2 and calls == [5, 8]


def test_finished_records_are_the_stored_ones_of_the_jobs(tmp_path):
    from loopfit.bench.executors import finished_records, recorded

    def record_file(who, seed):
        return tmp_path / f"{who}-{seed}.json"

    recorded(record_file("a", 0), 3, lambda: {"episodes": 3, "who": "a"})
    jobs = [(("a", 0), ("a", 0)), (("a", 1), ("a", 1))]  # the second never finished
    assert finished_records(jobs, record_file) == [{"episodes": 3, "who": "a"}]


def test_quadrotor_study_flies_the_three_cases_and_judges_against_the_pid():
    study = _load("quadrotor_study")
    from loopfit.control.presets import pid_preset
    from loopfit.tasks import make_task

    task = make_task("quadrotor-altitude")
    cases, trajectories = study.fly_cases("PID", task.name, pid_preset(task))
    assert list(cases) == list(study.CASES) and trajectories.states.shape[0] == 3
    below, _, above = cases.values()
    assert not any(c["failed"] for c in cases.values())
    assert below["overshoot_percent"] > above["overshoot_percent"] > 0  # docs/benchmarks.md
    pid = {"label": "PID", "episodes": None, "cases": cases}
    better = {
        "label": "better",
        "episodes": 10,
        "cases": {
            case: {k: (v * 0.5 if isinstance(v, float) else v) for k, v in figures.items()}
            for case, figures in cases.items()
        },
    }
    worse_tv = {**better, "label": "erratic", "cases": {**better["cases"]}}
    worse_tv["cases"][study.CASES[0]] = {
        **better["cases"][study.CASES[0]],
        "input_total_variation": 1e4,
    }
    assert study.beats_pid(better, pid) and not study.beats_pid(worse_tv, pid)
    assert not study.beats_pid(pid, pid)  # ties are not better
    rounded = {**better, "cases": {**better["cases"]}}  # 0.58 against 0.5800000000000001
    rounded["cases"][study.CASES[2]] = {
        **better["cases"][study.CASES[2]],
        "rise_time_s": round(cases[study.CASES[2]]["rise_time_s"], 2),
    }
    assert cases[study.CASES[2]]["rise_time_s"] != round(cases[study.CASES[2]]["rise_time_s"], 2)
    assert not study.beats_pid(rounded, pid)
    text = study.table([pid, better, worse_tv])
    assert text.endswith("Better than the PID on all five figures: better")
    assert "| PID |  | below (z_err(0) = -1 m) | 0.45 |" in text


def test_sb3_dqn_peer_stops_at_the_episode_budget_and_is_tested_like_ours(tmp_path):
    import pytest

    pytest.importorskip("stable_baselines3")
    study = _load("online_cartpole_study")
    record = study._learn_sb3_dqn(seed=0, episodes=3, every=1, run_dir=tmp_path / "dqn")
    assert record["learner"] == "sb3-dqn" and record["episodes"] == 3
    assert 0.0 <= record["final_balanced_fraction"] <= 1.0
    assert record["theta_range_deg"][0] <= record["theta_range_deg"][1]
    assert (tmp_path / "dqn" / "sb3-dqn.zip").exists()


def test_sb3_continuous_peers_keep_the_episode_budget_and_their_best_policy(tmp_path):
    """TD3 on the quadrotor stops after the budget in episodes, keeps a policy loopfit can
    fly on seed 001's cases; the shared episode counter can also stop training early."""
    import pytest

    pytest.importorskip("stable_baselines3")
    from loopfit.peers.sb3 import SB3_CONTINUOUS, episode_budget, sb3_continuous
    from loopfit.tasks import TaskEnv

    study = _load("quadrotor_study")
    record = study._train_sb3("SB3 TD3 R4", seed=0, episodes=2, run_dir=tmp_path / "td3")
    assert record["episodes"] == 2 and record["sb3"] == "td3" and record["cycles"] >= 2
    controller = study._controller(record)
    cases, _ = study.fly_cases("SB3 TD3 R4", record["task"], controller)
    assert set(cases) == set(study.CASES)

    seen = []
    stop_after_two = episode_budget(5, lambda e, n, info: seen.append((e, n)) or e < 2)
    env = TaskEnv("pendulum-swingup", continuous=True, max_episode_steps=20)
    model = sb3_continuous("ddpg")("MlpPolicy", env, learning_starts=10, seed=0)
    model.learn(total_timesteps=5 * 20, callback=stop_after_two)
    assert [e for e, _ in seen] == [1, 2] and all(n == 20 for _, n in seen)
    assert SB3_CONTINUOUS == ("ddpg", "td3", "sac")
    with pytest.raises(ValueError, match="valid: ddpg, td3, sac"):
        sb3_continuous("ppo2")


@pytest.fixture
def one_torch_thread():
    """One torch thread, as a benchmark's worker runs: small networks lose much to more on a
    busy machine."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _table1_trial(repetition: int, episodes: int, *args, **kwargs) -> dict:
    """One Table 1 trial's record: a lockstep batch of one."""
    table1 = _load("nfq_pole_balancing")
    return table1.run_trials([(repetition, episodes)], *args, **kwargs)["trials"][0]


def _without_wall_time(record: dict) -> dict:
    """A trial record without its wall times (its own and its FQE's)."""
    out = {k: v for k, v in record.items() if k != "wall_s"}
    if "fqe" in out:
        out["fqe"] = {k: v for k, v in out["fqe"].items() if k != "wall_s"}
    return out


def test_table_1_trials_in_one_lockstep_batch_record_what_they_record_alone(one_torch_thread):
    """Three trials of two repetitions and two budgets iterated and tested together, then
    each in a batch of its own: the same records, key for key, but for the wall times."""
    table1 = _load("nfq_pole_balancing")
    trials = [(0, 5), (1, 5), (0, 10)]
    settings = (3, 20, (2,), True, 1)  # iterations, epochs, checkpoints, every iteration, FQE
    together = table1.run_trials(trials, *settings)["trials"]
    alone = [table1.run_trials([trial], *settings)["trials"][0] for trial in trials]
    assert [list(r) for r in together] == [list(r) for r in alone]
    assert [_without_wall_time(r) for r in together] == [_without_wall_time(r) for r in alone]
    assert [(r["repetition"], r["episodes"]) for r in together] == trials
    assert sorted(together[0]["success_at_iteration"])[-1] == 3 and "fqe" in together[0]
    assert all(r["wall_s"] >= r["fqe"]["wall_s"] for r in together)


def test_dc_motor_trials_in_one_lockstep_batch_record_what_they_record_alone(one_torch_thread):
    dc = _load("nfq_dcmotor_offline")
    trials = [(0, 1), (1, 1), (0, 2)]
    settings = ((1, 2), (3,), 4, "tanh2", 1)  # iterations, hidden, starts, cost, hindsight
    together = dc.run_trials(trials, *settings)["trials"]
    alone = [dc.run_trials([trial], *settings)["trials"][0] for trial in trials]
    assert [list(r) for r in together] == [list(r) for r in alone]
    assert [_without_wall_time(r) for r in together] == [_without_wall_time(r) for r in alone]
    assert [(r["seed"], r["episodes"]) for r in together] == trials
    assert sorted(together[2]["iterations"]) == ["1", "2"]
    assert together[2]["patterns"] == 2 * together[0]["patterns"]


def _double_but_not_three(batch: list[int]) -> dict:
    if 3 in batch:
        raise ValueError("three")
    return {"trials": [{"value": 2 * k} for k in batch]}


def test_lockstep_batches_hand_on_every_trial_and_a_failing_batch_reruns_one_by_one():
    from loopfit.bench.offline import run_batches

    seen: list[dict] = []
    run_batches(_double_but_not_three, [1, 2, 3, 4, 5], 2, (), 1, on_trial=seen.append)
    by_key = {r["key"]: r for r in seen}
    assert sorted(by_key) == [1, 2, 3, 4, 5] and len(seen) == 5
    assert by_key[4] == {"key": 4, "value": 8} and by_key[5]["value"] == 10
    assert "ValueError: three" in by_key[3]["error"] and "traceback" in by_key[3]


def test_table_1_resumes_trial_by_trial_in_lockstep_batches(tmp_path, monkeypatch):
    """A finished trial is kept as it was; the missing ones run, two to a batch."""
    import json
    import sys

    table1 = _load("nfq_pole_balancing")
    monkeypatch.chdir(tmp_path)
    base = ["nfq_pole_balancing", "--budgets", "50", "--iterations", "1", "--epochs", "5"]
    base += ["--workers", "1", "--out", str(tmp_path / "out")]
    results = tmp_path / "out" / "results.json"
    monkeypatch.setattr(sys, "argv", [*base, "--repetitions", "1"])
    table1.main()
    [first] = json.loads(results.read_text())["per_trial"]
    monkeypatch.setattr(sys, "argv", [*base, "--repetitions", "3", "--batch", "2"])
    table1.main()
    trials = json.loads(results.read_text())["per_trial"]
    assert trials[0] == first and first["key"] == [0, 50]
    assert [t["key"] for t in trials] == [[0, 50], [1, 50], [2, 50]]
    assert trials[1]["wall_s"] == trials[2]["wall_s"], "one batch's time, shared"


def test_the_offline_protocols_refuse_a_batch_below_one(tmp_path, monkeypatch, capsys):
    import sys

    for name in ("nfq_pole_balancing", "nfq_dcmotor_offline"):
        argv = [name, "--batch", "0", "--out", str(tmp_path / name)]
        monkeypatch.setattr(sys, "argv", argv)
        with pytest.raises(SystemExit) as stopped:
            _load(name).main()
        assert stopped.value.code == 2
        assert "--batch must be a number of trials >= 1, got 0" in capsys.readouterr().err


def test_table_1_trial_tests_every_iteration_until_a_policy_succeeds():
    """--test-every-iteration: each iteration's policy is tested until one balances the whole
    test set; afterwards only the checkpoints and the last iteration are."""
    table1 = _load("nfq_pole_balancing")
    record = _table1_trial(0, 50, 4, 20, (), test_every_iteration=True)
    tested = sorted(record["success_at_iteration"])
    first = record["first_success_iteration"]
    if first is None:
        assert tested == [1, 2, 3, 4] and not record["any_success"]
    else:
        assert tested == sorted({*range(1, first + 1), 4}) and record["any_success"]
        assert record["success_at_iteration"][first]
    plain = _table1_trial(0, 50, 4, 20, (2,))
    assert sorted(plain["success_at_iteration"]) == [2, 4]
    assert plain["first_success_iteration"] is None
    rows = table1.summarise([record], (50,), 1)
    assert rows["50"]["trials"] == 1


def test_table_1_fqe_ranks_the_checkpoints_and_counts_the_chosen_ones_success():
    table1 = _load("nfq_pole_balancing")
    record = _table1_trial(0, 50, 4, 20, (2,), fqe_iterations=2)
    fqe = record["fqe"]
    assert sorted(fqe["estimates"]) == ["2", "4"], "the checkpoints and the last iteration"
    assert fqe["estimates"][str(fqe["chosen"])] == min(fqe["estimates"].values())
    assert fqe["success"] == record["success_at_iteration"][fqe["chosen"]]
    results = {
        "budgets": [50],
        "fqe": 2,
        "rows": table1.summarise([record, {**record, "repetition": 1}], (50,), 2),
    }
    assert results["rows"]["50"]["fqe"] == 2 * fqe["success"]
    assert f"| loopfit, FQE's choice of the checkpoints | {2 * fqe['success']}/2 " in (
        table1.table(results)
    )
    assert "fqe" not in _table1_trial(0, 50, 2, 20, ())


def test_table_1_with_nfqca_tests_and_ranks_its_actor_policies():
    table1 = _load("nfq_pole_balancing")
    record = _table1_trial(
        0,
        50,
        2,
        20,
        (1,),
        fqe_iterations=2,
        learner="nfqca",
        learner_options={"reinitialise": True},
    )
    fqe = record["fqe"]
    assert sorted(fqe["estimates"]) == ["1", "2"] and sorted(record["success_at_iteration"]) == [
        1,
        2,
    ]
    assert fqe["success"] == record["success_at_iteration"][fqe["chosen"]]
    results = {
        "budgets": [50],
        "fqe": 2,
        "learner": "nfqca",
        "rows": table1.summarise([record], (50,), 1),
    }
    assert "| loopfit nfqca, FQE's choice of the checkpoints |" in table1.table(results)
    results["nfqca_options"] = {"reinitialise": True}
    assert "| loopfit nfqca (reinitialise True), final policy |" in table1.table(results)


def test_a_report_only_pass_keeps_the_runs_date_and_wall_time(tmp_path):
    import json
    import time

    from loopfit.bench.executors import write_results

    write_results(tmp_path, "b", {"n": 1}, [{"wall_s": 1.0}], time.perf_counter() - 42.0)
    first = json.loads((tmp_path / "results.json").read_text())
    assert first["wall_s"] >= 42.0
    write_results(tmp_path, "b", {"n": 1}, [{"wall_s": 1.0}], time.perf_counter(), report_only=True)
    again = json.loads((tmp_path / "results.json").read_text())
    assert again["wall_s"] == first["wall_s"] and again["date"] == first["date"]
    write_results(tmp_path, "b", {"n": 1}, [], time.perf_counter())  # a real run: its own time
    assert json.loads((tmp_path / "results.json").read_text())["wall_s"] < 42.0


def test_the_quadrotor_pid_behind_the_increments_flies_like_the_pid_and_serves_as_a_prior():
    """The delta tasks' PID presets: the same gains, the output as a step from the held pwm."""
    study = _load("quadrotor_study")
    from loopfit.control import NearestAction
    from loopfit.control.presets import pid_preset
    from loopfit.tasks import make_task

    direct, _ = study.fly_cases(
        "PID", "quadrotor-altitude", pid_preset(make_task("quadrotor-altitude"))
    )
    delta_task = make_task("quadrotor-altitude-delta-tanh2")
    stepped, _ = study.fly_cases(
        "PID", delta_task.name, NearestAction(pid_preset(delta_task), delta_task.actions)
    )
    for case in study.CASES:
        assert not stepped[case]["failed"]
        assert abs(stepped[case]["steady_state_error"]) < 0.01  # the PID's is under 0.008 m
    for case in (study.CASES[0], study.CASES[2]):  # seen: 0.45 / 0.57 s against 0.45 / 0.58 s
        assert abs(stepped[case]["rise_time_s"] - direct[case]["rise_time_s"]) < 0.05


def test_dc_motor_rows_of_the_iteration_fqe_chose_and_of_the_best_on_the_tests():
    bench = _load("nfq_dcmotor_offline")

    def figures(outside: float) -> dict:
        part = {"mae_rad_s": outside / 1000, "steady_mae_rad_s": 0.01, "cycles_outside": outside}
        return {"regulation": part, "tracking": part}

    records = [
        {
            "seed": seed,
            "episodes": 50,
            "interaction_s": 250.0,
            "iterations": {"60": figures(a), "90": figures(b)},
            "fqe": {"estimates": {}, "chosen": chosen},
        }
        for seed, (a, b, chosen) in enumerate([(50.0, 70.0, "90"), (80.0, 40.0, "90")])
    ]
    rows = bench.summarise(records, (50,), (60, 90))
    assert rows["50@fqe"]["picked"] == ["90", "90"]
    assert rows["50@fqe"]["regulation"]["cycles_outside"] == 55.0  # median of 70 and 40
    assert rows["50@best-test"]["picked"] == ["60", "90"]
    assert rows["50@best-test"]["regulation"]["cycles_outside"] == 45.0  # of 50 and 40
    pi = figures(60.0)
    text = bench.table({"pi": pi, "rows": rows})
    assert "iteration chosen by FQE (90, 90), median of 2" in text
    assert "iteration best on the tests (60, 90)" in text


def test_mountaincar_optimum_searches_switching_times_and_resumes(tmp_path, monkeypatch, capsys):
    import json
    import sys

    import numpy as np

    from loopfit.tasks import make_task

    optimum = _load("mountaincar_optimum")
    task = make_task("mountaincar")
    near = np.array([0.69, 0.5])  # 1 cm below the goal at 0.5 m/s: one cycle of 0.05 s
    assert optimum.minimum_cycles(task, near, horizon=5, switches=1) == 1
    assert optimum.minimum_cycles(task, np.array([-0.5, 0.0]), horizon=3, switches=1) is None
    fewer = optimum.minimum_cycles(task, task.test_start_states()[0], 40, switches=1)
    more = optimum.minimum_cycles(task, task.test_start_states()[0], 40, switches=2)
    assert more is not None and fewer is not None and more <= fewer  # a larger family

    def run(*args):
        argv = ["mountaincar_optimum.py", "--horizon", "30", "--switches", "1", *args]
        monkeypatch.setattr(sys, "argv", argv)
        optimum.main()
        return json.loads((tmp_path / "results.json").read_text())

    first = run("--starts", "2", "--out", str(tmp_path))
    assert len(first["minima"]) == 2 and "of 2 starts" in first["summary"]
    assert "| first 2 | up to 1 | " in optimum.table(first) and "| 28.7 |" in optimum.table(first)
    calls = []
    monkeypatch.setattr(optimum, "minimum_cycles", lambda *a: calls.append(a) or 7)
    resumed = run("--starts", "3", "--out", str(tmp_path))
    assert len(calls) == 1 and resumed["minima"] == [*first["minima"], 7]  # the 2 kept
    monkeypatch.setattr(sys, "argv", ["x", "--switches", "2", "--out", str(tmp_path)])
    try:
        optimum.main()
    except SystemExit:
        assert "holds another search" in capsys.readouterr().err
    else:
        raise AssertionError("a different search into the same --out must be refused")


def test_quadrotor_transients_pulses_keep_the_rate_limit_and_beat_a_given_pid():
    import numpy as np

    from loopfit.tasks import make_task

    transients = _load("quadrotor_transients")
    pwm, grid = transients.pulses(
        np.array([200.0]), np.array([60.0]), np.array([20]), rate=10.0, cycles=200
    )
    (series,) = pwm
    assert np.abs(np.diff(np.r_[121.0, series])).max() <= 10.0  # the increments' rate limit
    assert series[8] == 200.0 and series[19] == 200.0 and series[20] == 190.0  # ramp, hold, brake
    assert series[40] == 60.0 and series[-1] == 121.0  # the brake level, then back to hover
    assert grid.tolist() == [[200.0, 20.0, 60.0]]

    task = make_task("quadrotor-altitude")
    pid = {"rise_time_s": 0.6, "overshoot_percent": 50.0, "input_total_variation": 500.0}
    axes = (np.array([200.0, 236.0]), np.array([40.0, 70.0]), np.array([15, 25]))
    found = transients.search_case(task, task.fixed_test_starts[0], pid, axes, rate=10.0)
    assert found["pulses"] == 8
    fastest = found["fastest_rise_below_pid_overshoot_and_tv"]
    calmest = found["least_tv_below_pid_rise_and_overshoot"]
    assert fastest["overshoot_percent"] < 50.0 and fastest["input_total_variation"] < 500.0
    assert calmest["rise_time_s"] < 0.6 and calmest["overshoot_percent"] < 50.0
    assert calmest["input_total_variation"] <= fastest["input_total_variation"]
    assert fastest["rise_time_s"] <= calmest["rise_time_s"]
    impossible = {"rise_time_s": 0.01, "overshoot_percent": 0.0, "input_total_variation": 1.0}
    none = transients.search_case(task, task.fixed_test_starts[0], impossible, axes, rate=10.0)
    assert none["fastest_rise_below_pid_overshoot_and_tv"] is None
    assert none["least_tv_below_pid_rise_and_overshoot"] is None


def test_cartpole_study_refuses_an_nfq_record_of_other_options(tmp_path):
    """An NFQ trial stored under one --nfq-config is not reused for another; one stored
    before the option existed counts as the study's default options."""
    import json

    import pytest

    study = _load("online_cartpole_study")
    trial = tmp_path / "nfq" / "trial-000"
    trial.mkdir(parents=True)
    stored = {"learner": "nfq", "seed": 0, "episodes": 5, "first_success": 3}
    (trial / "study.json").write_text(json.dumps(stored))
    assert study.run_trial("nfq", 0, 5, 1, str(tmp_path))["reused"]
    other = {"iterations_per_episode": 3, "nfq": {"reinitialise": True, "restarts": 3}}
    with pytest.raises(ValueError, match="restarts"):
        study.run_trial("nfq", 0, 5, 1, str(tmp_path), other)
    (trial / "study.json").write_text(json.dumps({**stored, "nfq_options": other}))
    assert study.run_trial("nfq", 0, 5, 1, str(tmp_path), other)["reused"]
