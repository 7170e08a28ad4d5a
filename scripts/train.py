"""Shim for the README's commands: ``rollbot-gym train`` (:mod:`rollbot_gym.cli.train`) does the work."""

import sys

from rollbot_gym.cli.train import main

if __name__ == "__main__":
    sys.exit(main())
