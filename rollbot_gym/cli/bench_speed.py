"""Speed of the environments, side by side in one run: steps per second and ratios.

Measured, each over ``--repeats`` interleaved rounds (medians reported):

- raw physics: ``mujoco.mj_step`` of each robot model for the env's substeps (``frame_skip``);
- ``env.step`` of each robot (unwrapped, and as ``gym.make`` returns it), and Gymnasium's
  ``Hopper-v5`` as an outside reference; also the coarser physics step (``timestep=0.005,
  frame_skip=4``: the same 20 ms control step);
- the floor of any Python step around the same physics (:class:`FloorEnv`: action check, the
  physics steps with their force and speed records, an ``info``, and nothing else);
- vector envs of N robots: ``gym.make_vec`` sync and async, SB3 ``DummyVecEnv`` and
  ``SubprocVecEnv``, and the native batched env (``vector_entry_point``) at several N;
- memory per robot of the batched env, and SB3 PPO's training throughput (same PPO settings and
  number of envs) on our env, through ``DummyVecEnv`` and through the native adapter
  (:class:`~rollbot_gym.envs.sb3.RollbotSb3VecEnv`), and on Hopper.

    rollbot-gym bench-speed            # full table (a few minutes)
    rollbot-gym bench-speed --quick    # fewer repeats and sizes
    rollbot-gym bench-speed --profile  # where one env.step spends its time (pyinstrument)
    rollbot-gym bench-speed --no-ppo --vector-sizes 64 --check README.md

(``python scripts/bench_speed.py`` in a checkout is the same command.) The tables go to stdout;
``--readme FILE`` rewrites FILE's ``speed`` section, only when it is given. The SB3 rows need
Stable-Baselines3 (the ``train`` extra).

Ratios are against raw physics (single env) and against ``SyncVectorEnv`` (vector envs), always
from the same run. Steps per second are the machine's; the ratios are the code's, so ``--check
FILE`` compares them with the committed table and exits 1 naming each that moved by more than
``--tolerance`` (a timing, so a script's check and never a test; 7 rounds, the default, keep a
stray slow round from tripping it).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import rollbot_gym
from rollbot_gym.tools.readme import read_section, write_section
from rollbot_gym.model.robots import ROBOTS, build_model

README_SECTION = "speed-table"
MAX_PROCESSES = 8  # N up to which the process-based vector envs are measured
IDS = {"nominal": "rollbot_gym/RollbotNominal-v1", "spring": "rollbot_gym/RollbotSpring-v1", "vss": "rollbot_gym/RollbotVSS-v1"}


def rate(step: Callable[[], None], count: int, calls: int) -> float:
    """Items per second of ``calls`` calls of ``step``, each advancing ``count`` items."""
    start = time.perf_counter()
    for _ in range(calls):
        step()
    return count * calls / (time.perf_counter() - start)


FAST_PHYSICS = {"timestep": 0.005, "frame_skip": 4}  # the README's coarser physics step, same control step


def raw_physics(robot: str, frame_skip: int, timestep: float | None = None) -> Callable[[], None]:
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
        from rollbot_gym.model.robots import RobotLayout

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
        info = {key: 0.0 for key in ("tracking_error", "work_net", "work_positive", "joule_loss", "energy",
                                     "spring_energy", "episode_energy", "reward_tracking", "reward_energy")}
        info.update(actuator_force=self._force[-1].copy(), is_success=False, physics_error="")
        return self._obs.copy(), 0.0, False, False, info


def as_made(env: gym.Env) -> gym.Env:
    """``env`` behind the wrappers ``gym.make`` adds to a registered env."""
    return gym.wrappers.TimeLimit(gym.wrappers.OrderEnforcing(gym.wrappers.PassiveEnvChecker(env)), 10**9)


def single_env(env: gym.Env) -> Callable[[], None]:
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)

    def step():
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return step


def vector_env(env) -> Callable[[], None]:
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    return lambda: env.step(action)


def sb3_vec(env) -> Callable[[], None]:
    env.reset()
    action = np.zeros((env.num_envs,) + env.action_space.shape)
    return lambda: env.step(action)


def rss_bytes() -> int:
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


def ppo_fps(make_env: Callable[[], object], steps: int) -> float:
    """SB3 PPO's training throughput (env steps/s) on a fresh VecEnv, fixed settings."""
    from stable_baselines3 import PPO

    env = make_env()
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, n_epochs=2, seed=0, device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    fps = steps / (time.perf_counter() - start)
    env.close()
    return fps


