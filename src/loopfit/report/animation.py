"""Animations of a plant: one drawn frame per state, written as a GIF or an MP4.

:func:`animate_trajectory` draws the states of one episode (the rows of
``Trajectories.states[i]``, NaN padding skipped) with
:func:`loopfit.tasks.picture.render_frame` and writes them as a GIF (Pillow) or an MP4
(``ffmpeg`` on ``PATH``); :func:`animate_rollout` runs a controller first. The pictures
themselves (:func:`render_frame`, :func:`has_picture`) live beside the tasks: each task
family's profile names its drawing function (:mod:`loopfit.tasks.profile`), so the Gymnasium
environments of :mod:`loopfit.tasks.gym_env` render without this module.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from loopfit.control.base import Controller
from loopfit.loop import run_episodes
from loopfit.tasks.base import Task
from loopfit.tasks.picture import check_size, has_picture, render_frame, require_picture

__all__ = [
    "MAX_DEFAULT_FPS",
    "VIDEO_SUFFIXES",
    "animate_rollout",
    "animate_trajectory",
    "has_picture",
    "render_frame",
]

MAX_DEFAULT_FPS = 30.0
"""Highest frame rate [1/s] :func:`animate_trajectory` chooses by itself."""
VIDEO_SUFFIXES = (".gif", ".mp4")
"""File suffixes :func:`animate_trajectory` writes."""


# -- animations -------------------------------------------------------------------------------
def _check_out(out: str | Path) -> tuple[Path, str]:
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(
            f"cannot write an animation to {str(path)!r}: unknown suffix {path.suffix!r}; "
            f"valid: {', '.join(VIDEO_SUFFIXES)}"
        )
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError(
            f"writing {str(path)!r} needs ffmpeg on PATH, which was not found; install ffmpeg "
            "(e.g. apt-get install ffmpeg, conda install ffmpeg) or write a .gif instead"
        )
    return path, suffix


def _frame_rows(valid: np.ndarray, stride: int, max_frames: int) -> np.ndarray:
    """Every ``stride``-th valid row, the last valid row always included, at most max_frames."""
    rows = valid[::stride].copy()
    if rows[-1] != valid[-1]:
        rows = np.append(rows, valid[-1]) if len(rows) < max_frames else rows
        rows[-1] = valid[-1]
    return rows


def animate_trajectory(
    task: Task,
    states: np.ndarray,
    out: str | Path,
    actions: np.ndarray | None = None,
    dt_s: float | None = None,
    fps: float | None = None,
    max_frames: int = 300,
    size: tuple[int, int] = (480, 320),
) -> Path:
    """Write the states of one episode as an animation, one :func:`render_frame` per frame.

    Parameters
    ----------
    task
        The task whose plant is drawn (it must have a picture, :func:`has_picture`).
    states
        States s_0 .. s_T, shape (T+1, n), e.g. ``Trajectories.states[i]``. Rows with NaN (or
        other non-finite values: the padding after an episode ended) are skipped.
    out
        Output file: ``.gif`` (written by Pillow, looping) or ``.mp4`` (H.264 through
        ``ffmpeg``, which must be on ``PATH``). Missing parent folders are created.
    actions
        Inputs a_0 .. a_{T-1}, shape (T, m) (or (T,) for one input), shown on the frames.
    dt_s
        Time between rows [s]; default the plant's control period ``task.plant.dt_s``.
    fps
        Frames per second of the file. Default: real time where it can be, at most
        :data:`MAX_DEFAULT_FPS`: rows are skipped so that 1 / (dt_s * stride) <= 30 (a 50 Hz
        cart-pole plays every 2nd row at 25 fps), and the frame rate is 1 / (dt_s * stride).
    max_frames
        At most this many frames: the rows are subsampled evenly (every ``stride``-th valid
        row, stride = ceil(valid rows / max_frames)); the last valid row is always shown.
    size
        (width, height) of the frames in pixels.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    ValueError
        Unknown suffix (valid ones listed), plant without a picture, shapes that do not match
        the plant, no finite row, non-positive ``dt_s``, ``fps`` or ``max_frames``.
    RuntimeError
        ``.mp4`` without ``ffmpeg`` on ``PATH``, or ``ffmpeg`` failing.
    """
    path, suffix = _check_out(out)
    require_picture(task)
    n, m = task.plant.state_dim, task.plant.input_dim
    x = np.asarray(states, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != n or len(x) < 1:
        raise ValueError(
            f"{task.name}: states must have shape (T+1, {n}) "
            f"({', '.join(task.plant.state_names)}), got {x.shape}"
        )
    u = None
    if actions is not None:
        u = np.asarray(actions, dtype=np.float64)
        if u.ndim == 1 and m == 1:
            u = u[:, None]
        if u.shape != (len(x) - 1, m):
            raise ValueError(
                f"{task.name}: actions must have shape (T, {m}) = ({len(x) - 1}, {m}) for "
                f"{len(x)} states, got {np.shape(actions)}"
            )
    dt = task.plant.dt_s if dt_s is None else float(dt_s)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
    if fps is not None and not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 1:
        raise ValueError(f"max_frames must be an integer >= 1, got {max_frames!r}")
    size = check_size(size)
    valid = np.flatnonzero(np.isfinite(x).all(axis=1))
    if len(valid) == 0:
        raise ValueError(f"{task.name}: no state row is finite; nothing to animate")

    stride = math.ceil(len(valid) / max_frames)
    if fps is None:
        stride = max(stride, math.ceil(1.0 / (dt * MAX_DEFAULT_FPS) - 1e-9))
        fps = min(MAX_DEFAULT_FPS, 1.0 / (dt * stride))
    rows = _frame_rows(valid, stride, max_frames)

    def frames() -> Any:
        for i in rows:
            a = u[i] if u is not None and i < len(u) else None
            yield render_frame(task, x[i], a, time_s=i * dt, size=size)

    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        _write_gif(path, frames(), float(fps))
    else:
        _write_mp4(path, frames(), float(fps), size)
    return path


def _write_gif(path: Path, frames: Any, fps: float) -> None:
    # each frame is reduced to its own 256-colour palette at once (a quarter of RGB's memory)
    images = [
        Image.fromarray(frame, "RGB").convert("P", palette=Image.Palette.ADAPTIVE, colors=256)
        for frame in frames
    ]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(10, round(1000.0 / fps)),
        loop=0,
    )


def _write_mp4(path: Path, frames: Any, fps: float, size: tuple[int, int]) -> None:
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:  # checked before the frames were drawn; PATH may have changed since
        raise RuntimeError("ffmpeg is no longer on PATH; install it or write a .gif instead")
    rate = Fraction(fps).limit_denominator(1001)
    command = [
        ffmpeg, "-y", "-loglevel", "error",
        "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{size[0]}x{size[1]}", "-r", str(rate),
        "-i", "-",
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",  # yuv420p needs even sizes
        "-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart",
        str(path),
    ]  # fmt: skip
    with subprocess.Popen(
        command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdin is not None and proc.stderr is not None
        try:
            for frame in frames:
                proc.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:
            pass  # ffmpeg stopped early; its message follows
        finally:
            proc.stdin.close()
        error = proc.stderr.read().decode(errors="replace")
        code = proc.wait()
    if code != 0:
        raise RuntimeError(
            f"ffmpeg failed (exit status {code}) writing {str(path)!r}: {error.strip()[-800:]}"
        )


def animate_rollout(
    task: Task,
    controller: Controller,
    start: np.ndarray,
    cycles: int,
    out: str | Path,
    *,
    rng: np.random.Generator | None = None,
    **kwargs: Any,
) -> Path:
    """Run ``controller`` on ``task`` from ``start`` for at most ``cycles`` cycles and animate it.

    ``start`` is one plant state, shape (n,); the episode is run by
    :func:`loopfit.loop.run_episodes` (it ends early on failure or, under TG, at the goal;
    ``rng`` feeds the task's noise, ``None`` seeds it from the task). ``kwargs`` go to
    :func:`animate_trajectory` (``fps``, ``max_frames``, ``size``). Returns ``out``.
    """
    _check_out(out)  # fail before the rollout, not after it
    require_picture(task)
    n = task.plant.state_dim
    x0 = np.asarray(start, dtype=np.float64)
    if x0.shape != (n,):
        raise ValueError(
            f"{task.name}: start must be one state of shape ({n},) "
            f"({', '.join(task.plant.state_names)}), got {x0.shape}"
        )
    rollout = run_episodes(
        task,
        controller,
        x0[None],
        cycles,
        record_transitions=False,
        record_trajectories=True,
        rng=rng,
    )
    trajectories = rollout.trajectories
    assert trajectories is not None  # record_trajectories=True
    return animate_trajectory(
        task,
        trajectories.states[0],
        out,
        actions=trajectories.actions[0],
        dt_s=trajectories.dt_s,
        **kwargs,
    )
