"""Episode metrics shared by every policy: run an episode, score it, aggregate the scores.

:func:`run_episode` steps one (non-vector) environment with any object that has SB3's
``predict`` (:mod:`rollbot_gym.agents.spec`) and records each step's ``info`` and the shell
centre's position. :func:`episode_metrics` turns the record into numbers:

======================  ==========================================================================
``success``             1 if the last step's ``is_success`` holds (the task's own test), else 0
``physics_error``       1 if the episode ended because the simulation diverged
``length``              control steps
``return``              sum of rewards
``tracking_rms/max``    RMS and maximum of ``tracking_error`` over the steps (m)
``final_error``         ``tracking_error`` at the last step (m)
``tracking_max_path``   ``tracking_max`` over the length of the reference's path (a fraction; NaN
                        for a path shorter than :data:`MIN_DISTANCE`, e.g. a fixed goal)
``distance``            path length of the shell centre, from ``qpos[0:2]`` at reset and every step (m);
                        on terrain from ``qpos[0:3]``, along the ground
``<measure>``           episode total of a per-step energy in ``info`` (J), for each of
                        :data:`ENERGY_MEASURES`
``<measure>_per_m``     that total over ``distance`` (J/m); NaN below :data:`MIN_DISTANCE`
``peak_force``          largest ``|actuator_force|`` of any actuator at any step (N); the env
                        reports each step's last physics step
``cost_of_transport``   ``energy / (M g distance)``, ``M`` the robot's total mass, dimensionless
======================  ==========================================================================

A caller may measure numbers of its own on the state each episode starts from: ``at_reset`` of
:func:`run_episode` and :func:`evaluate` (the benchmark's tracking floor, say) returns a dict that
the episode keeps (``Episode.extra``) and :func:`episode_metrics` adds to its numbers.

Energy measures: ``work_positive`` (mechanical work of a drive without regeneration),
``joule_loss`` (motor copper loss), ``work_net`` (signed mechanical work; springs and the
floor can return energy, so it may be negative) and ``energy``: whatever the environment's
``energy_model`` charges (``"electrical"`` by default, i.e. positive mechanical plus copper
loss). Absolute work, ``sum |P| dt``, is not in ``info``: it is ``energy`` in an environment
made with ``energy_model="absolute_work"``.

:func:`aggregate` gives mean, standard deviation and maximum of each metric over episodes,
ignoring NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

from rollbot_gym.agents.spec import Policy

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

ENERGY_MEASURES = ("work_positive", "joule_loss", "work_net", "energy")
MIN_DISTANCE = 1e-3  # m: below this, energy per metre and cost of transport are NaN
STATISTICS = ("mean", "std", "max")


@dataclass
class Episode:
    """What one episode recorded: per-step info values and the centre and reference paths."""

    seed: int | None
    total_mass: float  # kg
    gravity: float  # m/s^2
    energy_model: str
    # The centre (x, y) at reset and each step ((x, y, z) on terrain: on_ground), and the reference
    # point at the same times (on terrain with the ground's height there).
    positions: list[np.ndarray] = field(default_factory=list)
    references: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    infos: list[dict] = field(default_factory=list)  # the step infos (not the reset one)
    extra: dict[str, float] = field(default_factory=dict)  # what the caller's at_reset measured at the start

    def series(self, key: str) -> np.ndarray:
        """One info key over the steps, as an array (``(n,)`` or ``(n, nu)``)."""
        return np.array([info[key] for info in self.infos], dtype=float)

    @property
    def path(self) -> np.ndarray:
        """Centre positions, ``(n + 1, 2)`` (``(n + 1, 3)`` on terrain)."""
        return np.array(self.positions)

    @property
    def reference_path(self) -> np.ndarray:
        """Reference points, ``(n + 1, 2)`` (``(n + 1, 3)`` on terrain)."""
        return np.array(self.references)


def _observe(env: gym.Env, episode: Episode) -> None:
    core = cast("RollbotEnv", env.unwrapped)
    reference = np.asarray(core.reference()["position"], dtype=float)
    episode.positions.append(on_ground(core.data.qpos, core.ground))
    episode.references.append(reference if core.ground is None else np.append(reference, core.ground.height(reference)))


def on_ground(qpos: np.ndarray, ground: Any) -> np.ndarray:
    """The centre's position as the metrics follow it: ``(x, y)`` on flat ground; ``(x, y, z)`` on
    terrain (``ground`` not None), so that distances are measured along the ground."""
    return qpos[0:2].copy() if ground is None else qpos[0:3].copy()


def _start(env: gym.Env, seed: int | None) -> Episode:
    """A new record of the episode ``env`` was just reset to, holding its first position."""
    core = cast("RollbotEnv", env.unwrapped)
    episode = Episode(
        seed, float(core.params.total_mass), float(np.linalg.norm(core.model.opt.gravity)), core.energy_model
    )
    _observe(env, episode)
    return episode


AtReset = Callable[[gym.Env], dict[str, float]]
"""Numbers measured on the env an episode was just reset to, before its first step."""


def run_episode(
    env: gym.Env,
    policy: Policy,
    seed: int | None,
    deterministic: bool = True,
    options: dict | None = None,
    at_reset: AtReset | None = None,
) -> Episode:
    """One episode from ``env.reset(seed=seed, options=options)`` to termination or truncation;
    ``at_reset(env)``, where given, measures the state it starts from into ``Episode.extra``."""
    observation, _ = env.reset(seed=seed, options=options)
    episode = _start(env, seed)
    if at_reset is not None:
        episode.extra.update(at_reset(env))
    state, start = None, np.array([True])
    done = False
    while not done:
        action, state = policy.predict(observation, state=state, episode_start=start, deterministic=deterministic)
        observation, reward, terminated, truncated, info = env.step(action)
        start = np.array([False])
        episode.rewards.append(float(reward))
        episode.infos.append(info)
        _observe(env, episode)
        done = terminated or truncated
    return episode


def path_length(path: np.ndarray) -> float:
    """Sum of the segment lengths of a ``(n, 2)`` polyline (m)."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def _per_distance(value: float, distance: float) -> float:
    return value / distance if distance >= MIN_DISTANCE else float("nan")


