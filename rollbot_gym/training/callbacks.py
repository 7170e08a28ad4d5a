"""Stable-Baselines3 evaluation with the benchmark's physical metrics: learning curves in m and J/m.

:class:`MetricsEvalCallback` is SB3's ``EvalCallback`` (best model, ``evaluations.npz``, the
``eval/`` TensorBoard scalars) that also logs, per evaluation, the means over its episodes of
:func:`rollbot_gym.agents.episodes.episode_metrics`: success, return, RMS tracking error and energy per
metre. It re-seeds the evaluation env before every evaluation, so each one runs the same episodes
and the curve shows the policy changing, not the draw. The curve goes to ``<log_path>/metrics.csv``
(:func:`read_curve` reads it back), and the latest row is ``last_metrics`` (its episodes'
metrics ``last_episodes``), in time for SB3's ``callback_after_eval``, where a stop rule judges
it (``rollbot-gym bench-learning``): :class:`StopOnSuccess` ends training at the first evaluation
whose success reaches a threshold, :class:`StopOnTargets` at the first whose episodes meet the optimum
targets (:class:`OptimumTargets`). The evaluation env must wrap each robot in
:class:`rollbot_gym.agents.episodes.EpisodeMetrics` (:func:`rollbot_gym.training.envs.eval_envs` does).

:class:`SaveBest` (EvalCallback's on-new-best hook) and :class:`RunCheckpoint` (SB3's
``CheckpointCallback``) save the model and its ``VecNormalize`` statistics atomically
(:mod:`rollbot_gym.training.atomic`); each checkpoint gets a sidecar too, the run's ledger at that
step (steps, wall time so far, seed, hyperparameters), which a resume from it reads.

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

from rollbot_gym.agents.saved import vecnormalize_path
from rollbot_gym.agents.sidecar import SIDECAR_KEYS, sidecar_path
from rollbot_gym.training import atomic

CURVE_METRICS = ("return", "success", "tracking_rms", "tracking_max", "energy_per_m", "final_error")


class MetricsEvalCallback(EvalCallback):
    """``EvalCallback`` plus the episodes' physical metrics; ``eval_seed`` seeds every evaluation."""

    def __init__(self, eval_env, eval_seed: int, **kwargs: Any):
        super().__init__(eval_env, **kwargs)
        self.eval_seed = eval_seed
        self._episodes: list[dict[str, float]] = []
        self.last_metrics: dict[str, float] | None = None  # the latest evaluation's row of the curve
        self.last_episodes: list[dict[str, float]] = []  # its episodes' metrics (episode_metrics)

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self._episodes = []
            self.last_metrics = None
            self.eval_env.seed(self.eval_seed)
        keep_going = super()._on_step()
        if evaluating and self._episodes and self.last_metrics is None:
            self._record()  # no callback_after_eval ran, which would have recorded it
        return keep_going

    def _on_event(self) -> bool:
        # EvalCallback runs callback_after_eval here, inside its _on_step: record first, so that
        # the callback judges this evaluation.
        if self._episodes and self.last_metrics is None:
            self._record()
        return super()._on_event()

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        if locals_["done"] and "episode_metrics" in locals_["info"]:
            self._episodes.append(locals_["info"]["episode_metrics"])

    def _record(self) -> None:
        self.last_episodes = list(self._episodes)
        row: dict[str, float] = {"timesteps": self.num_timesteps, "episodes": len(self._episodes)}
        for name in CURVE_METRICS:
            values = np.array([episode[name] for episode in self._episodes], dtype=float)
            row[name] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
            self.logger.record(f"eval/{name}", row[name])
        self.last_metrics = row
        if self.log_path is None:
            return
        path = Path(self.log_path).parent / "metrics.csv"
        new = not path.exists()
        with open(path, "a", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=list(row))
            if new:
                writer.writeheader()
            writer.writerow(row)


class StopOnSuccess(BaseCallback):
    """``callback_after_eval`` of a :class:`MetricsEvalCallback`: ends training at the first
    evaluation whose mean success reaches ``threshold`` (SB3's ``StopTrainingOnRewardThreshold``,
    on the task's own test instead of the return). ``reached_at`` is then its step count."""

    def __init__(self, threshold: float, verbose: int = 0):
        super().__init__(verbose)
        if not 0.0 <= threshold <= 1.0:
            raise ValueError(f"threshold {threshold}: a success rate is between 0 and 1")
        self.threshold = threshold
        self.reached_at: int | None = None

    def _on_step(self) -> bool:
        metrics = _judged_evaluation(self, "StopOnSuccess").last_metrics
        if metrics is None or not metrics["success"] >= self.threshold - 1e-9:  # 9 of 10 is 0.9, not less
            return True
        self.reached_at = self.num_timesteps
        if self.verbose:
            print(f"success {metrics['success']:.0%} >= {self.threshold:.0%} at {self.num_timesteps} steps: stopping")
        return False


def _judged_evaluation(callback: BaseCallback, name: str) -> MetricsEvalCallback:
    if not isinstance(callback.parent, MetricsEvalCallback):
        raise TypeError(
            f"{name} judges a MetricsEvalCallback's evaluations: pass it as that callback's callback_after_eval"
        )
    return callback.parent


