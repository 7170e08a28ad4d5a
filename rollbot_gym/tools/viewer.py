"""A live view for a desktop: MuJoCo's passive viewer, with a policy driving the env in real time.

    rollbot-gym view --policy controller --env-id rollbot_gym/RollbotNominal-v1

    >>> from rollbot_gym.tools.viewer import view
    >>> view("controller", "rollbot_gym/RollbotNominal-v1", seed=0)  # doctest: +SKIP

The window follows the shell and shows the task's markers and the trail (:mod:`rollbot_gym.envs.markers`);
an episode that ends is followed by a new one from ``reset()``; closing the window stops the run.
:func:`view` takes any policy spec of :mod:`rollbot_gym.agents.spec`. MuJoCo's viewer needs a
display: without one :func:`view` raises :class:`NoDisplay`, whose message says why and how to
record a video instead (``rollbot-gym record``). On macOS, run it with ``mjpython`` (MuJoCo's
passive viewer requires it there).

:func:`run` is the loop. It takes anything with the passive viewer's ``is_running()``, ``lock()``,
``sync()`` and ``user_scn``, so a test can run it offscreen.
"""

from __future__ import annotations

import time
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Protocol, cast

import gymnasium as gym
import mujoco
import mujoco.viewer
import numpy as np

from rollbot_gym.agents.spec import Policy, PolicySpec, load_policy
from rollbot_gym.envs.markers import SceneMarkers, add_to_scene

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

NO_DISPLAY = (
    "the live viewer needs a display, and this machine has none ({why}). Record a video instead: "
    "MUJOCO_GL=egl rollbot-gym record --policy {policy} --env-id {env_id} --out episode.mp4"
)


class NoDisplay(RuntimeError):
    """MuJoCo's viewer cannot open a window here: the message says why and what to run instead."""


class ViewerHandle(Protocol):
    """What :func:`run` needs of ``mujoco.viewer.launch_passive``'s handle."""

    user_scn: mujoco.MjvScene

    def is_running(self) -> bool: ...

    def lock(self) -> AbstractContextManager: ...

    def sync(self) -> None: ...


def run(
    env: gym.Env,
    policy: Policy,
    viewer: ViewerHandle,
    *,
    seed: int | None = None,
    steps: int | None = None,
    real_time: bool = True,
) -> int:
    """Step ``env`` with ``policy`` and show every step in ``viewer`` with the markers, until the viewer
    closes or after ``steps`` control steps; a new episode follows each that ends (the first from
    ``reset(seed=seed)``). ``real_time`` paces the steps at the env's ``dt``. Returns the episodes begun."""
    core, markers = cast("RollbotEnv", env.unwrapped), SceneMarkers()
    observation, _ = env.reset(seed=seed)
    state, start, episodes, taken = None, np.array([True]), 1, 0
    tick = time.perf_counter()
    while viewer.is_running() and (steps is None or taken < steps):
        action, state = policy.predict(observation, state=state, episode_start=start, deterministic=True)
        observation, _, terminated, truncated, _ = env.step(action)
        start, taken = np.array([False]), taken + 1
        if terminated or truncated:
            observation, _ = env.reset()
            state, start, episodes = None, np.array([True]), episodes + 1
        with viewer.lock():
            viewer.user_scn.ngeom = 0
            add_to_scene(viewer.user_scn, markers(core))
        viewer.sync()
        if real_time:
            tick += core.dt
            time.sleep(max(0.0, tick - time.perf_counter()))
    return episodes


def display_problem() -> str:
    """Why MuJoCo's viewer cannot open a window here (GLFW's own words), or ``""`` if it can."""
    import glfw  # MuJoCo's viewer runs on GLFW

    errors: list[str] = []
    # pyGLFW passes the description as bytes and takes None to remove the callback; its annotations say neither.
    glfw.set_error_callback(lambda code, description: errors.append(description.decode()))  # type: ignore[attr-defined]
    ready = glfw.init()
    glfw.set_error_callback(None)  # type: ignore[arg-type]
    if ready:
        glfw.terminate()  # the viewer initialises GLFW itself, on its own thread
        return ""
    return "; ".join(errors) or "GLFW could not be initialised"


# Gymnasium annotates Env.__exit__ as returning bool (it returns False), so mypy takes the with block for one that
# may swallow an exception and fall through without a return.
def view(  # type: ignore[return]
    policy: str | PolicySpec = "controller",
    env_id: str = "rollbot_gym/RollbotNominal-v1",
    env_kwargs: dict | None = None,
    seed: int | None = None,
) -> int:
    """Open MuJoCo's passive viewer on ``env_id`` (with ``env_kwargs``) and let the policy spec
    ``policy`` drive it (:func:`run`) until the window closes; the first episode from
    ``reset(seed=seed)``. Raises what :func:`rollbot_gym.agents.spec.load_policy` raises for a
    spec that cannot serve the env, then :class:`NoDisplay` without a display, before any window
    opens. Returns the episodes begun."""
    with gym.make(env_id, **(env_kwargs or {})) as env:
        loaded = load_policy(policy, env)  # a policy that cannot serve the env says so first
        problem = display_problem()
        if problem:
            raise NoDisplay(NO_DISPLAY.format(why=problem, policy=policy, env_id=env_id))
        core = cast("RollbotEnv", env.unwrapped)
        with mujoco.viewer.launch_passive(core.model, core.data) as viewer:
            with viewer.lock():  # follow the shell, from behind and above as the env's "track" camera
                viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                viewer.cam.trackbodyid = core.model.body("shell").id
                viewer.cam.distance, viewer.cam.azimuth, viewer.cam.elevation = 2.0, 90.0, -20.0
            return run(env, loaded, viewer, seed=seed)
