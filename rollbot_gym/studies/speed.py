"""Speed of the environments, side by side in one run: steps per second and ratios.

Measured by :func:`measure`, each over interleaved rounds (medians reported):

- raw physics: ``mujoco.mj_step`` of each robot model for the env's substeps (``frame_skip``);
- ``env.step`` of each robot (unwrapped, and as ``gym.make`` returns it), and Gymnasium's
  ``Hopper-v5`` as an outside reference; also the coarser physics step (:data:`FAST_PHYSICS`:
  the same 20 ms control step);
- the floor of any Python step around the same physics (:class:`FloorEnv`: action check, the
  physics steps with their force and speed records, an ``info``, and nothing else);
- vector envs of N robots: ``gym.make_vec`` sync and async, SB3 ``DummyVecEnv`` and
  ``SubprocVecEnv``, and the native batched env (``vector_entry_point``) at several N;
- memory per robot of the batched env (:func:`memory_per_robot`).

:func:`ppo_throughput` measures SB3 PPO's training throughput (same PPO settings and number of
envs) on our env, through ``DummyVecEnv`` and through the native adapter
(:class:`~rollbot_gym.envs.sb3.RollbotSb3VecEnv`), and on Hopper; :func:`profile_step` where one
``env.step`` spends its time (pyinstrument). :func:`tables` and :func:`ppo_text` write the results
as the Markdown of ``docs/results/speed.md``.

Ratios are against raw physics (single env) and against ``SyncVectorEnv`` (vector envs), always
from the same run. Steps per second are the machine's; the ratios are the code's, so
:func:`ratios` and :func:`drifted` compare them with a committed table (a timing: a script's check,
never a test). ``rollbot-gym bench-speed`` (:mod:`rollbot_gym.cli.bench_speed`) runs it; the
vector and PPO parts need Stable-Baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import mujoco
import numpy as np

import rollbot_gym
from rollbot_gym.model.robots import ROBOTS, RobotLayout, build_model
from rollbot_gym.tools.tables import markdown_table

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv

    from rollbot_gym.envs.rollbot import RollbotEnv

README_SECTION = "speed-table"
MAX_PROCESSES = 8  # N up to which the process-based vector envs are measured
FAST_PHYSICS: dict[str, Any] = {"timestep": 0.005, "frame_skip": 4}  # the coarser physics step, same control step
FAST_ROBOTS = ("nominal", "vss")  # the robots measured at the coarser step
HOPPER = "Hopper-v5 env.step"


def rate(step: Callable[[], None], count: int, calls: int) -> float:
    """Items per second of ``calls`` calls of ``step``, each advancing ``count`` items."""
    start = time.perf_counter()
    for _ in range(calls):
        step()
    return count * calls / (time.perf_counter() - start)


def raw_physics(robot: str, frame_skip: int, timestep: float | None = None) -> Callable[[], None]:
    """``frame_skip`` calls of ``mj_step`` on the robot's model from its home keyframe, as one call."""
    model = build_model(robot, timestep)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    return lambda: mujoco.mj_step(model, data, nstep=frame_skip)


