"""Time to a trained agent: train from scratch until the evaluations meet a stop rule, and time it.

Each seed is one run of an :class:`~rollbot_gym.training.experiment.Experiment`, one after the
other, built as :func:`rollbot_gym.training.train` builds it (the same hyperparameter section and
overrides, :func:`~rollbot_gym.training.envs.training_envs` and
:func:`~rollbot_gym.training.envs.eval_envs`, ``VecNormalize``,
:class:`~rollbot_gym.training.callbacks.MetricsEvalCallback` on the fixed evaluation episodes seeded
``seed + 10000``), without checkpoints or TensorBoard. Every ``eval_freq`` steps it evaluates, and
the :class:`StopRule` ends the run at the first evaluation that meets it, or the run ends at the
budget, the experiment's ``n_timesteps``:

- ``StopRule("success", threshold=0.9)``: the evaluation's success reaches the threshold
  (:class:`~rollbot_gym.training.callbacks.StopOnSuccess`);
- ``StopRule("optimum", ...)``: the evaluation's episodes meet the optimum targets
  (:class:`~rollbot_gym.training.callbacks.OptimumTargets`: success 100 %, RMS tracking <= 3 mm, the
  largest error <= 1 % of the path, energy per metre <= 1.25 x the reference policy's), the reference
  (:func:`default_reference`: the controller with the robot's own spring-base schedule) simulated
  once per seed on the same evaluation episodes before its run
  (:class:`~rollbot_gym.training.callbacks.StopOnTargets`).

Per run it measures the wall time and steps to that evaluation (evaluations included; their share is
its own column), steps per second, CPU use (user + system seconds of this process and of
``SubprocVecEnv`` workers over the wall seconds: the cores kept busy), and the env alone: random
actions through the same vector env (a fresh copy, normalised alike) for ``env_seconds`` before the
run, the most steps per second any learner could reach on it.

:func:`bench_learning` returns a :class:`LearningBenchmark` (rows, what produced them, the Markdown
table) and writes ``results.csv``, ``results.json`` and a folder ``seed<seed>/`` per run to ``out``
(emptied before its run) holding its curve and the agent as it was at the stop, with its sidecar
(saved after the timing), for ``rollbot-gym benchmark``. It is a timing: run it alone on the machine.
"""

from __future__ import annotations

import csv
import datetime
import json
import os
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from rollbot_gym.agents.episodes import episode_metrics, evaluation_episodes
from rollbot_gym.agents.spec import load_policy
from rollbot_gym.seeds import EVAL_SEED_OFFSET
from rollbot_gym.tools.tables import made_by, markdown_table, seed_text, steps_text
from rollbot_gym.training import set_torch_threads
from rollbot_gym.training.callbacks import MetricsEvalCallback, OptimumTargets, StopOnSuccess, StopOnTargets
from rollbot_gym.training.envs import importable_env_id, recipe_eval_envs, training_envs
from rollbot_gym.training.experiment import Experiment, Recipe
from rollbot_gym.training.hyperparams import algorithm, bare_env_id
from rollbot_gym.training.run import own_cpu_seconds, save_final, versions, worker_cpu_seconds

WARM_UP_STEPS = 10
RESULT_COLUMNS = (
    "seed",
    "reached",
    "steps",
    "wall_s",
    "eval_s",
    "steps_per_s",
    "cpu_s",
    "cpu_cores",
    "env_steps_per_s",
    "success",
    "tracking_rms",
    "evaluations",
    "tracking_max_path",
    "energy_per_m",
    "reference_energy_per_m",
    "missed",
)
BENCH_FOLDER = Path("outputs/bench_learning")  # relative: the working directory's
STOP_RULES = ("success", "optimum")
TARGETS_SCORE = "success / RMS / largest error of the path / energy/m (reference) at the stop"
TARGET_NAMES = {"success": "success", "tracking_rms": "RMS", "tracking_max_path": "max error", "energy_per_m": "energy"}


