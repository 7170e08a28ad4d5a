"""The suite runs the compiled kernels with bounds checks.

Numba does not check indices by default: a kernel that reads or writes one element past an array
runs on, with whatever lies there. ``NUMBA_BOUNDSCHECK=1`` makes such an access raise
``IndexError``. Numba's cache does not tell checked from unchecked code, so the checked kernels are
cached apart from the package's own (``NUMBA_CACHE_DIR``), where no other process loads them.
Both must be set before numba is imported; subprocesses of the tests inherit them.
"""

import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

os.environ.setdefault("NUMBA_BOUNDSCHECK", "1")
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "rollbot_gym-numba-boundscheck"))


@pytest.fixture
def in_own_process():
    """Runs a test's body, given as Python source, in a fresh interpreter (raising on a failed
    assertion there). For the SBX tests: JAX starts threads on import, and the suite's later
    forks (gymnasium's AsyncVectorEnv, subprocesses) must not inherit them."""

    def run(source: str, timeout: float = 600.0) -> str:
        done = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(source)], capture_output=True, text=True, timeout=timeout
        )
        assert done.returncode == 0, done.stderr[-4000:]
        return done.stdout

    return run


@pytest.fixture
def contact_work(monkeypatch):
    """The contact forces' work on the bodies, summed over every ``mujoco.mj_step`` from here on, in a
    one-element list (set it to 0.0 to start a count): the trapezoid rule of each step's
    ``qfrc_constraint`` (the step's own, from its forward pass), as the actuators' work is summed.
    For the work-energy balances: actuator work + contact work = change of MuJoCo's energy."""
    import mujoco

    work = [0.0]
    mj_step = mujoco.mj_step

    def step_recording_contact(model, data, *args):
        before = data.qvel.copy()
        mj_step(model, data, *args)
        work[0] += data.qfrc_constraint @ (before + data.qvel) * 0.5 * model.opt.timestep

    monkeypatch.setattr(mujoco, "mj_step", step_recording_contact)
    return work
