"""Shim for the README's commands: ``rollbot-gym curves table`` (:mod:`rollbot_gym.cli.curve_table`) does the work."""

import sys

from rollbot_gym.cli.curve_table import main

if __name__ == "__main__":
    sys.exit(main())