@dataclass(frozen=True)
class StopRule:
    """When a seed's run stops before its budget: ``"success"`` (the evaluation's success reaches
    ``threshold``) or ``"optimum"`` (its episodes meet ``targets`` against ``reference``, a policy
    spec; None: :func:`default_reference` of the env)."""

    rule: str = "success"
    threshold: float = 0.9
    targets: OptimumTargets = field(default_factory=OptimumTargets)
    reference: str | None = None

    def __post_init__(self) -> None:
        if self.rule not in STOP_RULES:
            raise ValueError(f"stop rule {self.rule!r}: one of {', '.join(STOP_RULES)}")
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"--threshold {self.threshold}: a success rate is between 0 and 1")

    def record(self, reference: str | None) -> dict[str, Any]:
        """The rule and its thresholds, for the results."""
        if self.rule == "success":
            return {"rule": "success", "threshold": self.threshold}
        return {"rule": "optimum", **self.targets.as_dict(), "reference": reference}


@dataclass
class LearningBenchmark:
    """What :func:`bench_learning` measured: one row per seed, and what produced them."""

    rows: list[dict[str, Any]]
    info: dict[str, Any]
    out: Path

    @property
    def table(self) -> str:
        """The Markdown of the invocation (:func:`table`)."""
        return table(self.rows, self.info)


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


def default_section(name: str) -> str:
    """``ppo_nominal_line`` -> ``learning-ppo-nominal-line``: the results section of a recipe."""
    return f"learning-{name.replace('_', '-')}"


def default_reference(env: gym.Env) -> str:
    """The reference policy of the targets' energy on ``env``: the controller with its defaults, whose
    spring-base schedule is the one of the robot's drive where the springs can carry the loads
    (self-locking bases: ``support``, direct-drive ones: ``share``;
    :func:`~rollbot_gym.control.schedules.default_spring_bases`)."""
    return "controller"


def reference_spec(rec: Recipe, stop: StopRule) -> str | None:
    """The reference policy a rule compares energy against (None for the success rule); refuses, with
    ``PolicyUnavailable`` or ``ValueError``, a spec that cannot drive the env."""
    if stop.rule != "optimum":
        return None
    with gym.make(importable_env_id(rec.env_id), **rec.env_kwargs) as env:
        spec = stop.reference or default_reference(env)
        load_policy(spec, env)
    return spec


def reference_energy(rec: Recipe, spec: str, seed: int, episodes: int, envs: int) -> float:
    """The reference policy's mean energy per metre on a seed's evaluation episodes (those of
    :func:`rollbot_gym.agents.episodes.evaluation_episodes`, as the evaluation plays them)."""
    with gym.make(importable_env_id(rec.env_id), **rec.env_kwargs) as env:
        played = evaluation_episodes(env, load_policy(spec, env), seed + EVAL_SEED_OFFSET, episodes, envs=envs)
    return float(np.mean([episode_metrics(episode)["energy_per_m"] for episode in played]))


def env_only_rate(venv: VecEnv, seconds: float, seed: int) -> float:
    """Steps per second (all envs together) of ``venv`` under uniformly random actions."""
    rng = np.random.default_rng(seed)
    space = cast(gym.spaces.Box, venv.action_space)
    actions = rng.uniform(space.low, space.high, (64, venv.num_envs, *space.shape)).astype(space.dtype)
    venv.reset()
    for action in actions[:WARM_UP_STEPS]:  # the first steps load the compiled kernels
        venv.step(action)
    calls, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or calls == 0:
        venv.step(actions[calls % len(actions)])
        calls += 1
    return calls * venv.num_envs / elapsed


def _largest(episodes: list[dict[str, float]], key: str) -> float:
    values = np.array([episode.get(key, np.nan) for episode in episodes], dtype=float)
    return float(np.max(values)) if values.size and np.isfinite(values).all() else float("nan")


