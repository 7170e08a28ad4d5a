"""Which seeded episodes are for what: the benchmark's lines, the validation lines, a training run's evaluations.

Every episode starts from ``reset(seed=s)``: the seed draws the line (length, direction, duration), the
start orientation and, under ``randomize=True``, the robot. Three uses keep to ranges that never meet:

- :data:`BENCHMARK_SEEDS`, 0-19: the benchmark's lines, for **scoring only**. No controller, schedule or
  agent is tuned, chosen or stopped on them, so that the benchmark does not overstate what it scores.
- :data:`VALIDATION_SEEDS`, 500-799: where controllers and schedules are **tuned and checked** (the
  controller's targets, :mod:`rollbot_gym.studies.controller_targets`, on its first 20 lines; the energy
  study's target check, 500-509; the slope tuning's lines, 700-707).
- a training run's evaluations, :data:`EVAL_SEED_OFFSET`: evaluation env ``i`` of a run of seed ``s`` is
  seeded ``s + 10000 + i`` (training robot ``i`` plays ``s + i``); the shipped runs' seeds (1000, 2000,
  7000, ...) keep both away from the two ranges above.
"""

from __future__ import annotations

BENCHMARK_SEEDS = range(0, 20)
VALIDATION_SEEDS = range(500, 800)
EVAL_SEED_OFFSET = 10_000
