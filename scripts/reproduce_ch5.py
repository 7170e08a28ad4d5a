"""Shim for the README's commands: ``rollbot-gym ch5`` (:mod:`rollbot_gym.cli.ch5`) does the work."""

import sys

from rollbot_gym.cli.ch5 import main

if __name__ == "__main__":
    sys.exit(main())
