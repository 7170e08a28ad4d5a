"""Shim for the README's commands: ``rollbot-gym bench-speed`` (:mod:`rollbot_gym.cli.bench_speed`) does the work."""

import sys

from rollbot_gym.cli.bench_speed import main

if __name__ == "__main__":
    sys.exit(main())
