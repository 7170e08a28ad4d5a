"""Seeing the robot: task markers in renders, episode videos, the live viewer's loop.

The markers' geometry is checked here directly (no GL needed). Everything that renders runs in a
subprocess with ``MUJOCO_GL=egl`` (the GL backend must be chosen before mujoco is imported) and is
skipped, with the reason, where a probe subprocess cannot render the env offscreen. No test opens
a window: the viewer's loop runs against an offscreen stand-in of MuJoCo's passive viewer.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

import rollbot_gym  # noqa: F401  (registers the IDs)
from rollbot_gym.agents.spec import load_policy
from rollbot_gym.envs.markers import (
    MARKER_RGBA,
    MAX_PATH_SEGMENTS,
    TRAIL_DURATION,
    TRAIL_SPACING,
    SceneMarkers,
    add_to_scene,
    path_markers,
)

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
RENDER_ENV = {**{k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}, "MUJOCO_GL": "egl"}
# Goals and commands to the camera's right, so that the markers are in view beside the shell.
OPTIONS = {
    "line": {"goal": (0.6, 0.0), "duration": 4.0},
    "goal": {"goal": (0.5, 0.2)},
    "velocity": {"commands": [(0.15, 0.0)]},
}
CAPSULE, CYLINDER, SPHERE, ARROW = (
    mujoco.mjtGeom.mjGEOM_CAPSULE,
    mujoco.mjtGeom.mjGEOM_CYLINDER,
    mujoco.mjtGeom.mjGEOM_SPHERE,
    mujoco.mjtGeom.mjGEOM_ARROW,
)


def magenta_pixels(image: np.ndarray) -> int:
    """Pixels of the markers' hue (red and blue well above green): none in the bare scene, whose
    orange masses lack the blue and whose blue shell and sky lack the red."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return int(((r - g > 80) & (b - g > 60)).sum())


# -- the markers' geometry (no GL) -------------------------------------------------------------------
def _markers_after(task: str, steps: int) -> tuple[gym.Env, list[dict]]:
    """The env after ``steps`` of the controller on ``task`` (shown every step) and its markers then."""
    env = gym.make(NOMINAL, task=task)
    policy = load_policy("controller", env)
    observation, _ = env.reset(seed=0, options=OPTIONS[task])
    markers = SceneMarkers()
    for _ in range(steps):
        observation, *_ = env.step(policy.predict(observation)[0])
        markers(env.unwrapped)
    return env, markers(env.unwrapped)


def _task_markers(markers: list[dict]) -> list[dict]:
    return [m for m in markers if np.array_equal(m["rgba"], MARKER_RGBA)]


def test_line_markers_draw_the_path_and_the_reference_point():
    env, markers = _markers_after("line", 60)
    ours = _task_markers(markers)
    capsules = [m for m in ours if m["type"] == CAPSULE]
    assert len(capsules) == 1  # a straight path: one capsule however many points tabulate it
    start, goal = env.unwrapped.task.reference.position[0], env.unwrapped.task.reference.position[-1]
    middles = np.array([m["pos"][:2] for m in capsules]) - start  # on the line from start to goal
    np.testing.assert_allclose(goal - start, OPTIONS["line"]["goal"], atol=1e-12)
    direction = (goal - start) / np.linalg.norm(goal - start)
    np.testing.assert_allclose(direction[0] * middles[:, 1] - direction[1] * middles[:, 0], 0.0, atol=1e-6)
    length = 2 * sum(m["size"][1] for m in capsules)  # mjv_initGeom's capsule size: radius, half-length
    assert length == pytest.approx(np.linalg.norm(goal - start), rel=1e-6)  # MjvGeom holds floats
    (point,) = [m for m in ours if m["type"] == SPHERE]
    np.testing.assert_allclose(point["pos"][:2], env.unwrapped.reference()["position"])


def test_a_path_is_drawn_through_its_turns():
    t = np.linspace(0.0, 1.0, 1000)
    corner = path_markers(np.r_[np.c_[t, 0 * t], np.c_[1 + 0 * t, t]])  # an L, with the corner held a while
    assert len(corner) == 2
    np.testing.assert_allclose([m["size"][1] for m in corner], 0.5, rtol=1e-6)  # half-lengths of two 1 m legs
    arc = path_markers(np.c_[np.cos(3 * t), np.sin(3 * t)])
    assert len(arc) == MAX_PATH_SEGMENTS
    np.testing.assert_allclose(np.hypot(*np.array([m["pos"][:2] for m in arc]).T), 1.0, atol=2e-3)  # chords' middles
    assert path_markers(np.zeros((5, 2))) == []  # a reference at rest has no path


