"""Shim for the README's commands: ``rollbot-gym energy-study`` (:mod:`rollbot_gym.cli.energy_study`) does the work."""

import sys

from rollbot_gym.cli.energy_study import main

if __name__ == "__main__":
    sys.exit(main())
