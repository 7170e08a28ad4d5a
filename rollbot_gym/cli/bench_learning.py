"""Time to a trained agent: train from scratch until the evaluations reach a success rate, and time it.

    rollbot-gym bench-learning --algo ppo --env-id rollbot_gym/RollbotNominal-v1 --task line \\
        --seeds 1000 2000 3000 --budget 3000000 --readme README.md

Each seed is one run, one after the other, built as ``rollbot-gym train`` builds it (the same
hyperparameter file and ``--hyperparams`` overrides, ``make_envs``/``eval_envs``, ``VecNormalize``,
:class:`~rollbot_gym.training.callbacks.MetricsEvalCallback` on the fixed evaluation episodes seeded
``seed + 10000``), without checkpoints or TensorBoard. Every ``--eval-freq`` steps it evaluates;
:class:`~rollbot_gym.training.callbacks.StopOnSuccess` ends the run at the first evaluation whose success
reaches ``--threshold``, or the run ends at ``--budget`` steps. Per run it measures:

- the wall time and steps to that evaluation (evaluations included; their share is its own column);
- steps per second, and CPU use: user + system seconds of this process (and of ``SubprocVecEnv``
  workers) over the wall seconds, i.e. the cores kept busy;
- the env alone: random actions through the same vector env (a fresh copy, normalised alike) for
  ``--env-seconds`` before the run, the most steps per second any learner could reach on it.

``--algo sbx-ppo``, ``sbx-sac`` or ``sbx-crossq`` trains SBX's jit-compiled learner (JAX; the ``sbx``
extra, :mod:`rollbot_gym.training.sbx_algos`) on the same envs and files instead of SB3's.

It is a timing: run it alone on the machine, never in the test suite. ``--out`` (default
``outputs/bench_learning/<algo>_<robot>_<task>``) receives ``results.csv`` and ``results.json``
(every number, the hyperparameters, the command) and a folder ``seed<seed>/`` per run holding its
curve (``eval/metrics.csv``, copied to ``<algo>_<robot>_<task>_curve.csv``) and the agent as it was
at the stop, with its sidecar (saved after the timing), for ``rollbot-gym benchmark``. A seed's
folder is emptied before its run. ``--readme FILE`` rewrites FILE's section ``--section`` (default
``learning-<algo>-<robot>-<task>``) with the table and a "Made by" line that holds this command.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import shlex
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv

import rollbot_gym
from rollbot_gym.training.callbacks import MetricsEvalCallback, StopOnSuccess
from rollbot_gym.cli import train
from rollbot_gym.cli.benchmark import parse_seeds, seed_text
from rollbot_gym.cli.common import hyperparameter_file
from rollbot_gym.training.policies import apply_wrappers, env_wrappers, parse_env_kwargs
from rollbot_gym.tools.readme import read_section, write_section
from rollbot_gym.training.sbx_algos import SBX_ALGOS, hyperparameter_stem
from rollbot_gym.sim.tasks import TASKS

WARM_UP_STEPS = 10
RESULT_COLUMNS = ("seed", "reached", "steps", "wall_s", "eval_s", "steps_per_s", "cpu_s", "cpu_cores",
                  "env_steps_per_s", "success", "tracking_rms", "evaluations")


@dataclass
class Recipe:
    """What every seed's run shares: the file's section (with overrides) and the env's arguments."""

    conf: Path
    section: dict[str, Any]
    hyper: train.Hyperparameters
    n_envs: int
    env_kwargs: dict[str, Any]
    name: str  # <algo>_<robot>_<task>


class TimedEvaluation(MetricsEvalCallback):
    """:class:`MetricsEvalCallback` that adds up the wall time of its evaluations."""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.seconds = 0.0
        self.count = 0

    def _on_step(self) -> bool:
        if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
            return super()._on_step()
        start = time.perf_counter()
        keep_going = super()._on_step()
        self.seconds += time.perf_counter() - start
        self.count += 1
        return keep_going


def recipe(args: argparse.Namespace) -> Recipe:
    """The hyperparameters and env arguments, read as ``rollbot-gym train`` reads them."""
    conf = Path(args.conf) if args.conf else hyperparameter_file(hyperparameter_stem(args.algo))
    section = {**train.read_section(conf, args.env_id), **parse_env_kwargs(args.hyperparams)}
    hyper = train.learner_hyperparameters(args.algo, train.parse_section(section))
    env_kwargs = train.env_arguments(args, hyper)
    name = train.run_name(args.algo, args.env_id, env_kwargs["task"], residual=bool(hyper.env_wrapper))
    return Recipe(conf, section, hyper, args.n_envs or hyper.n_envs, env_kwargs, name)


