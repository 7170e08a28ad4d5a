"""A live view for a desktop: MuJoCo's passive viewer, with a policy driving the env in real time.

    python -m rollbot_gym.tools.viewer --policy controller --env-id rollbot_gym/RollbotNominal-v1

The window follows the shell and shows the task's markers and the trail (:mod:`rollbot_gym.envs.markers`);
an episode that ends is followed by a new one from ``reset()``; closing the window stops the run.
SPEC is any policy spec of :mod:`rollbot_gym.training.policies`. MuJoCo's viewer needs a display: without
one the command says so and exits with status 1 (``scripts/record.py`` makes a video instead).
On macOS, run it with ``mjpython`` (MuJoCo's passive viewer requires it there).

:func:`run` is the loop. It takes anything with the passive viewer's ``is_running()``, ``lock()``,
``sync()`` and ``user_scn``, so a test can run it offscreen.
"""

from __future__ import annotations

import argparse
import sys
import time
from contextlib import AbstractContextManager
from typing import Protocol

import gymnasium as gym
import mujoco
import mujoco.viewer
import numpy as np

from rollbot_gym.envs.markers import SceneMarkers, add_to_scene
from rollbot_gym.training.policies import Policy, PolicyUnavailable, load_policy, parse_env_kwargs

NO_DISPLAY = (
    "the live viewer needs a display, and this machine has none ({why}). Record a video instead:\n"
    "    MUJOCO_GL=egl python scripts/record.py --policy {policy} --env-id {env_id} --out episode.mp4"
)


class ViewerHandle(Protocol):
    """What :func:`run` needs of ``mujoco.viewer.launch_passive``'s handle."""

    user_scn: mujoco.MjvScene

    def is_running(self) -> bool: ...

    def lock(self) -> AbstractContextManager: ...

    def sync(self) -> None: ...


def run(env: gym.Env, policy: Policy, viewer: ViewerHandle, *, seed: int | None = None, steps: int | None = None,
        real_time: bool = True) -> int:
    """Step ``env`` with ``policy`` and show every step in ``viewer`` with the markers, until the viewer
    closes or after ``steps`` control steps; a new episode follows each that ends (the first from
    ``reset(seed=seed)``). ``real_time`` paces the steps at the env's ``dt``. Returns the episodes begun."""
    core, markers = env.unwrapped, SceneMarkers()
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
    glfw.set_error_callback(lambda code, description: errors.append(description.decode()))
    ready = glfw.init()
    glfw.set_error_callback(None)
    if ready:
        glfw.terminate()  # the viewer initialises GLFW itself, on its own thread
        return ""
    return "; ".join(errors) or "GLFW could not be initialised"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m rollbot_gym.tools.viewer", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="controller", metavar="SPEC", help="policy spec (default %(default)s)")
    p.add_argument("--env-id", default="rollbot_gym/RollbotNominal-v1", help="(default %(default)s)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="environment arguments, e.g. task=goal")
    p.add_argument("--seed", type=int, help="seed of the first episode's reset")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    problem = display_problem()
    if problem:
        print(NO_DISPLAY.format(why=problem, policy=args.policy, env_id=args.env_id), file=sys.stderr)
        return 1
    with gym.make(args.env_id, **parse_env_kwargs(args.env_kwargs)) as env:
        try:
            policy = load_policy(args.policy, env)
        except PolicyUnavailable as exc:
            print(f"cannot load {args.policy}: {exc}", file=sys.stderr)
            return 1
        core = env.unwrapped
        with mujoco.viewer.launch_passive(core.model, core.data) as viewer:
            with viewer.lock():  # follow the shell, from behind and above as the env's "track" camera
                viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                viewer.cam.trackbodyid = core.model.body("shell").id
                viewer.cam.distance, viewer.cam.azimuth, viewer.cam.elevation = 2.0, 90.0, -20.0
            run(env, policy, viewer, seed=args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
