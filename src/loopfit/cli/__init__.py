"""The ``loopfit`` command line: learn, evaluate, list tasks, run benchmarks.

One module per command; this one wires them into one Typer application.
"""

from __future__ import annotations

import typer

from loopfit.cli.bench import bench_command
from loopfit.cli.collect import collect_command
from loopfit.cli.compare import compare_command
from loopfit.cli.evaluate import eval_command
from loopfit.cli.learn import learn_command
from loopfit.cli.peers import peers_command
from loopfit.cli.report import report_command
from loopfit.cli.tasks import tasks_command
from loopfit.cli.tune import tune_command

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__.splitlines()[0])
app.command("tasks")(tasks_command)
app.command("learn")(learn_command)
app.command("report")(report_command)
app.command("collect")(collect_command)
app.command("eval")(eval_command)
app.command("compare")(compare_command)
app.command("bench", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})(
    bench_command
)
app.command("tune")(tune_command)
app.command("peers")(peers_command)


def main() -> None:
    app()


__all__ = ["app", "main"]
