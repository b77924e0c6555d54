"""Pictures of the plants (loopfit.tasks.picture), their animations and the envs' rgb_array."""

import shutil
import sys

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

from loopfit.control import ConstantController
from loopfit.loop import run_episodes
from loopfit.report.animation import (
    animate_rollout,
    animate_trajectory,
    has_picture,
    render_frame,
)
from loopfit.tasks import TaskEnv, TaskVectorEnv, make_task, register_envs

PICTURE_TASKS = [
    "cartpole-regulator",
    "cartpole-swingup",
    "double-cartpole-regulator",
    "pole-balance",
    "pendulum-swingup",
    "mountaincar",
    "quadrotor-altitude",
    "quadrotor-altitude-lookback",  # a HistoryPlant around the quadrotor: drawn as its base
]


def _colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3), axis=0))


@pytest.mark.parametrize("name", PICTURE_TASKS)
def test_every_picture_plant_draws_a_coloured_rgb_frame(name):
    task = make_task(name)
    assert has_picture(task)
    state = task.test_start_states(1)[0]
    image = render_frame(task, state, task.actions[-1], time_s=1.5)
    assert image.shape == (320, 480, 3) and image.dtype == np.uint8
    assert _colours(image) >= 8  # background, plant, track or ground, goal, text
    small = render_frame(task, state, size=(200, 120))
    assert small.shape == (120, 200, 3) and _colours(small) >= 5


def test_pictures_come_from_the_task_profiles():
    with_picture = {make_task(name).plant.name for name in PICTURE_TASKS}
    assert with_picture >= {
        "cartpole",
        "double_cartpole",
        "pendulum",
        "pole",
        "mountain_car",
        "quadrotor",
    }
    for name in ("maglev-regulator", "cstr-temperature", "dcmotor-speed"):
        assert not has_picture(make_task(name))


def test_cartpole_frame_follows_the_cart_and_leans_the_pole_towards_plus_x():
    task = make_task("cartpole-regulator")
    i_x, i_theta = task.plant.state_index("x"), task.plant.state_index("theta")
    here, there = np.zeros(4), np.zeros(4)
    here[i_x], there[i_x] = 1.0, 1.5
    a, b = render_frame(task, here), render_frame(task, there)
    half = a.shape[1] // 2
    np.testing.assert_array_equal(a[:, :half], b[:, :half])  # nothing moved on the left
    assert (a[:, half:] != b[:, half:]).any(axis=2).sum() > 200

    upright, leaning = np.zeros(4), np.zeros(4)
    leaning[i_theta] = 0.5
    c, d = render_frame(task, upright), render_frame(task, leaning)
    changed = (c != d).any(axis=2)
    rows = slice(40, 200)  # above the track, below the text
    assert changed[rows, half + 10 :].sum() > 5 * changed[rows, : half - 10].sum()


def test_pendulum_angle_is_counter_clockwise_from_upright():
    task = make_task("pendulum-swingup")
    upright = render_frame(task, np.array([0.0, 0.0]))
    ccw = render_frame(task, np.array([np.pi / 2, 0.0]))  # rod points to -x (left)
    changed = (upright != ccw).any(axis=2)
    half = upright.shape[1] // 2
    assert changed[:, : half - 10].sum() > 5 * changed[:, half + 10 :].sum()


def _short_cartpole_episode(cycles=20, padding=5):
    task = make_task("cartpole-regulator")
    start = np.zeros((1, 4))
    start[0, task.plant.state_index("theta")] = 0.05  # falls slowly: no failure in 20 cycles
    traj = run_episodes(
        task, ConstantController(2.0), start, cycles, record_trajectories=True
    ).trajectories
    states, actions = traj.states[0], traj.actions[0]
    assert len(states) == cycles + 1 and np.isfinite(states).all()
    states = np.vstack([states, np.full((padding, 4), np.nan)])  # as Trajectories pads
    actions = np.vstack([actions, np.full((padding, 1), np.nan)])
    return task, states, actions


def _gif(path):
    with Image.open(path) as image:
        return image.n_frames, image.info.get("duration"), image.size


def test_gif_has_one_frame_per_finite_row_and_skips_the_nan_padding(tmp_path):
    task, states, actions = _short_cartpole_episode()
    out = animate_trajectory(task, states, tmp_path / "a.gif", actions=actions, fps=10)
    assert out == tmp_path / "a.gif"
    assert _gif(out) == (21, 100, (480, 320))
    # default fps: real time at <= 30 fps, so every 2nd row of the 50 Hz cart-pole, at 25 fps
    assert _gif(animate_trajectory(task, states, tmp_path / "b.gif"))[:2] == (11, 40)
    # at most max_frames frames, the last finite row included
    assert _gif(animate_trajectory(task, states, tmp_path / "c.gif", fps=10, max_frames=5))[0] == 5
    assert _gif(animate_trajectory(task, states, tmp_path / "d.gif", fps=10, max_frames=4))[0] == 4