def run_seed(
    rec: Recipe, folder: Path, *, stop: StopRule, reference: str | None, env_seconds: float, verbose: int = 0
) -> dict[str, Any]:
    """One run of ``rec`` (its experiment's seed) from scratch until the stop rule or the budget; its
    row of the results."""
    experiment = rec.experiment
    seed, budget, eval_episodes, eval_envs = (
        experiment.seed,
        int(experiment.n_timesteps or rec.hyper.n_timesteps),
        experiment.eval_episodes,
        experiment.eval_envs,
    )
    if folder.exists():
        shutil.rmtree(folder)  # metrics.csv appends: a previous run's rows must not stay
    folder.mkdir(parents=True)
    probe = training_envs(rec, seed)
    try:
        env_rate = env_only_rate(probe, env_seconds, seed)
    finally:
        probe.close()
    energy = reference_energy(rec, reference, seed, eval_episodes, eval_envs) if reference else float("nan")

    hyper = rec.hyper
    venv = training_envs(rec, seed)
    eval_env = None
    try:
        eval_env = recipe_eval_envs(rec, seed)
        model = algorithm(rec.algo)(env=venv, seed=seed, device="cpu", verbose=verbose, **hyper.algo_kwargs)
        rule = (
            StopOnSuccess(stop.threshold, verbose=verbose)
            if stop.rule == "success"
            else StopOnTargets(stop.targets, energy, verbose=verbose)
        )
        evaluation = TimedEvaluation(
            eval_env,
            seed + EVAL_SEED_OFFSET,
            n_eval_episodes=eval_episodes,
            eval_freq=max(experiment.eval_freq // rec.n_envs, 1),
            log_path=str(folder / "eval"),
            deterministic=True,
            callback_after_eval=rule,
            verbose=verbose,
        )
        wall, cpu = time.perf_counter(), own_cpu_seconds()
        model.learn(budget, callback=evaluation, progress_bar=False)
        wall = time.perf_counter() - wall
        cpu = own_cpu_seconds() - cpu + worker_cpu_seconds(venv)
        sidecar = {
            **rec.sidecar_entries(),
            "timesteps": int(model.num_timesteps),
            "wall_time_s": round(wall, 1),
        }
        save_final(model, folder, rec.name, None, sidecar)  # after the timing: not part of it
    finally:
        venv.close()
        if eval_env is not None:
            eval_env.close()
    last = evaluation.last_metrics or {}
    judged = getattr(rule, "last", None)
    steps = rule.reached_at if rule.reached_at is not None else int(model.num_timesteps)
    missed = [TARGET_NAMES[key] for key, ok in judged["met"].items() if not ok] if judged else []
    return {
        "seed": seed,
        "reached": rule.reached_at is not None,
        "steps": steps,
        "wall_s": round(wall, 2),
        "eval_s": round(evaluation.seconds, 2),
        "steps_per_s": round(steps / wall, 1),
        "cpu_s": round(cpu, 2),
        "cpu_cores": round(cpu / wall, 2),
        "env_steps_per_s": round(env_rate, 1),
        "success": last.get("success", float("nan")),
        "tracking_rms": last.get("tracking_rms", float("nan")),
        "evaluations": evaluation.count,
        "tracking_max_path": _largest(evaluation.last_episodes, "tracking_max_path"),
        "energy_per_m": last.get("energy_per_m", float("nan")),
        "reference_energy_per_m": energy,
        "missed": ", ".join(missed) if stop.rule == "optimum" and rule.reached_at is None and judged else "",
    }


def bench_learning(
    experiment: Experiment,
    *,
    seeds: Sequence[int] = (0,),
    stop: StopRule | None = None,
    env_seconds: float = 5.0,
    command: str | None = None,
    verbose: int = 0,
    on_seed: Callable[[dict[str, Any]], None] | None = None,
) -> LearningBenchmark:
    """Train ``experiment`` from scratch on each of ``seeds`` until ``stop`` (default: 90 % success) or
    its budget (``n_timesteps``; default: the section's), timed; results also written to its ``out``
    (default ``outputs/bench_learning/<algo>_<robot>_<task>``) after each seed, which ``on_seed(row)``
    is told.

    The experiment's ``overrides`` (``KEY=VALUE`` strings are kept as written for the table);
    ``command``: the command line, for the table's "Made by". Raises ``ValueError`` (or
    ``PolicyUnavailable`` for a reference that cannot drive the env) before any training for
    settings it cannot run.
    """
    stop = stop or StopRule()
    algorithm(experiment.algo)  # the sbx extra's absence, before anything is built
    rec = experiment.resolve()
    budget = experiment.n_timesteps if experiment.n_timesteps is not None else rec.hyper.n_timesteps
    seeds = list(seeds)
    check(experiment, budget, env_seconds, seeds)
    reference = reference_spec(rec, stop)
    out = Path(experiment.out) if experiment.out else BENCH_FOLDER / rec.name
    out.mkdir(parents=True, exist_ok=True)
    set_torch_threads(experiment.torch_threads)
    overrides = experiment.overrides
    if isinstance(overrides, dict):
        shown = [f"{key}={value}" for key, value in overrides.items()]
    else:
        shown = list(overrides or [])  # as written
    info = {
        "command": command or "",
        "algo": experiment.algo.upper(),
        "env_id": bare_env_id(experiment.env_id),
        "env_kwargs": rec.env_kwargs,
        "conf": str(rec.conf) if rec.conf else None,
        "hyperparams": shown,
        "hyperparameters": rec.section,
        "n_envs": rec.n_envs,
        "vec_env": experiment.vec_env,
        "nthread": experiment.nthread,
        "torch_threads": experiment.torch_threads,
        "eval_freq": experiment.eval_freq,
        "eval_episodes": experiment.eval_episodes,
        "eval_envs": experiment.eval_envs,
        "threshold": stop.threshold if stop.rule == "success" else None,
        "stop": stop.record(reference),
        "budget": budget,
        "env_seconds": env_seconds,
        "seeds": seed_text(seeds),
        "date": datetime.date.today().isoformat(),
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg()[0],
        "versions": versions(experiment.algo),
    }
    rows = []
    for seed in seeds:
        run = replace(rec, experiment=replace(experiment, seed=seed, n_timesteps=budget))
        row = run_seed(
            run, out / f"seed{seed}", stop=stop, reference=reference, env_seconds=env_seconds, verbose=verbose
        )
        rows.append(row)
        write_results(out, rows, info)  # after each seed: a long invocation keeps what it has
        if on_seed is not None:
            on_seed(row)
    return LearningBenchmark(rows, info, out)


def check(experiment: Experiment, budget: int, env_seconds: float, seeds: Sequence[int]) -> None:
    """Refuse, with a ``ValueError`` naming the option, what would waste a run."""
    eval_freq, eval_episodes, eval_envs = experiment.eval_freq, experiment.eval_episodes, experiment.eval_envs
    if not seeds:
        raise ValueError("--seeds: no seeds")
    if budget <= 0:
        raise ValueError(f"--budget {budget}: must be a positive number of steps")
    if eval_freq <= 0 or eval_freq > budget:
        raise ValueError(
            f"--eval-freq {eval_freq}: must be positive and at most the budget ({budget} steps), or no "
            "evaluation would run"
        )
    if eval_episodes < 1:
        raise ValueError(f"--eval-episodes {eval_episodes}: at least one episode")
    if not 1 <= eval_envs <= eval_episodes:
        raise ValueError(f"--eval-envs {eval_envs}: between 1 and --eval-episodes ({eval_episodes})")
    if env_seconds <= 0:
        raise ValueError(f"--env-seconds {env_seconds}: must be positive")


# -- the table ---------------------------------------------------------------------------------------
def _length(metres: float) -> str:
    if not np.isfinite(metres):
        return "—"
    return f"{metres * 1e3:.1f} mm" if metres < 1.0 else f"{metres:.2f} m"


def _evaluation_seeds(info: dict[str, Any]) -> str:
    if info.get("eval_envs", 1) == 1:
        return f"one after the other, the first seeded seed + {EVAL_SEED_OFFSET}"
    return (
        f"{info['eval_envs']} side by side, env i seeded seed + {EVAL_SEED_OFFSET} + i: "
        f"`--eval-envs {info['eval_envs']}`"
    )


def _score(row: dict[str, Any]) -> str:
    success = row["success"]
    return "—" if not np.isfinite(success) else f"{success:.0%} / {_length(row['tracking_rms'])}"


def _targets_score(row: dict[str, Any]) -> str:
    if not np.isfinite(row["success"]):
        return "—"
    path = row.get("tracking_max_path", float("nan"))
    path = f"{path:.2%}" if np.isfinite(path) else "—"
    return (
        f"{row['success']:.0%} / {_length(row['tracking_rms'])} / {path} / "
        f"{row.get('energy_per_m', float('nan')):.2f} J/m ({row.get('reference_energy_per_m', float('nan')):.2f})"
    )


def _rule_text(info: dict[str, Any]) -> tuple[str, str, str]:
    """What the table says of the stop rule: the "stops at" clause, the column, the final count."""
    stop = info.get("stop") or {"rule": "success", "threshold": info["threshold"]}
    if stop["rule"] == "success":
        threshold = f"{stop['threshold']:.0%}"
        return f"the first with success >= {threshold}", f"{threshold} reached", f"reached {threshold} success"
    clause = (
        f"the first whose episodes meet the optimum targets (success {stop['success']:.0%}, RMS <= "
        f"{stop['max_rms'] * 1e3:g} mm, largest error <= {stop['max_path']:.0%} of the path, energy/m <= "
        f"{stop['energy_ratio']:g} x `{stop['reference']}`'s on the same episodes)"
    )
    return clause, "optimum targets reached", "reached the optimum targets"


def table(rows: list[dict[str, Any]], info: dict[str, Any]) -> str:
    """The Markdown of one invocation: the "Made by" line, one row per seed, and how many reached."""
    clause, column, count = _rule_text(info)
    targets = (info.get("stop") or {}).get("rule") == "optimum"
    overrides = f" with `{' '.join(info['hyperparams'])}`" if info["hyperparams"] else ""
    lines = [
        made_by(
            info["command"],
            f" on {info['date']}, {info['cpus']} CPUs (load average "
            f"{info['load_average']:.2f} at the start): {info['algo']} on `{info['env_id']}`, task "
            f"{info['env_kwargs']['task']}, `{info['conf']}`{overrides}; {info['n_envs']} envs "
            f"(`--vec-env {info['vec_env']} --nthread {info['nthread']} --torch-threads {info['torch_threads']}`). "
            f"It evaluates every {_steps(info['eval_freq'])} steps on {info['eval_episodes']} fixed "
            f"episodes ({_evaluation_seeds(info)}) and stops at {clause}, "
            f"or at {_steps(info['budget'])} steps. Wall time includes the evaluations (their share: "
            '"evaluating"); CPU is user + system time over wall time (cores kept busy); env alone is random '
            f"actions through the same vector env for {info['env_seconds']:g} s, the learner's ceiling.",
        ),
        "",
    ]
    headers = [
        "seed",
        column,
        "steps",
        "wall time",
        "evaluating",
        "steps/s",
        "CPU (cores)",
        "env alone (steps/s)",
        TARGETS_SCORE if targets else "success / RMS at the stop",
    ]
    cells = [
        [
            str(row["seed"]),
            "yes" if row["reached"] else (f"no ({row['missed']})" if row.get("missed") else "no"),
            _steps(row["steps"]),
            f"{row['wall_s'] / 60:.1f} min",
            f"{row['eval_s'] / 60:.1f} min",
            f"{row['steps_per_s']:,.0f}",
            f"{row['cpu_cores']:.2f}",
            f"{row['env_steps_per_s']:,.0f}",
            _targets_score(row) if targets else _score(row),
        ]
        for row in rows
    ]
    lines.append(markdown_table(headers, cells))
    reached = [row["wall_s"] for row in rows if row["reached"]]
    median = f"; median wall time of those: {np.median(reached) / 60:.1f} min" if reached else ""
    lines += ["", f"{len(reached)} of {len(rows)} seeds {count}{median}."]
    return "\n".join(lines)


def _steps(n: float) -> str:
    """Steps as the table has always written them: ``1.54 k`` (:func:`~rollbot_gym.tools.tables.steps_text`),
    ``3.00 M`` (two decimals, so that the seeds' column lines up)."""
    return f"{n / 1e6:.2f} M" if n >= 1e6 else steps_text(n)


def write_results(out: Path, rows: list[dict[str, Any]], info: dict[str, Any]) -> None:
    """``results.csv`` (one row per seed) and ``results.json`` (the rows and what produced them)."""
    with open(out / "results.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=RESULT_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    (out / "results.json").write_text(json.dumps({**info, "runs": rows}, indent=2, default=str) + "\n")
