"""The pieces of one control step: configuration, tasks, servo, energy, observation, reward, and
:class:`~rollbot_gym.sim.core.RobotCore`, which holds them on batch-shaped arrays.

Imports only :mod:`rollbot_gym.model` below it.
"""
