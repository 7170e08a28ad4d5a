"""Shim for the README's commands: ``rollbot-gym record`` (:mod:`rollbot_gym.cli.record`) does the work."""

import sys

from rollbot_gym.cli.record import main

if __name__ == "__main__":
    sys.exit(main())