def training_env(args: argparse.Namespace, rec: Recipe, seed: int) -> VecEnv:
    """The vector env ``rollbot-gym train`` trains on: its wrappers under ``VecNormalize``."""
    hyper = rec.hyper
    venv = train.make_envs(args.env_id, rec.n_envs, seed, rec.env_kwargs, args.vec_env, None, hyper.env_wrapper,
                           args.nthread)
    if hyper.vec_env_wrapper:
        venv = apply_wrappers(venv, env_wrappers(hyper.vec_env_wrapper))
    return train.normalized(venv, hyper.normalize, None)


def env_only_rate(venv: VecEnv, seconds: float, seed: int) -> float:
    """Steps per second (all envs together) of ``venv`` under uniformly random actions."""
    rng = np.random.default_rng(seed)
    space = venv.action_space
    actions = rng.uniform(space.low, space.high, (64, venv.num_envs, *space.shape)).astype(space.dtype)
    venv.reset()
    for action in actions[:WARM_UP_STEPS]:  # the first steps load the compiled kernels
        venv.step(action)
    calls, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or calls == 0:
        venv.step(actions[calls % len(actions)])
        calls += 1
    return calls * venv.num_envs / elapsed


def run_seed(args: argparse.Namespace, rec: Recipe, seed: int, folder: Path) -> dict[str, Any]:
    """One run from scratch until the threshold or the budget; its row of the results."""
    if folder.exists():
        shutil.rmtree(folder)  # metrics.csv appends: a previous run's rows must not stay
    folder.mkdir(parents=True)
    probe = training_env(args, rec, seed)
    try:
        env_rate = env_only_rate(probe, args.env_seconds, seed)
    finally:
        probe.close()

    venv = training_env(args, rec, seed)
    eval_env = train.eval_envs(args.env_id, seed, rec.env_kwargs, rec.hyper.normalize is not None,
                               rec.hyper.env_wrapper, args.vec_env, rec.hyper.vec_env_wrapper, args.eval_envs)
    try:
        model = train.algorithm(args.algo)(env=venv, seed=seed, device="cpu", verbose=args.verbose,
                                           **rec.hyper.algo_kwargs)
        stop = StopOnSuccess(args.threshold, verbose=args.verbose)
        evaluation = TimedEvaluation(eval_env, seed + train.EVAL_SEED_OFFSET, n_eval_episodes=args.eval_episodes,
                                     eval_freq=max(args.eval_freq // rec.n_envs, 1), log_path=str(folder / "eval"),
                                     deterministic=True, callback_after_eval=stop, verbose=args.verbose)
        wall, cpu = time.perf_counter(), train.own_cpu_seconds()
        model.learn(args.budget, callback=evaluation, progress_bar=False)
        wall = time.perf_counter() - wall
        cpu = train.own_cpu_seconds() - cpu + train.worker_cpu_seconds(venv)
        sidecar = {
            "algo": args.algo, "env_id": train.bare_env_id(args.env_id), "env_kwargs": rec.env_kwargs,
            "vecnormalize": None, "wrapper": train.sidecar_wrapper(rec.hyper.env_wrapper),
            "from_scratch": not rec.hyper.env_wrapper, "timesteps": int(model.num_timesteps), "seed": seed,
            "wall_time_s": round(wall, 1), "n_envs": rec.n_envs, "vec_env": args.vec_env, "eval_envs": args.eval_envs,
            "hyperparameters": rec.section, "versions": train.versions(args.algo),
        }
        train.save_final(model, folder, rec.name, None, sidecar)  # after the timing: not part of it
    finally:
        venv.close()
        eval_env.close()
    last = evaluation.last_metrics or {}
    steps = stop.reached_at if stop.reached_at is not None else int(model.num_timesteps)
    return {
        "seed": seed, "reached": stop.reached_at is not None, "steps": steps, "wall_s": round(wall, 2),
        "eval_s": round(evaluation.seconds, 2), "steps_per_s": round(steps / wall, 1), "cpu_s": round(cpu, 2),
        "cpu_cores": round(cpu / wall, 2), "env_steps_per_s": round(env_rate, 1),
        "success": last.get("success", float("nan")), "tracking_rms": last.get("tracking_rms", float("nan")),
        "evaluations": evaluation.count,
    }


# -- the table ---------------------------------------------------------------------------------------
def _steps(n: float) -> str:
    return f"{n / 1e6:.2f} M" if n >= 1e6 else f"{n / 1e3:.3g} k"


def _length(metres: float) -> str:
    if not np.isfinite(metres):
        return "—"
    return f"{metres * 1e3:.1f} mm" if metres < 1.0 else f"{metres:.2f} m"


def _evaluation_seeds(info: dict[str, Any]) -> str:
    if info.get("eval_envs", 1) == 1:
        return f"one after the other, the first seeded seed + {train.EVAL_SEED_OFFSET}"
    return (f"{info['eval_envs']} side by side, env i seeded seed + {train.EVAL_SEED_OFFSET} + i: "
            f"`--eval-envs {info['eval_envs']}`")


def _score(row: dict[str, Any]) -> str:
    success = row["success"]
    return "—" if not np.isfinite(success) else f"{success:.0%} / {_length(row['tracking_rms'])}"


def table(rows: list[dict[str, Any]], info: dict[str, Any]) -> str:
    """The Markdown of one invocation: the "Made by" line, one row per seed, and how many reached."""
    threshold = f"{info['threshold']:.0%}"
    overrides = f" with `{' '.join(info['hyperparams'])}`" if info["hyperparams"] else ""
    lines = [
        f"Made by `{info['command']}` on {info['date']}, {info['cpus']} CPUs (load average "
        f"{info['load_average']:.2f} at the start): {info['algo']} on `{info['env_id']}`, task "
        f"{info['env_kwargs']['task']}, `{info['conf']}`{overrides}; {info['n_envs']} envs "
        f"(`--vec-env {info['vec_env']} --nthread {info['nthread']} --torch-threads {info['torch_threads']}`). It evaluates every {_steps(info['eval_freq'])} steps on {info['eval_episodes']} fixed "
        f"episodes ({_evaluation_seeds(info)}) and stops at the first with success >= {threshold}, "
        f"or at {_steps(info['budget'])} steps. Wall time includes the evaluations (their share: "
        "\"evaluating\"); CPU is user + system time over wall time (cores kept busy); env alone is random "
        f"actions through the same vector env for {info['env_seconds']:g} s, the learner's ceiling.",
        "",
        f"| seed | {threshold} reached | steps | wall time | evaluating | steps/s | CPU (cores) | "
        "env alone (steps/s) | success / RMS at the stop |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['seed']} | {'yes' if row['reached'] else 'no'} | {_steps(row['steps'])} | "
            f"{row['wall_s'] / 60:.1f} min | {row['eval_s'] / 60:.1f} min | {row['steps_per_s']:,.0f} | "
            f"{row['cpu_cores']:.2f} | {row['env_steps_per_s']:,.0f} | {_score(row)} |")
    reached = [row["wall_s"] for row in rows if row["reached"]]
    median = f"; median wall time of those: {np.median(reached) / 60:.1f} min" if reached else ""
    lines += ["", f"{len(reached)} of {len(rows)} seeds reached {threshold} success{median}."]
    return "\n".join(lines)


def write_results(out: Path, rows: list[dict[str, Any]], info: dict[str, Any]) -> None:
    """``results.csv`` (one row per seed) and ``results.json`` (the rows and what produced them)."""
    with open(out / "results.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=RESULT_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    (out / "results.json").write_text(json.dumps({**info, "runs": rows}, indent=2, default=str) + "\n")


# -- arguments ---------------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym bench-learning", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=[*sorted(train.ALGOS), *SBX_ALGOS], default="ppo",
                   help="SB3's PPO or SAC, or SBX's (JAX; the 'sbx' extra) PPO, SAC or CrossQ; sbx-ppo reads "
                        "ppo.yml, sbx-sac sac.yml, sbx-crossq crossq.yml (default %(default)s)")
    p.add_argument("--env-id", "--env", default="rollbot_gym/RollbotNominal-v1",
                   help=f"a registered id, e.g. {', '.join(rollbot_gym.ENV_IDS)} (default %(default)s)")
    p.add_argument("--task", choices=TASKS, help="the env's task (default: the file's env_kwargs, else line)")
    p.add_argument("--seeds", nargs="+", default=["0"], help="training seeds, one run each, in turn: integers and "
                   "ranges such as 1000 2000 3000 or 0..2 (default 0)")
    p.add_argument("--threshold", type=float, default=0.9, help="success rate that ends a run (default %(default)s)")
    p.add_argument("--budget", type=int, help="most env steps of a run (default: the file's n_timesteps)")
    p.add_argument("--eval-freq", type=int, default=50_000, help="env steps between evaluations (default %(default)s)")
    p.add_argument("--eval-episodes", type=int, default=10, help="fixed evaluation episodes (default %(default)s)")
    p.add_argument("--eval-envs", type=int, default=1,
                   help="envs that play the evaluation episodes side by side, as for rollbot-gym train (default "
                        "%(default)s; env i is seeded seed + 10000 + i)")
    p.add_argument("--env-seconds", type=float, default=5.0,
                   help="seconds of random actions through the vector env alone, per run (default %(default)s)")
    p.add_argument("--conf", "--conf-file", help="hyperparameter file (default baselines/<algo>.yml here, else the "
                   "package's copy)")
    p.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override the file's entries, as for rollbot-gym train, e.g. n_epochs=5 batch_size=512")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="environment arguments")
    p.add_argument("--n-envs", type=int, help="parallel envs (default: the file's n_envs)")
    p.add_argument("--vec-env", choices=("dummy", "subproc", "batched"), default="batched",
                   help="as for rollbot-gym train (default %(default)s)")
    p.add_argument("--nthread", type=int, default=1, help="MuJoCo threads of --vec-env batched (default "
                   "%(default)s; 0 takes every core)")
    p.add_argument("--torch-threads", type=int, default=1, help="torch threads (default %(default)s)")
    p.add_argument("--out", type=Path, help="results folder (default outputs/bench_learning/<algo>_<robot>_<task>)")
    p.add_argument("--readme", type=Path, help="Markdown file whose section --section to rewrite with the table")
    p.add_argument("--section", help="the README section's name (default learning-<algo>-<robot>-<task>)")
    p.add_argument("--verbose", type=int, default=0)
    return p


def default_section(name: str) -> str:
    """``ppo_nominal_line`` -> ``learning-ppo-nominal-line``: the README section of a recipe."""
    return f"learning-{name.replace('_', '-')}"


def check(p: argparse.ArgumentParser, args: argparse.Namespace, budget: int, section: str | None) -> None:
    """Refuse, before any training, what would waste a run or could not be written."""
    if not 0.0 <= args.threshold <= 1.0:
        p.error(f"--threshold {args.threshold}: a success rate is between 0 and 1")
    if budget <= 0:
        p.error(f"--budget {budget}: must be a positive number of steps")
    if args.eval_freq <= 0 or args.eval_freq > budget:
        p.error(f"--eval-freq {args.eval_freq}: must be positive and at most the budget ({budget} steps), or no "
                "evaluation would run")
    if args.eval_episodes < 1:
        p.error(f"--eval-episodes {args.eval_episodes}: at least one episode")
    train.check_eval_envs(p, args)
    if args.env_seconds <= 0:
        p.error(f"--env-seconds {args.env_seconds}: must be positive")
    if args.section and not args.readme:
        p.error("--section names a section of the --readme file: give --readme too")
    if args.readme:
        try:
            read_section(args.readme, section)
        except (OSError, ValueError) as exc:
            p.error(f"--readme {args.readme}: {exc}")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = parser()
    args = p.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        p.error(f"--seeds {' '.join(args.seeds)}: {exc}")
    try:
        train.algorithm(args.algo)
        rec = recipe(args)
    except (ImportError, FileNotFoundError, KeyError) as exc:
        p.error(str(exc.args[0] if isinstance(exc, KeyError) else exc))
    budget = args.budget if args.budget is not None else rec.hyper.n_timesteps
    args.budget = budget
    section = args.section or default_section(rec.name)
    check(p, args, budget, section)
    out = args.out or Path("outputs/bench_learning") / rec.name
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(args.torch_threads)

    info = {
        "command": f"rollbot-gym bench-learning {shlex.join(argv)}".strip(), "algo": args.algo.upper(),
        "env_id": train.bare_env_id(args.env_id), "env_kwargs": rec.env_kwargs, "conf": str(rec.conf),
        "hyperparams": args.hyperparams, "hyperparameters": rec.section, "n_envs": rec.n_envs,
        "vec_env": args.vec_env, "nthread": args.nthread, "torch_threads": args.torch_threads,
        "eval_freq": args.eval_freq, "eval_episodes": args.eval_episodes, "eval_envs": args.eval_envs,
        "threshold": args.threshold,
        "budget": budget, "env_seconds": args.env_seconds, "seeds": seed_text(seeds),
        "date": datetime.date.today().isoformat(), "cpus": os.cpu_count(), "load_average": os.getloadavg()[0],
        "versions": train.versions(args.algo),
    }
    rows = []
    for seed in seeds:
        row = run_seed(args, rec, seed, out / f"seed{seed}")
        rows.append(row)
        print(f"seed {seed}: {'reached' if row['reached'] else 'did not reach'} {args.threshold:.0%} after "
              f"{row['steps']} steps, {row['wall_s']:.1f} s ({row['steps_per_s']:.0f} steps/s, "
              f"{row['cpu_cores']:.2f} cores; env alone {row['env_steps_per_s']:.0f} steps/s)", flush=True)
        write_results(out, rows, info)  # after each seed: a long invocation keeps what it has
    text = table(rows, info)
    print(f"\n{text}")
    if args.readme:
        write_section(args.readme, section, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