def episode_metrics(episode: Episode) -> dict[str, float]:
    """The numbers of one episode (see the module docstring for names and units)."""
    if not episode.infos:
        raise ValueError("the episode has no steps")
    last = episode.infos[-1]
    error = episode.series("tracking_error")
    error = error[np.isfinite(error)]  # NaN on a step that diverged
    distance = path_length(episode.path)
    metrics = {
        "success": float(bool(last["is_success"])),
        "physics_error": float(bool(last.get("physics_error"))),
        "length": float(len(episode.infos)),
        "return": float(np.sum(episode.rewards)),
        "tracking_rms": float(np.sqrt(np.mean(error**2))) if error.size else float("nan"),
        "tracking_max": float(error.max()) if error.size else float("nan"),
        "final_error": float(error[-1]) if error.size else float("nan"),
        "distance": distance,
        "peak_force": float(np.abs(episode.series("actuator_force")).max()),
    }
    metrics["tracking_max_path"] = _per_distance(metrics["tracking_max"], path_length(episode.reference_path))
    for measure in ENERGY_MEASURES:
        total = float(episode.series(measure).sum())
        metrics[measure] = total
        metrics[f"{measure}_per_m"] = _per_distance(total, distance)
    weight = episode.total_mass * episode.gravity
    metrics["cost_of_transport"] = _per_distance(metrics["energy"] / weight, distance)
    metrics.update({key: float(value) for key, value in episode.extra.items()})
    return metrics


def _statistics(values: np.ndarray) -> dict[str, float]:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return {name: float("nan") for name in STATISTICS}
    return {"mean": float(finite.mean()), "std": float(finite.std()), "max": float(finite.max())}


def aggregate(per_episode: Sequence[dict[str, float]]) -> dict[str, dict[str, float]]:
    """Mean, standard deviation and maximum of each metric over episodes, NaN ignored."""
    if not per_episode:
        raise ValueError("no episodes to aggregate")
    return {key: _statistics(np.array([m[key] for m in per_episode], dtype=float)) for key in per_episode[0]}


class EpisodeMetrics(gym.Wrapper):
    """Records each episode as :func:`run_episode` does and, at its last step, adds its
    :func:`episode_metrics` to ``info["episode_metrics"]``: the same numbers as the benchmark's, for
    loops that step the env themselves (SB3's ``EvalCallback``, a ``VecEnv``)."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self.episode = _start(self.env, seed)
        return observation, info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.episode.rewards.append(float(reward))
        self.episode.infos.append(info)
        _observe(self.env, self.episode)
        if terminated or truncated:
            info = {**info, "episode_metrics": episode_metrics(self.episode)}
        return observation, reward, terminated, truncated, info


def evaluate(
    env: gym.Env, policy: Policy, seeds: Iterable[int], deterministic: bool = True, at_reset: AtReset | None = None
) -> list[Episode]:
    """One episode per seed, in order, each from ``reset(seed=seed)`` (``at_reset`` as :func:`run_episode`)."""
    return [run_episode(env, policy, seed, deterministic, at_reset=at_reset) for seed in seeds]


def evaluation_episodes(env: gym.Env, policy: Policy, first_seed: int, count: int, envs: int = 1) -> list[Episode]:
    """The ``count`` episodes a training run's evaluation plays
    (:class:`rollbot_gym.training.callbacks.MetricsEvalCallback`) in ``envs`` envs (``rollbot-gym train
    --eval-envs``): env ``i`` plays ``(count + i) // envs`` of them (SB3's ``evaluate_policy``), the first from
    ``reset(seed=first_seed + i)``, the others from unseeded resets that go on drawing from that seed. ``env``
    plays them all, one after the other."""
    played = []
    for i in range(envs):
        played += [run_episode(env, policy, first_seed + i if j == 0 else None) for j in range((count + i) // envs)]
    return played
