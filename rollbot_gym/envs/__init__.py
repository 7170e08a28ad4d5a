"""Gymnasium environments of the rolling robot; :class:`RollbotEnv` is the public entry point."""

from rollbot_gym.envs.rollbot import RollbotEnv

__all__ = ["RollbotEnv"]
