"""Stable-Baselines3 evaluation with the benchmark's physical metrics: learning curves in m and J/m.

:class:`MetricsEvalCallback` is SB3's ``EvalCallback`` (best model, ``evaluations.npz``, the
``eval/`` TensorBoard scalars) that also logs, per evaluation, the means over its episodes of
:func:`rollbot_gym.training.metrics.episode_metrics`: success, return, RMS tracking error and energy per
metre. It re-seeds the evaluation env before every evaluation, so each one runs the same episodes
and the curve shows the policy changing, not the draw. The curve goes to ``<log_path>/metrics.csv``
(:func:`read_curve` reads it back), and the latest row is ``last_metrics``, in time for SB3's
``callback_after_eval``: :class:`StopOnSuccess` there ends training at the first evaluation whose
success reaches a threshold (``rollbot-gym bench-learning``). The evaluation env must wrap each
robot in :class:`rollbot_gym.training.metrics.EpisodeMetrics` (``train.py`` does).

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

CURVE_METRICS = ("return", "success", "tracking_rms", "tracking_max", "energy_per_m", "final_error")


class MetricsEvalCallback(EvalCallback):
    """``EvalCallback`` plus the episodes' physical metrics; ``eval_seed`` seeds every evaluation."""

    def __init__(self, eval_env, eval_seed: int, **kwargs: Any):
        super().__init__(eval_env, **kwargs)
        self.eval_seed = eval_seed
        self._episodes: list[dict[str, float]] = []
        self.last_metrics: dict[str, float] | None = None  # the latest evaluation's row of the curve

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
        row = {"timesteps": self.num_timesteps, "episodes": len(self._episodes)}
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
        if not isinstance(self.parent, MetricsEvalCallback):
            raise TypeError("StopOnSuccess judges a MetricsEvalCallback's evaluations: pass it as that "
                            "callback's callback_after_eval")
        metrics = self.parent.last_metrics
        if metrics is None or not metrics["success"] >= self.threshold - 1e-9:  # 9 of 10 is 0.9, not less
            return True
        self.reached_at = self.num_timesteps
        if self.verbose:
            print(f"success {metrics['success']:.0%} >= {self.threshold:.0%} at {self.num_timesteps} steps: stopping")
        return False


def read_curve(path: str | Path) -> dict[str, np.ndarray]:
    """A ``metrics.csv`` written by :class:`MetricsEvalCallback`, as one array per column."""
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows:
        raise ValueError(f"{path} holds no evaluations")
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}
