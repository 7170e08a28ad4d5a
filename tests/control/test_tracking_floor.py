"""The tracking floor: the model it rests on against MuJoCo, the bound against controllers, its
reference term against the quintic's closed form, and its command."""

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym  # noqa: F401  (registers the environments)
from rollbot_gym.agents.episodes import episode_metrics, path_length, run_episode
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.sensing import STATE
from rollbot_gym.control.tracking_floor import reaction_shift, tracking_floor
from rollbot_gym.control.tunings import TUNINGS
from rollbot_gym.model.analytic import SPOKE_AXES
from rollbot_gym.tools.readme import read_section

NOMINAL = "rollbot_gym/RollbotNominal-v1"


def test_the_point_the_masses_reaction_leaves_alone_moves_as_their_moment_says():
    """MuJoCo, from rest on a randomised robot with the masses swinging: ``x~ = x + u`` follows
    ``x~'' = (g/R) u`` (the bound's model) to 6 % of its travel (23 % with ``u`` 20 % off), while
    ``x`` alone does not."""
    env = gym.make(NOMINAL, task="line", randomize=True, timestep=0.002, frame_skip=1)
    env.reset(seed=3)
    core = env.unwrapped
    xs, us = [], []
    for step in range(200):  # 0.4 s, the masses swung by 20 mm at 5 Hz
        xs.append(core.data.xipos[core.layout.shell_body][:2].copy())
        us.append(reaction_shift(env))
        action = np.zeros(env.action_space.shape, dtype=np.float32)
        action[:4] = 0.2 * np.sin(2 * np.pi * 5.0 * step * core.dt + np.arange(4))
        env.step(action)
    x, u = np.array(xs), np.array(us)
    point = x + u
    gain = -core.model.opt.gravity[2] / core.params.shell_radius
    dt = core.dt
    speed = np.concatenate([[0.0 * point[0]], np.cumsum((u[1:] + u[:-1]) / 2, axis=0) * gain * dt])
    predicted = point[0] + np.concatenate([[0.0 * point[0]], np.cumsum((speed[1:] + speed[:-1]) / 2, axis=0) * dt])
    travel = np.abs(point - point[0]).max()
    assert travel > 1e-3
    assert np.abs(point - predicted).max() <= 0.06 * travel
    assert np.abs(x - predicted).max() >= 0.3 * travel  # the shell itself is pushed about by the masses


def _told_the_bias(env, seed: int) -> float:
    """Maximum error (fraction of the path) of `adaptive` given the true bias of the masses'
    centre from the first step, instead of estimating it."""
    # No estimate: the bias written into the memory stays as written.
    controller = ComShiftController(env, replace(TUNINGS["adaptive"], bias_time=1e9, bias_settle=0.0, bias_hold=0.0))

    class Told:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            state = controller.initial_state() if state is None else state
            masses = env.unwrapped.model.body_mass[env.unwrapped.layout.mass_bodies]
            q = controller.read(observation).q
            state[STATE["bias"]] = ((masses / controller.params.mass - 1.0) * q) @ SPOKE_AXES / 4.0
            return controller.predict(observation, state)

    episode = run_episode(env, Told(), seed)
    return episode_metrics(episode)["tracking_max"] / path_length(episode.reference_path)


@pytest.mark.parametrize("seed", [2, 4])
def test_no_controller_tracks_below_the_floor(seed):
    """On the two lines of the benchmark's 20 (randomised) where the adaptive controller strays
    most, neither it nor the controller told the true bias from the start beats the floor; the
    told one comes within 1.6 x of it, so the floor is not a loose bound."""
    env = gym.make(NOMINAL, task="line", randomize=True)
    env.reset(seed=seed)
    floor = tracking_floor(env)
    episode = run_episode(env, ComShiftController(env, "adaptive"), seed)
    path = path_length(episode.reference_path)
    adaptive = episode_metrics(episode)["tracking_max"] / path
    told = _told_the_bias(env, seed)
    assert floor / path <= told <= 1.6 * floor / path
    assert told < adaptive


def test_the_floor_of_a_centred_robot_is_the_lines_own():
    """Nominal masses at home, no reset noise: only the line's start is left, ``tau int exp(-s/tau)
    a_ref ds``, which for the quintic over ``L`` in ``T`` is ``60 L tau^3 / T^3 (1 - 6 tau/T + 12
    tau^2/T^2)`` to the next order."""
    env = gym.make(NOMINAL, task="line", reset_noise_scale=0.0)
    env.reset(seed=0)
    task = env.unwrapped.task
    length, travel = np.linalg.norm(task.goal), task.travel_time
    tau = np.sqrt(env.unwrapped.params.shell_radius / -env.unwrapped.model.opt.gravity[2])
    expected = 60 * length * tau**3 / travel**3 * (1 - 6 * tau / travel + 12 * tau**2 / travel**2)
    assert tracking_floor(env) == pytest.approx(expected, rel=0.01)


def test_the_floor_needs_an_episode_at_its_start():
    env = gym.make(NOMINAL, task="line")
    with pytest.raises(ValueError, match="reset"):
        tracking_floor(env)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.raises(ValueError, match="at rest"):
        tracking_floor(env)


def test_the_command_writes_the_floor_and_each_policy_per_line(tmp_path, capsys):
    from rollbot_gym.cli import tracking_floor as command

    readme = tmp_path / "README.md"
    readme.write_text("<!-- tracking-floor:start -->\n<!-- tracking-floor:end -->\n")
    assert (
        command.main(
            ["--policies", "controller:adaptive", "--robots", "nominal", "--seeds", "2", "--readme", str(readme)]
        )
        == 0
    )
    section = read_section(readme, "tracking-floor")
    assert "| 2 | 0.539 |" in section and "nominal: floor" in section and "x its line's floor" in section
    assert section.strip() in capsys.readouterr().out