def test_goal_marker_stands_on_the_goal():
    env, markers = _markers_after("goal", 5)
    goal = env.unwrapped.task.reference.position[0]
    ours = _task_markers(markers)
    assert [m["type"] for m in ours] == [CYLINDER, CYLINDER]  # the disc and the pole
    for marker in ours:
        np.testing.assert_allclose(marker["pos"][:2], goal)
    pole_top = ours[1]["pos"][2] + ours[1]["size"][1]
    assert pole_top == pytest.approx(env.unwrapped.params.shell_radius, rel=1e-3)


def test_velocity_arrow_points_along_the_command():
    env, markers = _markers_after("velocity", 60)
    (arrow,) = [m for m in _task_markers(markers) if m["type"] == ARROW]
    heading = np.asarray(arrow["mat"]).reshape(3, 3)[:, 2]  # the arrow runs along its frame's z axis
    command = np.array(OPTIONS["velocity"]["commands"][0])
    np.testing.assert_allclose(heading, [*command / np.linalg.norm(command), 0.0], atol=1e-9)
    np.testing.assert_allclose(arrow["pos"][:2], env.unwrapped.reference()["position"])


def test_trail_fades_stays_bounded_and_restarts_on_reset():
    env, markers = _markers_after("line", 400)  # 8 s: longer than the trail
    trail = [m for m in markers if not np.array_equal(m["rgba"], MARKER_RGBA)]
    assert 0 < len(trail) <= TRAIL_DURATION / TRAIL_SPACING + 2
    alpha = np.array([m["rgba"][3] for m in trail])
    assert np.all(np.diff(alpha) > 0) and alpha.min() >= 0.0 and alpha.max() <= 1.0  # oldest first, faintest
    view = SceneMarkers()
    view(env.unwrapped)
    env.reset(seed=1)
    assert not [m for m in view(env.unwrapped) if not np.array_equal(m["rgba"], MARKER_RGBA)]


def test_markers_before_reset_are_none():
    env = gym.make(NOMINAL)
    assert SceneMarkers()(env.unwrapped) == []


def test_add_to_scene_keeps_the_geometry_and_respects_the_scene_size():
    env, markers = _markers_after("line", 60)
    model = env.unwrapped.model
    scene = mujoco.MjvScene(model, 10)
    assert add_to_scene(scene, markers) == 10 and scene.ngeom == 10
    for geom, marker in zip(scene.geoms, markers[:10], strict=True):
        size = marker["size"]
        expected = [size[0], size[0], size[1]] if marker["type"] in (CAPSULE, CYLINDER) else size
        np.testing.assert_allclose(geom.size, expected)
        np.testing.assert_allclose(geom.pos, marker["pos"])
    assert add_to_scene(scene, markers) == 0  # full


def test_render_reference_is_an_argument_that_pickles():
    env = gym.make(NOMINAL, render_reference=False)
    assert env.unwrapped.render_reference is False and gym.make(NOMINAL).unwrapped.render_reference is True
    import pickle

    assert pickle.loads(pickle.dumps(env.unwrapped)).render_reference is False


# -- rendering, in a subprocess ----------------------------------------------------------------------
PROBE = """
import gymnasium as gym, rollbot_gym
with gym.make("rollbot_gym/RollbotNominal-v1", render_mode="rgb_array", width=16, height=16) as env:
    env.reset(seed=0)
    env.render()
"""