class FloorEnv(gym.Env):
    """The least a Python ``env.step`` around the same physics does: check and clip the action, set
    ``ctrl``, run the physics steps recording each one's actuator forces and speeds (what the energy
    accounting needs), return an observation and an ``info`` of the env's size. No servo, energy,
    observation or reward arithmetic: its speed bounds what any Python step can reach."""

    def __init__(self, robot: str, frame_skip: int, timestep: float | None = None):
        from rollbot_gym.sim.core import consecutive

        self.model = build_model(robot, timestep)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        layout = RobotLayout.from_model(self.model)
        nu, self.frame_skip = len(layout.actuators), frame_skip
        self.action_space = gym.spaces.Box(-1.0, 1.0, (nu,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (33,), dtype=np.float64)
        self._force, self._velocity = np.zeros((frame_skip, nu)), np.zeros((frame_skip + 1, nu))
        self._obs = np.zeros(33)
        actuators = consecutive(layout.actuators)  # views, as RollbotEnv reads them
        self._force_view = self.data.actuator_force[actuators]
        self._speed_view = self.data.qvel[consecutive(layout.spoke_qvel)]
        self._ctrl = self.data.ctrl[actuators]
        self._home = self._ctrl.copy()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._obs.copy(), {}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape or not np.isfinite(action).all():
            raise ValueError("bad action")
        self._ctrl[:] = self._home + 0.1 * action.clip(-1.0, 1.0)
        self._velocity[0] = self._speed_view
        for k in range(self.frame_skip):
            mujoco.mj_step(self.model, self.data)
            self._force[k] = self._force_view
            self._velocity[k + 1] = self._speed_view
        info: dict[str, Any] = {
            key: 0.0
            for key in (
                "tracking_error",
                "work_net",
                "work_positive",
                "joule_loss",
                "energy",
                "spring_energy",
                "episode_energy",
                "reward_tracking",
                "reward_energy",
            )
        }
        info.update(actuator_force=self._force[-1].copy(), is_success=False, physics_error="")
        return self._obs.copy(), 0.0, False, False, info


def as_made(env: gym.Env) -> gym.Env:
    """``env`` behind the wrappers ``gym.make`` adds to a registered env."""
    return gym.wrappers.TimeLimit(gym.wrappers.OrderEnforcing(gym.wrappers.PassiveEnvChecker(env)), 10**9)


def single_env(env: gym.Env) -> Callable[[], None]:
    """One zero-action step of ``env`` per call (reset at the episode's end), after a seeded reset."""
    env.reset(seed=0)
    action = np.zeros(cast(gym.spaces.Box, env.action_space).shape)

    def step():
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return step


def vector_env(env) -> Callable[[], None]:
    """One zero-action step of a Gymnasium vector env per call."""
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    return lambda: env.step(action)


def sb3_vec(env) -> Callable[[], None]:
    """One zero-action step of an SB3 VecEnv per call."""
    env.reset()
    action = np.zeros((env.num_envs,) + env.action_space.shape)
    return lambda: env.step(action)


def rss_bytes() -> int:
    """This process's resident memory (Linux)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def memory_per_robot(n: int) -> float:
    """Resident memory added by a batched env of ``n`` robots, per robot (MiB)."""
    from rollbot_gym.envs.vector import RollbotVectorEnv

    before = rss_bytes()
    env = RollbotVectorEnv(n, robot="vss")
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    used = rss_bytes() - before
    env.close()
    return used / n / 2**20


# -- the benchmark ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """How long :func:`measure` measures: interleaved rounds, the vector envs' sizes, the calls of each
    entry a round, and the PPO runs' envs, steps and rounds. :meth:`quick` is the command's ``--quick``.

    >>> Settings.quick().repeats, Settings.quick().sizes
    (3, (8, 64))
    """

    repeats: int = 7
    sizes: tuple[int, ...] = (1, 8, 64, 256)
    calls: int = 300
    ppo_envs: tuple[int, ...] = (4, 16)
    ppo_steps: int = 16384
    ppo_repeats: int = 3

    @classmethod
    def quick(cls, **changes) -> Settings:
        """Fewer rounds, sizes, calls and PPO steps (a minute or two); ``changes`` on top."""
        return cls(**{"repeats": 3, "sizes": (8, 64), "calls": 100, "ppo_steps": 4096, "ppo_repeats": 1, **changes})


@dataclass(frozen=True)
class Speed:
    """:func:`measure`'s result: the median rate of each entry (steps/s; a single env's entries by
    label, a vector env's by (label, N), in robot steps/s), and the batched env's memory per robot."""

    frame_skip: int
    repeats: int
    sizes: tuple[int, ...]
    median: dict
    memory_mib: float


def single_entries(frame_skip: int) -> dict[str, Callable[[], None]]:
    """The single-env entries of the table, by label, each a step to time."""
    single: dict[str, Callable[[], None]] = {}
    for robot in ROBOTS:
        env_id = rollbot_gym.ROBOT_IDS[robot]
        single[f"raw mj_step x{frame_skip} ({robot})"] = raw_physics(robot, frame_skip)
        single[f"env.step unwrapped ({robot})"] = single_env(gym.make(env_id).unwrapped)
        single[f"gym.make env.step ({robot})"] = single_env(gym.make(env_id))
        single[f"floor: FloorEnv.step ({robot})"] = single_env(as_made(FloorEnv(robot, frame_skip)))
    for robot in FAST_ROBOTS:
        fast = FAST_PHYSICS["frame_skip"]
        single[f"raw mj_step x{fast} at 5 ms ({robot})"] = raw_physics(robot, fast, FAST_PHYSICS["timestep"])
        single[f"gym.make env.step at 5 ms ({robot})"] = single_env(
            gym.make(rollbot_gym.ROBOT_IDS[robot], **FAST_PHYSICS)
        )
        floor = FloorEnv(robot, fast, FAST_PHYSICS["timestep"])
        single[f"floor: FloorEnv.step at 5 ms ({robot})"] = single_env(as_made(floor))
    single[HOPPER] = single_env(gym.make("Hopper-v5"))
    return single


# The terrain IDs against their flat IDs, at the training recipes' step: the ground as each ID draws it,
# a grade alone (the floor plane never moves) and a grade under a relief (posed every control step).
TERRAIN_GROUNDS = {
    "as registered": {},
    "grade 2 deg": {"grade_deg": 2.0, "roughness": 0.0},
    "grade 2 deg, relief 3 mm": {"grade_deg": 2.0, "roughness": 0.003},
}
TERRAIN_BATCH = 64  # robots of the batched terrain entries


def terrain_entries() -> tuple[dict, list]:
    """The terrain table's entries by (robot, ground, "single" or "batched"), each flat ID's among them
    (ground "flat"), and the envs to close afterwards."""
    from rollbot_gym.envs.vector import RollbotVectorEnv

    flat_ids = {"nominal": rollbot_gym.ROBOT_IDS["nominal"], "recommended": rollbot_gym.RECOMMENDED_ID}
    terrain_ids = {"nominal": "rollbot_gym/RollbotNominalTerrain-v0", "recommended": rollbot_gym.RECOMMENDED_TERRAIN_ID}
    entries: dict[tuple[str, str, str], Callable[[], None]] = {}
    closers = []
    for robot, flat_id in flat_ids.items():
        grounds: dict[str, tuple[str, dict[str, Any]]] = {"flat": (flat_id, {})}
        grounds |= {name: (terrain_ids[robot], kw) for name, kw in TERRAIN_GROUNDS.items()}
        for ground, (env_id, kwargs) in grounds.items():
            entries[(robot, ground, "single")] = single_env(gym.make(env_id, **FAST_PHYSICS, **kwargs))
            batched = RollbotVectorEnv(TERRAIN_BATCH, **{**gym.spec(env_id).kwargs, **FAST_PHYSICS, **kwargs})
            entries[(robot, ground, "batched")] = vector_env(batched)
            closers.append(batched)
    return entries, closers


def vector_entries(sizes: Sequence[int], max_processes: int = MAX_PROCESSES) -> tuple[dict, list]:
    """The vector-env entries of the table, by (label, N), and the envs to close afterwards; the
    process-based ones only up to ``max_processes`` envs (Stable-Baselines3)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from rollbot_gym.envs.vector import RollbotVectorEnv

    nominal = rollbot_gym.ROBOT_IDS["nominal"]
    vector: dict[tuple[str, int], Callable[[], None]] = {}
    closers: list[gym.vector.VectorEnv | VecEnv] = []
    for n in sizes:
        batched = RollbotVectorEnv(n, robot="nominal")
        vector[("batched (vector_entry_point)", n)] = vector_env(batched)
        sync = gym.make_vec(nominal, num_envs=n, vectorization_mode="sync")
        vector[("gym SyncVectorEnv", n)] = vector_env(sync)
        closers += [batched, sync]
        if n <= max_processes:  # one process per env: more than a few only thrash a 2-core machine
            async_env = gym.make_vec(nominal, num_envs=n, vectorization_mode="async")
            dummy = make_vec_env("rollbot_gym:" + nominal, n_envs=n, vec_env_cls=DummyVecEnv)
            subproc = make_vec_env("rollbot_gym:" + nominal, n_envs=n, vec_env_cls=SubprocVecEnv)
            vector[("gym AsyncVectorEnv", n)] = vector_env(async_env)
            vector[("SB3 DummyVecEnv", n)] = sb3_vec(dummy)
            vector[("SB3 SubprocVecEnv", n)] = sb3_vec(subproc)
            closers += [async_env, dummy, subproc]
    return vector, closers


def measure(settings: Settings = Settings(), max_processes: int = MAX_PROCESSES) -> Speed:
    """Every entry of the single-env and vector-env tables over ``settings.repeats`` interleaved rounds,
    and the batched env's memory per robot at N=64 (the PPO runs are :func:`ppo_throughput`).

    >>> speed = measure(Settings(repeats=1, sizes=(1,), calls=2))  # doctest: +SKIP
    >>> sorted(ratios(tables(speed)))[:1]  # doctest: +SKIP
    ['1 SB3 DummyVecEnv: ratio to SyncVectorEnv']
    """
    frame_skip = cast("RollbotEnv", gym.make(rollbot_gym.ROBOT_IDS["nominal"]).unwrapped).frame_skip
    single = single_entries(frame_skip)
    vector, closers = vector_entries(settings.sizes, max_processes)
    terrain, terrain_closers = terrain_entries()
    closers += terrain_closers
    results: dict = {key: [] for key in list(single) + list(vector) + list(terrain)}
    calls = settings.calls
    for _ in range(settings.repeats):  # interleave so that load changes hit every entry alike
        for name, step in single.items():
            results[name].append(rate(step, 1, calls))
        for (name, n), step in vector.items():
            results[(name, n)].append(rate(step, n, max(5, calls // max(1, n // 4))))
        for key, step in terrain.items():
            n = TERRAIN_BATCH if key[2] == "batched" else 1
            results[key].append(rate(step, n, max(5, calls // max(1, n // 4))))
    median = {key: float(np.median(values)) for key, values in results.items()}
    for env in closers:
        env.close()
    return Speed(frame_skip, settings.repeats, tuple(settings.sizes), median, memory_per_robot(64))


def tables(speed: Speed) -> str:
    """The single-env and vector-env tables and the memory line: the speed section of
    ``docs/results/speed.md``."""
    median, frame_skip, repeats = speed.median, speed.frame_skip, speed.repeats
    single = []
    hopper = median[HOPPER]
    for robot in ROBOTS:
        raw = median[f"raw mj_step x{frame_skip} ({robot})"]
        for label in (
            f"raw mj_step x{frame_skip} ({robot})",
            f"env.step unwrapped ({robot})",
            f"gym.make env.step ({robot})",
            f"floor: FloorEnv.step ({robot})",
        ):
            value = median[label]
            single.append([label, f"{value:,.0f}", f"{value / raw:.2f}", f"{value / hopper:.2f}"])
    for robot in FAST_ROBOTS:
        raw_label = f"raw mj_step x{FAST_PHYSICS['frame_skip']} at 5 ms ({robot})"
        for label in (raw_label, f"gym.make env.step at 5 ms ({robot})", f"floor: FloorEnv.step at 5 ms ({robot})"):
            value = median[label]
            single.append([label, f"{value:,.0f}", f"{value / median[raw_label]:.2f}", f"{value / hopper:.2f}"])
    single.append(["Hopper-v5 env.step", f"{hopper:,.0f}", "", "1.00"])
    vector = []
    for n in speed.sizes:
        sync = median[("gym SyncVectorEnv", n)]
        for (name, size), value in ((k, v) for k, v in median.items() if isinstance(k, tuple) and len(k) == 2):
            if size == n:
                vector.append([str(n), name, f"{value:,.0f}", f"{value / sync:.2f}"])
    terrain = []
    for robot, ground, kind in (k for k in median if isinstance(k, tuple) and len(k) == 3):
        value, flat = median[(robot, ground, kind)], median[(robot, "flat", kind)]
        terrain.append([f"{robot} robot, {ground} ({kind} env)", f"{value:,.0f}", f"{value / flat:.2f}"])
    lines = [
        f"**Single environment** (env steps/s; {frame_skip} physics steps each; medians of {repeats})",
        "",
        markdown_table(["what", "steps/s", "ratio to raw physics", "ratio to Hopper-v5"], single),
        "",
        f"**Vector environments**, nominal robot (robot steps/s; medians of {repeats})",
        "",
        markdown_table(["N", "what", "robot steps/s", "ratio to SyncVectorEnv"], vector),
        "",
        f"**Terrain environments** at {FAST_PHYSICS['timestep'] * 1e3:g} ms x {FAST_PHYSICS['frame_skip']} "
        f"(steps/s: the single env's, and the batched env's robot steps at N={TERRAIN_BATCH}; medians of {repeats})",
        "",
        markdown_table(["what", "steps/s", "ratio to the flat env"], terrain),
    ]
    lines += ["", f"Memory of the batched env (VSS), per robot at N=64: {speed.memory_mib:.2f} MiB"]
    return "\n".join(lines)


# -- SB3 PPO's throughput, and a profile -----------------------------------------------------------------
def ppo_fps(make_env: Callable[[], VecEnv], steps: int) -> float:
    """SB3 PPO's training throughput (env steps/s) on a fresh VecEnv, fixed settings."""
    from stable_baselines3 import PPO

    env = make_env()
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, n_epochs=2, seed=0, device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    fps = steps / (time.perf_counter() - start)
    env.close()
    return fps


def ppo_throughput(sizes: Sequence[int], steps: int, repeats: int) -> dict[tuple[int, str, str], float]:
    """Median fps of PPO on Hopper-v5 and on the nominal robot (through ``DummyVecEnv`` and through
    :class:`~rollbot_gym.envs.sb3.RollbotSb3VecEnv`) at each number of envs, by (n_envs, env,
    vectorisation), over ``repeats`` interleaved rounds of ``steps`` steps.

    >>> print(ppo_text(ppo_throughput([4], 4096, 1), 4096, 1))  # doctest: +SKIP
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor

    from rollbot_gym.envs.sb3 import RollbotSb3VecEnv

    nominal = rollbot_gym.ROBOT_IDS["nominal"]
    out: dict[tuple[int, str, str], float] = {}
    for n in sizes:
        makers = {
            ("Hopper-v5", "DummyVecEnv"): lambda n=n: make_vec_env("Hopper-v5", n_envs=n, seed=0),
            ("rollbot nominal", "DummyVecEnv"): lambda n=n: make_vec_env("rollbot_gym:" + nominal, n_envs=n, seed=0),
            ("rollbot nominal", "RollbotSb3VecEnv"): lambda n=n: VecMonitor(RollbotSb3VecEnv(n, robot="nominal")),
        }
        runs: dict[tuple[str, str], list[float]] = {key: [] for key in makers}
        for _ in range(repeats):
            for key, make in makers.items():
                runs[key].append(ppo_fps(make, steps))
        out.update({(n, *key): float(np.median(values)) for key, values in runs.items()})
    return out


def ppo_text(fps: dict[tuple[int, str, str], float], steps: int, repeats: int) -> str:
    """:func:`ppo_throughput`'s table with its title, each fps also against Hopper-v5's at the same n_envs."""
    rows = [
        [str(n), env, vectorisation, f"{value:,.0f}", f"{value / fps[(n, 'Hopper-v5', 'DummyVecEnv')]:.2f}"]
        for (n, env, vectorisation), value in fps.items()
    ]
    title = (
        f"## SB3 PPO training throughput (fps; {steps} steps, n_steps=256, batch 256, 2 epochs; medians of {repeats})"
    )
    return f"{title}\n\n" + markdown_table(["n_envs", "env", "vectorisation", "fps", "ratio to Hopper-v5"], rows)


def profile_step(robot: str = "nominal", steps: int = 20_000) -> str:
    """pyinstrument's call tree (text) of ``steps`` calls of ``env.step``, as ``gym.make`` returns it.

    >>> print(profile_step("vss", 1000))  # doctest: +SKIP
    """
    from pyinstrument import Profiler

    step = single_env(gym.make(rollbot_gym.ROBOT_IDS[robot]))
    profiler = Profiler(interval=1e-4)
    profiler.start()
    for _ in range(steps):
        step()
    profiler.stop()
    return profiler.output_text(unicode=False, color=False)


# -- the committed ratios --------------------------------------------------------------------------------
def ratios(text: str) -> dict[str, float]:
    """The ratio columns of the speed tables in ``text``, by row and column ("row: column")."""
    found, header = {}, []
    for line in text.splitlines():
        if not line.startswith("|") or line.startswith("|---"):
            continue
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        if cells[0] in ("what", "N"):
            header = cells
            continue
        row = " ".join(cells[:2]) if header[0] == "N" else cells[0]
        for column, cell in zip(header, cells, strict=True):
            if column.startswith("ratio") and cell:
                found[f"{row}: {column}"] = float(cell)
    return found


def drifted(committed: dict[str, float], measured: dict[str, float], tolerance: float) -> list[str]:
    """The ratios that moved by more than ``tolerance`` (relative), and any the other table lacks."""
    lines = [
        f"{key}: committed {committed.get(key)}, measured {measured.get(key)}"
        for key in sorted(set(committed) ^ set(measured))
    ]
    for key in sorted(set(committed) & set(measured)):
        if abs(measured[key] - committed[key]) > tolerance * committed[key]:
            lines.append(f"{key}: committed {committed[key]:.2f}, measured {measured[key]:.2f}")
    return lines
