"""Stable-Baselines3 evaluation with the benchmark's physical metrics: learning curves in m and J/m.

:class:`MetricsEvalCallback` is SB3's ``EvalCallback`` (best model, ``evaluations.npz``, the
``eval/`` TensorBoard scalars) that also logs, per evaluation, the means over its episodes of
:func:`rollbot_gym.metrics.episode_metrics`: success, return, RMS tracking error and energy per
metre. It re-seeds the evaluation env before every evaluation, so each one runs the same episodes
and the curve shows the policy changing, not the draw. The curve goes to ``<log_path>/metrics.csv``
(:func:`read_curve` reads it back). The evaluation env must wrap each robot in
:class:`rollbot_gym.metrics.EpisodeMetrics` (``train.py`` does).

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EvalCallback

CURVE_METRICS = ("return", "success", "tracking_rms", "tracking_max", "energy_per_m", "final_error")


class MetricsEvalCallback(EvalCallback):
    """``EvalCallback`` plus the episodes' physical metrics; ``eval_seed`` seeds every evaluation."""

    def __init__(self, eval_env, eval_seed: int, **kwargs: Any):
        super().__init__(eval_env, **kwargs)
        self.eval_seed = eval_seed
        self._episodes: list[dict[str, float]] = []

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self._episodes = []
            self.eval_env.seed(self.eval_seed)
        keep_going = super()._on_step()
        if evaluating and self._episodes:
            self._record()
        return keep_going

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
        if self.log_path is None:
            return
        path = Path(self.log_path).parent / "metrics.csv"
        new = not path.exists()
        with open(path, "a", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=list(row))
            if new:
                writer.writeheader()
            writer.writerow(row)


def read_curve(path: str | Path) -> dict[str, np.ndarray]:
    """A ``metrics.csv`` written by :class:`MetricsEvalCallback`, as one array per column."""
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows:
        raise ValueError(f"{path} holds no evaluations")
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}