RENDER_SCRIPT = """
import contextlib, sys
import gymnasium as gym, mujoco, numpy as np
import rollbot_gym
from rollbot_gym.agents.spec import load_policy
from rollbot_gym.tools.video import episode_frames
from rollbot_gym.tools.viewer import run

OPTIONS = %(options)r
W, H, STEPS = 160, 120, 60
out = {}

# markers in rgb_array, never in depth_array
for task, options in OPTIONS.items():
    for reference in (True, False):
        for mode in ("rgb_array", "depth_array"):
            with gym.make("rollbot_gym/RollbotNominal-v1", task=task, render_mode=mode, width=W, height=H,
                          render_reference=reference) as env:
                env.reset(seed=0, options=options)
                for _ in range(STEPS):
                    env.step(np.zeros(4, dtype=np.float32))
                out[f"{task}_{mode}_{reference}"] = env.render()


class States(gym.Wrapper):
    # the physics state at reset and after every step
    def reset(self, **kwargs):
        self.states = []
        result = self.env.reset(**kwargs)
        self.states.append(np.concatenate([self.unwrapped.data.qpos, self.unwrapped.data.qvel]))
        return result

    def step(self, action):
        result = self.env.step(action)
        self.states.append(np.concatenate([self.unwrapped.data.qpos, self.unwrapped.data.qvel]))
        return result


def states(render_mode=None, render_reference=True, record=False):
    env = States(gym.make("rollbot_gym/RollbotVSS-v1", render_mode=render_mode, width=W, height=H,
                          render_reference=render_reference))
    policy = load_policy("random", env)
    if record:
        list(episode_frames(env, policy, seed=3, max_seconds=STEPS * env.unwrapped.dt))
    else:
        observation, _ = env.reset(seed=3)
        for _ in range(STEPS):
            observation, *_ = env.step(policy.predict(observation)[0])
            if render_mode:
                env.render()
    env.close()
    return np.array(env.states)


out["states_bare"] = states()
out["states_markers"] = states("rgb_array")
out["states_no_markers"] = states("rgb_array", render_reference=False)
out["states_recorded"] = states("rgb_array", record=True)


class OffscreenViewer:
    # MuJoCo's passive viewer as run() uses it, drawing each sync offscreen: the robot plus user_scn
    def __init__(self, model, data):
        self.user_scn = mujoco.MjvScene(model, 300)
        self.renderer = mujoco.Renderer(model, H, W)
        self.data, self.frames, self.marker_counts = data, [], []

    def is_running(self):
        return True

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.renderer.update_scene(self.data, "track")
        scene = self.renderer.scene
        for geom in self.user_scn.geoms[:self.user_scn.ngeom]:
            target = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(target, geom.type, np.zeros(3), geom.pos, geom.mat.ravel(), geom.rgba)
            target.size[:] = geom.size
            scene.ngeom += 1
        self.marker_counts.append(self.user_scn.ngeom)
        self.frames.append(self.renderer.render())


# a frame larger than the models' offscreen buffer (640 x 480 in the MJCF files): the env grows it
with gym.make("rollbot_gym/RollbotNominal-v1", render_mode="rgb_array", width=800, height=600) as env:
    env.reset(seed=0)
    out["large_frame"] = env.render()

with gym.make("rollbot_gym/RollbotNominal-v1", max_episode_steps=5) as env:
    core = env.unwrapped
    viewer = OffscreenViewer(core.model, core.data)
    out["viewer_episodes"] = run(env, load_policy("controller", env), viewer, seed=0, steps=12, real_time=False)
    out["viewer_frames"] = np.array(viewer.frames)
    out["viewer_marker_counts"] = np.array(viewer.marker_counts)
np.savez(sys.argv[1], **out)
"""


@pytest.fixture(scope="module")
def gl(tmp_path_factory) -> Path:
    """A scratch folder, once rendering offscreen is known to work here (else every test using it skips)."""
    tmp = tmp_path_factory.mktemp("render")
    probe = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=tmp, env=RENDER_ENV, capture_output=True, text=True, timeout=600
    )  # seconds when idle; generous for a machine busy training
    if probe.returncode != 0:
        pytest.skip(
            f"offscreen rendering with MUJOCO_GL=egl is unavailable here: a probe subprocess could not "
            f"render the env (rc={probe.returncode}): {probe.stderr.strip()[-300:]}"
        )
    return tmp


