"""Shim for the README's commands: ``rollbot-gym bench-learning`` (:mod:`rollbot_gym.cli.bench_learning`) does the work."""

import sys

from rollbot_gym.cli.bench_learning import main

if __name__ == "__main__":
    sys.exit(main())
