"""Shim for the README's commands: ``rollbot-gym benchmark`` (:mod:`rollbot_gym.cli.benchmark`) does the work."""

import sys

from rollbot_gym.cli.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