def test_animate_rollout_writes_the_episode(tmp_path):
    task = make_task("pole-balance")  # 10 Hz: one frame per cycle at 10 fps
    out = animate_rollout(
        task, ConstantController(0.0), np.array([0.1, 0.0]), 8, tmp_path / "p.gif"
    )
    assert _gif(out)[:2] == (9, 100)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        animate_rollout(task, ConstantController(0.0), np.zeros((1, 2)), 8, tmp_path / "q.gif")


def test_bad_inputs_raise_clear_errors(tmp_path):
    task, states, actions = _short_cartpole_episode()
    with pytest.raises(ValueError, match=r"unknown suffix '\.avi'; valid: \.gif, \.mp4"):
        animate_trajectory(task, states, tmp_path / "a.avi")
    with pytest.raises(ValueError, match=r"states must have shape \(T\+1, 4\)"):
        animate_trajectory(task, states[:, :3], tmp_path / "a.gif")
    with pytest.raises(ValueError, match=r"actions must have shape \(T, 1\) = \(25, 1\)"):
        animate_trajectory(task, states, tmp_path / "a.gif", actions=actions[:-1])
    with pytest.raises(ValueError, match="no state row is finite"):
        animate_trajectory(task, np.full((3, 4), np.nan), tmp_path / "a.gif")
    with pytest.raises(ValueError, match="max_frames"):
        animate_trajectory(task, states, tmp_path / "a.gif", max_frames=0)
    with pytest.raises(ValueError, match=r"state must have shape \(4,\)"):
        render_frame(task, np.zeros(3))
    maglev = make_task("maglev-regulator")
    assert not has_picture(maglev)
    with pytest.raises(ValueError, match=r"plant 'maglev' has no picture \(the task's profile"):
        render_frame(maglev, maglev.test_start_states(1)[0])
    with pytest.raises(ValueError, match="no picture"):
        animate_trajectory(maglev, maglev.test_start_states(2), tmp_path / "m.gif")


def test_mp4_needs_ffmpeg_and_streams_raw_frames_to_it(tmp_path, monkeypatch):
    task, states, _ = _short_cartpole_episode(cycles=4, padding=0)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match=r"ffmpeg.*or write a \.gif"):
        animate_trajectory(task, states, tmp_path / "a.mp4")
    monkeypatch.undo()
    # a stand-in ffmpeg that records how many bytes of raw video it was sent
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text(
        f"#!{sys.executable}\nimport sys\n"
        "open(sys.argv[-1], 'w').write(str(len(sys.stdin.buffer.read())))\n"
    )
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", str(bin_dir))
    out = animate_trajectory(task, states, tmp_path / "a.mp4", fps=10, size=(160, 96))
    assert int(out.read_text()) == 5 * 160 * 96 * 3


@pytest.mark.skipif(
    shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None, reason="no ffmpeg"
)
def test_mp4_written_by_the_real_ffmpeg_holds_every_frame(tmp_path):
    import subprocess

    task, states, _ = _short_cartpole_episode(cycles=9, padding=0)
    out = animate_trajectory(task, states, tmp_path / "a.mp4", fps=10, size=(160, 96))
    probe = subprocess.run(
        [
            "ffprobe",
            "-v",
            "error",
            "-count_frames",
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
            "-of",
            "default=nw=1",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "codec_name=h264" in probe and "width=160" in probe and "height=96" in probe
    assert "nb_read_frames=10" in probe


def test_env_rgb_array_render_after_reset_and_step():
    env = TaskEnv("cartpole-regulator", render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] == 50
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.shape == (320, 480, 3)
    for _ in range(5):
        env.step(1)
    later = env.render()
    assert later.dtype == np.uint8 and (later != first).any()
    assert TaskEnv("cartpole-regulator").render() is None

    vec = TaskVectorEnv("mountaincar", num_envs=3, render_mode="rgb_array")
    vec.reset(seed=1)
    vec.step(np.zeros(3, np.int64))
    frames = vec.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    assert all(f.shape == (320, 480, 3) and f.dtype == np.uint8 for f in frames)

    register_envs()
    made = gym.make("loopfit/PendulumSwingup-v0", render_mode="rgb_array")
    made.reset(seed=0)
    made.step(0)
    assert made.render().shape == (320, 480, 3)


def test_env_without_picture_rejects_rgb_array():
    with pytest.raises(
        ValueError, match="'rgb_array' is not supported for task 'maglev-regulator'"
    ):
        TaskEnv("maglev-regulator", render_mode="rgb_array")
    with pytest.raises(ValueError, match="has no picture"):
        TaskVectorEnv("maglev-regulator", num_envs=2, render_mode="rgb_array")
    with pytest.raises(ValueError, match=r"'human' is not supported; valid: \['rgb_array'\]"):
        TaskEnv("cartpole-regulator", render_mode="human")
