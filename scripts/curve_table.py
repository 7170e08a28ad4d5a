"""Shim for the README's commands: ``rollbot-gym curves table`` (:mod:`rollbot_gym.cli.curves`) does the work."""

import sys

from rollbot_gym.cli.curves import main

if __name__ == "__main__":
    sys.exit(main(["table", *sys.argv[1:]]))