@dataclass(frozen=True)
class OptimumTargets:
    """The optimum targets of a line agent (the optimum page's, stricter than the benchmark's line
    targets, ``rollbot_gym.studies.benchmark.LINE_TARGETS``), judged on one evaluation's episodes: every one a
    success (``success``: the least mean success), the mean of their RMS tracking errors at most
    ``max_rms`` (m), no episode's largest error above ``max_path`` of its path's length, and their
    mean energy per metre at most ``energy_ratio`` x a reference policy's on the same episodes."""

    success: float = 1.0
    max_rms: float = 0.003
    max_path: float = 0.01
    energy_ratio: float = 1.25

    def __post_init__(self) -> None:
        if not 0.0 <= self.success <= 1.0:
            raise ValueError(f"success {self.success}: a success rate is between 0 and 1")
        for name in ("max_rms", "max_path", "energy_ratio"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} {getattr(self, name)}: must be positive")

    def judge(self, episodes: Sequence[dict[str, float]], reference_energy_per_m: float) -> dict[str, Any]:
        """The episodes' figures against the targets: each figure, and ``met`` per target."""

        def values(key: str) -> np.ndarray:
            return np.array([episode.get(key, np.nan) for episode in episodes], dtype=float)

        success = float(np.mean(values("success"))) if episodes else float("nan")
        rms, path, energy = values("tracking_rms"), values("tracking_max_path"), values("energy_per_m")
        # A missing number (a diverged episode, a path too short) meets nothing.
        figures = {
            "success": success,
            "tracking_rms": float(np.mean(rms)) if rms.size and np.isfinite(rms).all() else float("nan"),
            "tracking_max_path": float(np.max(path)) if path.size and np.isfinite(path).all() else float("nan"),
            "energy_per_m": float(np.mean(energy)) if energy.size and np.isfinite(energy).all() else float("nan"),
            "reference_energy_per_m": float(reference_energy_per_m),
        }
        met = {
            "success": figures["success"] >= self.success - 1e-9,
            "tracking_rms": figures["tracking_rms"] <= self.max_rms,
            "tracking_max_path": figures["tracking_max_path"] <= self.max_path,
            "energy_per_m": figures["energy_per_m"] <= self.energy_ratio * figures["reference_energy_per_m"],
        }
        return {**figures, "met": met}

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


class StopOnTargets(BaseCallback):
    """``callback_after_eval`` of a :class:`MetricsEvalCallback`: ends training at the first
    evaluation whose episodes meet every one of ``targets`` (:class:`OptimumTargets`), the energy
    against ``reference_energy_per_m``, a reference policy's mean energy per metre on the same
    evaluation episodes. ``reached_at`` is then its step count; ``last`` the latest judgement."""

    def __init__(self, targets: OptimumTargets, reference_energy_per_m: float, verbose: int = 0):
        super().__init__(verbose)
        if not np.isfinite(reference_energy_per_m) or reference_energy_per_m <= 0:
            raise ValueError(f"reference energy per metre {reference_energy_per_m}: must be a positive number")
        self.targets = targets
        self.reference_energy_per_m = reference_energy_per_m
        self.reached_at: int | None = None
        self.last: dict[str, Any] | None = None

    def _on_step(self) -> bool:
        episodes = _judged_evaluation(self, "StopOnTargets").last_episodes
        if not episodes:
            return True
        self.last = self.targets.judge(episodes, self.reference_energy_per_m)
        if not all(self.last["met"].values()):
            return True
        self.reached_at = self.num_timesteps
        if self.verbose:
            print(f"every target met at {self.num_timesteps} steps: stopping")
        return False


class SaveBest(BaseCallback):
    """EvalCallback's on-new-best hook: the model as ``<folder>/best_model.zip`` and the training
    env's ``VecNormalize`` statistics beside it, each written atomically."""

    def __init__(self, folder: str | Path):
        super().__init__()
        self.path = Path(folder) / "best_model.zip"

    def _on_step(self) -> bool:
        atomic.save_model(self.model, self.path)
        normalizer = self.model.get_vec_normalize_env()
        if normalizer is not None:
            atomic.save_vecnormalize(normalizer, vecnormalize_path(self.path))
        return True


class RunCheckpoint(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (with its file names) writing atomically, model, statistics,
    then the checkpoint's sidecar: ``ledger()`` (the run's sidecar entries as of now: steps, wall
    time so far, seed, ...) with the statistics' name, and no curve. The sidecar comes last, so a
    checkpoint with one is whole; it makes the checkpoint an agent that
    :func:`rollbot_gym.agents.sb3.load_agent` loads and that a resume reads its time from."""

    def __init__(
        self,
        save_freq: int,
        save_path: str | Path,
        name_prefix: str,
        ledger: Callable[[], dict[str, Any]] | None = None,
        verbose: int = 0,
    ):
        super().__init__(save_freq, str(save_path), name_prefix=name_prefix, save_vecnormalize=True, verbose=verbose)
        self.ledger = ledger

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq != 0:
            return True
        model_path = atomic.save_model(self.model, self._checkpoint_path(extension="zip"))
        normalizer = self.model.get_vec_normalize_env()
        stats = None
        if normalizer is not None:
            stats = atomic.save_vecnormalize(normalizer, self._checkpoint_path("vecnormalize_", extension="pkl"))
        if self.ledger is not None:
            entries = {**self.ledger(), "vecnormalize": stats.name if stats else None, "curve": None}
            atomic.write_yaml(sidecar_path(model_path), {key: entries.get(key) for key in SIDECAR_KEYS} | entries)
        if self.verbose >= 2:
            print(f"Saving model checkpoint to {model_path}")
        return True


def read_curve(path: str | Path) -> dict[str, np.ndarray]:
    """A ``metrics.csv`` written by :class:`MetricsEvalCallback`, as one array per column."""
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows:
        raise ValueError(f"{path} holds no evaluations")
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}