def ppo_table(sizes: list[int], steps: int, repeats: int) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor

    from rollbot_gym.envs.sb3 import RollbotSb3VecEnv

    print(f"\n## SB3 PPO training throughput (fps; {steps} steps, n_steps=256, batch 256, 2 epochs; "
          f"medians of {repeats})\n")
    print("| n_envs | env | vectorisation | fps | ratio to Hopper-v5 |")
    print("|---|---|---|---|---|")
    for n in sizes:
        makers = {
            ("Hopper-v5", "DummyVecEnv"): lambda: make_vec_env("Hopper-v5", n_envs=n, seed=0),
            ("rollbot nominal", "DummyVecEnv"): lambda: make_vec_env("rollbot_gym:" + IDS["nominal"], n_envs=n, seed=0),
            ("rollbot nominal", "RollbotSb3VecEnv"): lambda: VecMonitor(RollbotSb3VecEnv(n, robot="nominal")),
        }
        runs: dict = {key: [] for key in makers}
        for _ in range(repeats):
            for key, make in makers.items():
                runs[key].append(ppo_fps(make, steps))
        hopper = float(np.median(runs[("Hopper-v5", "DummyVecEnv")]))
        for (env, vectorisation), values in runs.items():
            fps = float(np.median(values))
            print(f"| {n} | {env} | {vectorisation} | {fps:,.0f} | {fps / hopper:.2f} |")


