"""Shim for the README's commands: ``rollbot-gym validate`` (:mod:`rollbot_gym.cli.validate`) does the work."""

import sys

from rollbot_gym.cli.validate import main

if __name__ == "__main__":
    sys.exit(main())
