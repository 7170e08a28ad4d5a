"""``python -m rollbot_gym``: the ``rollbot-gym`` command (:mod:`rollbot_gym.cli`)."""

import sys

from rollbot_gym.cli import main

sys.exit(main())