def profile_step(robot: str, steps: int) -> None:
    """Print pyinstrument's call tree of ``steps`` calls of ``env.step`` (as ``gym.make`` returns it)."""
    from pyinstrument import Profiler

    step = single_env(gym.make(IDS[robot]))
    profiler = Profiler(interval=1e-4)
    profiler.start()
    for _ in range(steps):
        step()
    profiler.stop()
    print(profiler.output_text(unicode=False, color=False))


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
    lines = [f"{key}: committed {committed.get(key)}, measured {measured.get(key)}"
             for key in sorted(set(committed) ^ set(measured))]
    for key in sorted(set(committed) & set(measured)):
        if abs(measured[key] - committed[key]) > tolerance * committed[key]:
            lines.append(f"{key}: committed {committed[key]:.2f}, measured {measured[key]:.2f}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rollbot-gym bench-speed", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    parser.add_argument("--repeats", type=int, default=None, help="interleaved rounds (default 7, quick 3)")
    parser.add_argument("--vector-sizes", type=int, nargs="+", default=None, help="N for the vector envs")
    parser.add_argument("--no-ppo", action="store_true", help="skip the SB3 PPO throughput")
    parser.add_argument("--ppo-envs", type=int, nargs="+", default=[4, 16], help="n_envs of the PPO runs")
    parser.add_argument("--readme", type=Path, help=f"Markdown file whose {README_SECTION!r} section to rewrite "
                        "with the tables (the PPO table stays on stdout)")
    parser.add_argument("--check", type=Path, help=f"compare the ratios with FILE's {README_SECTION!r} section; "
                        "exit 1 if any moved by more than --tolerance")
    parser.add_argument("--tolerance", type=float, default=0.25, help="relative change --check allows (0.25)")
    parser.add_argument("--profile", choices=ROBOTS, help="only profile env.step of this robot (needs pyinstrument)")
    args = parser.parse_args(argv)
    if args.profile:
        gym.register_envs(rollbot_gym)
        profile_step(args.profile, 20_000)
        return 0
    repeats = args.repeats or (3 if args.quick else 7)
    sizes = args.vector_sizes or ([8, 64] if args.quick else [1, 8, 64, 256])
    calls = 100 if args.quick else 300
    gym.register_envs(rollbot_gym)
    frame_skip = gym.make(IDS["nominal"]).unwrapped.frame_skip

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from rollbot_gym.envs.vector import RollbotVectorEnv

    single: dict[str, Callable[[], None]] = {}
    for robot in ROBOTS:
        single[f"raw mj_step x{frame_skip} ({robot})"] = raw_physics(robot, frame_skip)
        single[f"env.step unwrapped ({robot})"] = single_env(gym.make(IDS[robot]).unwrapped)
        single[f"gym.make env.step ({robot})"] = single_env(gym.make(IDS[robot]))
        single[f"floor: FloorEnv.step ({robot})"] = single_env(as_made(FloorEnv(robot, frame_skip)))
    for robot in ("nominal", "vss"):
        fast = FAST_PHYSICS["frame_skip"]
        single[f"raw mj_step x{fast} at 5 ms ({robot})"] = raw_physics(robot, fast, FAST_PHYSICS["timestep"])
        single[f"gym.make env.step at 5 ms ({robot})"] = single_env(gym.make(IDS[robot], **FAST_PHYSICS))
        floor = FloorEnv(robot, fast, FAST_PHYSICS["timestep"])
        single[f"floor: FloorEnv.step at 5 ms ({robot})"] = single_env(as_made(floor))
    single["Hopper-v5 env.step"] = single_env(gym.make("Hopper-v5"))

    vector: dict[tuple[str, int], Callable[[], None]] = {}
    closers = []
    for n in sizes:
        batched = RollbotVectorEnv(n, robot="nominal")
        vector[("batched (vector_entry_point)", n)] = vector_env(batched)
        sync = gym.make_vec(IDS["nominal"], num_envs=n, vectorization_mode="sync")
        vector[("gym SyncVectorEnv", n)] = vector_env(sync)
        closers += [batched, sync]
        if n <= MAX_PROCESSES:  # one process per env: more than a few only thrash a 2-core machine
            async_env = gym.make_vec(IDS["nominal"], num_envs=n, vectorization_mode="async")
            dummy = make_vec_env("rollbot_gym:" + IDS["nominal"], n_envs=n, vec_env_cls=DummyVecEnv)
            subproc = make_vec_env("rollbot_gym:" + IDS["nominal"], n_envs=n, vec_env_cls=SubprocVecEnv)
            vector[("gym AsyncVectorEnv", n)] = vector_env(async_env)
            vector[("SB3 DummyVecEnv", n)] = sb3_vec(dummy)
            vector[("SB3 SubprocVecEnv", n)] = sb3_vec(subproc)
            closers += [async_env, dummy, subproc]

    results: dict = {key: [] for key in list(single) + list(vector)}
    for _ in range(repeats):  # interleave so that load changes hit every entry alike
        for name, step in single.items():
            results[name].append(rate(step, 1, calls))
        for (name, n), step in vector.items():
            results[(name, n)].append(rate(step, n, max(5, calls // max(1, n // 4))))
    median = {key: float(np.median(values)) for key, values in results.items()}
    for env in closers:
        env.close()

    lines = [f"**Single environment** (env steps/s; {frame_skip} physics steps each; medians of {repeats})", "",
             "| what | steps/s | ratio to raw physics | ratio to Hopper-v5 |", "|---|---|---|---|"]
    hopper = median["Hopper-v5 env.step"]
    for robot in ROBOTS:
        raw = median[f"raw mj_step x{frame_skip} ({robot})"]
        for label in (f"raw mj_step x{frame_skip} ({robot})", f"env.step unwrapped ({robot})",
                      f"gym.make env.step ({robot})", f"floor: FloorEnv.step ({robot})"):
            lines.append(f"| {label} | {median[label]:,.0f} | {median[label] / raw:.2f} | {median[label] / hopper:.2f} |")
    for robot in ("nominal", "vss"):
        raw_label = f"raw mj_step x{FAST_PHYSICS['frame_skip']} at 5 ms ({robot})"
        for label in (raw_label, f"gym.make env.step at 5 ms ({robot})", f"floor: FloorEnv.step at 5 ms ({robot})"):
            value = median[label]
            lines.append(f"| {label} | {value:,.0f} | {value / median[raw_label]:.2f} | {value / hopper:.2f} |")
    lines.append(f"| Hopper-v5 env.step | {hopper:,.0f} | | 1.00 |")

    lines += ["", f"**Vector environments**, nominal robot (robot steps/s; medians of {repeats})", "",
              "| N | what | robot steps/s | ratio to SyncVectorEnv |", "|---|---|---|---|"]
    for n in sizes:
        sync = median[("gym SyncVectorEnv", n)]
        for (name, size), value in ((k, v) for k, v in median.items() if isinstance(k, tuple)):
            if size == n:
                lines.append(f"| {n} | {name} | {value:,.0f} | {value / sync:.2f} |")

    lines += ["", f"Memory of the batched env (VSS), per robot at N=64: {memory_per_robot(64):.2f} MiB"]
    text = "\n".join(lines)
    print(text)
    if args.readme:
        write_section(args.readme, README_SECTION, text)
    if not args.no_ppo:
        ppo_table(args.ppo_envs, 4096 if args.quick else 16384, 1 if args.quick else 3)
    if args.check:
        moved = drifted(ratios(read_section(args.check, README_SECTION)), ratios(text), args.tolerance)
        print(f"\n{len(moved)} ratios moved by more than {args.tolerance:.0%} from {args.check}'s table"
              + "".join(f"\n  {line}" for line in moved))
        return 1 if moved else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
