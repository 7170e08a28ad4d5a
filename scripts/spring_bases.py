"""Shim for the README's commands: ``rollbot-gym spring-bases`` (:mod:`rollbot_gym.cli.spring_bases`) does the work."""

import sys

from rollbot_gym.cli.spring_bases import main

if __name__ == "__main__":
    sys.exit(main())
