"""Analytic control: the report's COM-shift controller (ch. 5) and the least tracking error any
controller can reach (:mod:`~rollbot_gym.control.tracking_floor`).

Imports :mod:`rollbot_gym.model` and :mod:`rollbot_gym.sim`; never the envs' loop, training or tools.
"""
