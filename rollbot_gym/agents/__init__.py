"""Agents: policies by spec, agents by sidecar, and the episodes that score them.

Between the controller (:mod:`rollbot_gym.control`) and learning (:mod:`rollbot_gym.training`):
what plays an episode and what it scored, whoever trained the policy.

- :mod:`~rollbot_gym.agents.spec`: :class:`~rollbot_gym.agents.spec.PolicySpec`, a spec string
  (``controller:adaptive,support``, ``sb3:PATH.zip``, ``random``) parsed once, and the registry of
  its kinds;
- the backends, each registering its kind: :mod:`~rollbot_gym.agents.sb3` (SB3 and SBX agents;
  :mod:`~rollbot_gym.agents.sbx` names SBX's classes), :mod:`~rollbot_gym.agents.controller`,
  :mod:`~rollbot_gym.agents.random_policy` and :mod:`~rollbot_gym.agents.rllib`;
- an agent's files: :mod:`~rollbot_gym.agents.sidecar` (the sidecar and its checks),
  :mod:`~rollbot_gym.agents.saved` (what saved a zip, its statistics),
  :mod:`~rollbot_gym.agents.wrapping` (the wrapper entries of files and sidecars) and
  :mod:`~rollbot_gym.agents.residual` (the residual wrapper its agents act through);
- :mod:`~rollbot_gym.agents.episodes`: an episode run, its metrics, their aggregates.

Nothing here imports Stable-Baselines3, SBX or Ray at import time.
"""

from rollbot_gym.agents import controller, random_policy, rllib, sb3  # noqa: F401  (each registers its kind)