@pytest.fixture(scope="module")
def rendered(gl) -> dict[str, np.ndarray]:
    path = gl / "rendered.npz"
    result = subprocess.run(
        [sys.executable, "-c", RENDER_SCRIPT % {"options": OPTIONS}, str(path)],
        cwd=gl,
        env=RENDER_ENV,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert result.returncode == 0, f"the rendering subprocess failed:\n{result.stderr[-3000:]}"
    with np.load(path) as data:
        return dict(data)


@pytest.mark.parametrize("task", OPTIONS)
def test_marker_colour_is_in_the_frame_only_with_render_reference(rendered, task):
    assert magenta_pixels(rendered[f"{task}_rgb_array_True"]) >= 20
    assert magenta_pixels(rendered[f"{task}_rgb_array_False"]) == 0


@pytest.mark.parametrize("task", OPTIONS)
def test_depth_is_unaffected_by_the_markers(rendered, task):
    np.testing.assert_array_equal(rendered[f"{task}_depth_array_True"], rendered[f"{task}_depth_array_False"])


@pytest.mark.parametrize("variant", ["markers", "no_markers", "recorded"])
def test_rendering_markers_and_recording_change_no_state(rendered, variant):
    bare = rendered["states_bare"]
    assert bare.shape[0] == 61 and np.abs(np.diff(bare[:, :2], axis=0)).max() > 0  # the shell moved
    np.testing.assert_array_equal(rendered[f"states_{variant}"], bare)  # bit for bit


def test_a_frame_larger_than_the_models_offscreen_buffer_renders(rendered):
    frame = rendered["large_frame"]
    assert frame.shape == (600, 800, 3)
    # A buffer smaller than the frame leaves the rows or columns past it black: the scene has none.
    blank = frame.max(axis=2) == 0
    assert not blank.all(axis=1).any() and not blank.all(axis=0).any()


def test_viewer_loop_runs_offscreen_and_resets_at_episode_end(rendered):
    assert rendered["viewer_episodes"] == 3  # 12 steps of 5-step episodes: resets after steps 5 and 10
    frames = rendered["viewer_frames"]
    assert frames.shape == (12, 120, 160, 3) and frames.std() > 1.0
    assert np.all(rendered["viewer_marker_counts"] > 0)  # markers drawn at every sync


def _run(args: list[str], cwd: Path, env: dict | None = None, timeout: int = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env or RENDER_ENV, capture_output=True, text=True, timeout=timeout
    )


def test_record_writes_videos_of_the_expected_length_and_size(gl):
    record = ["-m", "rollbot_gym", "record"]
    common = ["--env-id", NOMINAL, "--env-kwargs", "width=96", "height=64", "--seed", "1"]
    mp4, gif = gl / "controller.mp4", gl / "compare.gif"
    result = _run([*record, "--policy", "controller", *common, "--max-seconds", "0.5", "--out", str(mp4)], gl)
    assert result.returncode == 0, result.stderr[-3000:]
    frames = iio.imread(mp4, plugin="FFMPEG", index=None)
    assert frames.shape == (26, 64, 96, 3)  # reset + 25 steps of 20 ms
    assert iio.immeta(mp4, plugin="FFMPEG")["fps"] == 50  # the env's render_fps
    result = _run(
        [
            *record,
            "--policy",
            "controller",
            "--compare",
            "random",
            *common,
            "--max-seconds",
            "0.4",
            "--every",
            "2",
            "--out",
            str(gif),
        ],
        gl,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    frames = iio.imread(gif, index=None)
    assert frames.shape[1:] == (64, 192, 3) and frames.shape[0] == 11  # 21 frames, every second kept
    assert iio.immeta(gif, index=0)["duration"] == 40  # ms: 25 fps, still real time


def test_record_says_when_a_policy_is_unavailable(tmp_path):
    result = _run(
        ["-m", "rollbot_gym", "record", "--policy", "sb3:/nowhere/agent.zip", "--out", str(tmp_path / "x.mp4")],
        tmp_path,
    )
    assert result.returncode == 1 and "no agent file" in result.stderr and not (tmp_path / "x.mp4").exists()


def test_benchmark_video_records_the_first_episodes_of_each_row(gl):
    out = gl / "benchmark"
    result = _run(
        [
            "-m",
            "rollbot_gym",
            "benchmark",
            "--policies",
            "controller",
            "random",
            "--agents",
            "--robots",
            "nominal",
            "--tasks",
            "goal",
            "--seeds",
            "0",
            "1",
            "--video",
            "1",
            "--out",
            str(out),
            "--env-kwargs",
            "max_episode_steps=10",
            "width=96",
            "height=64",
        ],
        gl,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    videos = sorted(p.name for p in (out / "videos").iterdir())
    # The env's settings beyond its robot and task name the files, as they fill the table's env column.
    assert videos == [
        "controller_nominal_goal_RollbotNominal-v1_max_episode_steps=10_seed0.mp4",
        "random_nominal_goal_RollbotNominal-v1_max_episode_steps=10_seed0.mp4",
    ]
    assert iio.imread(out / "videos" / videos[0], plugin="FFMPEG", index=None).shape == (11, 64, 96, 3)


def test_record_video_wrapper_works_on_the_env(gl):
    pytest.importorskip("moviepy", reason="Gymnasium's RecordVideo writes through moviepy (gymnasium[other])")
    script = textwrap.dedent("""
        import sys
        import gymnasium as gym, numpy as np, rollbot_gym
        env = gym.make("rollbot_gym/RollbotNominal-v1", render_mode="rgb_array", width=96, height=64,
                       max_episode_steps=10)
        env = gym.wrappers.RecordVideo(env, sys.argv[1], episode_trigger=lambda episode: True, disable_logger=True)
        env.reset(seed=0)
        done = False
        while not done:
            *_, terminated, truncated, _ = env.step(np.zeros(4, dtype=np.float32))
            done = terminated or truncated
        env.close()
    """)
    result = _run(["-c", script, str(gl / "record_video")], gl)
    assert result.returncode == 0, result.stderr[-3000:]
    (video,) = (gl / "record_video").glob("*.mp4")
    frames = iio.imread(video, plugin="FFMPEG", index=None)
    assert frames.shape[1:] == (64, 96, 3) and len(frames) in (10, 11)  # moviepy may drop the 11th (its timing)


@pytest.mark.skipif(sys.platform != "linux", reason="elsewhere GLFW needs no DISPLAY to open a window")
def test_viewer_without_a_display_says_so_and_exits_non_zero(tmp_path):
    headless = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = _run(["-m", "rollbot_gym", "view", "--policy", "random", "--env-id", NOMINAL], ROOT, headless)
    assert result.returncode == 1
    assert result.stderr.startswith("rollbot-gym view: the live viewer needs a display")
    assert "rollbot-gym record" in result.stderr and len(result.stderr.strip().splitlines()) == 1
