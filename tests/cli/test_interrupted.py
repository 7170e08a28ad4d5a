"""Ctrl-C: every command stops with one line and exit status 130, and the benchmark keeps the rows it
had scored, which the same command then resumes from."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rollbot_gym import cli

ROOT = Path(__file__).resolve().parents[2]
LONG = ("benchmark", "energy-study", "bench-learning", "train-rllib", "terrain-study", "validate", "curves")


def default_sigint() -> None:
    """SIGINT as a terminal's process has it (a job started in the background inherits it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("name", LONG)
def test_ctrl_c_in_a_command_is_one_line_and_status_130(name, monkeypatch, capsys):
    import importlib

    def interrupted(argv=None):
        raise KeyboardInterrupt

    module = importlib.import_module(cli.COMMANDS[name].module)
    monkeypatch.setattr(module, "main", interrupted)
    assert cli.main([name]) == 130
    assert capsys.readouterr().err == f"rollbot-gym {name}: interrupted\n"


def test_an_interrupted_benchmark_keeps_its_rows_and_the_same_command_resumes(tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "rollbot_gym", "benchmark", "--policies", "controller", "random"]
    command += ["--robots", "nominal", "--tasks", "line", "--seeds", "0..5", "--no-schedules", "--agents"]
    command += ["--out", str(out)]
    environment = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl", "PYTHONWARNINGS": "ignore"}
    process = subprocess.Popen(
        command, env=environment, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, preexec_fn=default_sigint
    )
    deadline = time.monotonic() + 300
    while not list((out / "kept_rows").glob("*.json")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, f"the run ended before its first row was kept: {process.communicate()[1][-2000:]}"
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=300)
    assert process.returncode == 130 and "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("rollbot-gym benchmark: interrupted; the rows scored so far (1) are kept in "), err
    assert not (out / "results.csv").exists()
    done = subprocess.run(command, env=environment, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (
        "resuming: the rows an earlier run scored (1)" in done.stderr
        and "read controller on nominal/line" in done.stderr
    )
    assert "scored random on nominal/line" in done.stderr
    with open(out / "results.csv") as file:
        assert [row["policy"] for row in csv.DictReader(file)] == ["controller", "random"]
    assert not (out / "kept_rows").exists()  # a whole run leaves its outputs, not the kept rows


def _dispatched(*args, **kwargs):
    """What numba's dispatcher raises when SIGINT lands inside its call."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as exc:
        raise SystemError("CPUDispatcher(<function _clipped>) returned a result with an exception set") from exc


def test_a_ctrl_c_that_compiled_code_reports_as_a_system_error_still_stops_the_benchmark_cleanly(
    tmp_path, monkeypatch, capsys
):
    from rollbot_gym.cli import benchmark as benchmark_cli

    monkeypatch.setattr(benchmark_cli, "_score", _dispatched)
    assert cli.main(["benchmark", "--seeds", "0", "--agents", "--out", str(tmp_path / "out")]) == 130
    err = capsys.readouterr().err
    assert "interrupted; the rows scored so far (0) are kept in" in err and "Traceback" not in err


def test_only_a_system_error_caused_by_an_interrupt_becomes_one():
    from rollbot_gym.tools.interrupts import plain_interrupts

    with pytest.raises(KeyboardInterrupt), plain_interrupts():
        _dispatched()
    with pytest.raises(SystemError, match="no interrupt"), plain_interrupts():
        raise SystemError("no interrupt")
