"""Shim for the README's commands: ``rollbot-gym train-rllib`` (:mod:`rollbot_gym.cli.train_rllib`) does the work."""

import sys

from rollbot_gym.cli.train_rllib import main

if __name__ == "__main__":
    sys.exit(main())
