"""The repository stays light: model binaries only for shipped agents, no large files elsewhere.

Study runs keep their curves and sidecars (and the command that retrains them), not their model
files, unless a test or a generated table replays them (:data:`REPLAYED_RUNS`, none today).
"""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_BYTES = 2_000_000  # a file outside baselines/agents/: the largest GIF of the docs is 1.6 MB
BINARIES = (".zip", ".pkl", ".npz", ".pt", ".pth", ".ckpt")
REPLAYED_RUNS: tuple[str, ...] = ()  # run folders under baselines/runs/ whose models a test or table replays


def tracked_files() -> list[Path]:
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / name for name in listed.stdout.split("\0") if name]


def test_no_large_file_outside_the_shipped_agents():
    agents = ROOT / "baselines" / "agents"
    large = [
        f"{path.relative_to(ROOT)} ({path.stat().st_size / 1e6:.1f} MB)"
        for path in tracked_files()
        if path.is_file() and not path.is_relative_to(agents) and path.stat().st_size > MAX_BYTES
    ]
    assert not large, f"files over {MAX_BYTES / 1e6:g} MB outside baselines/agents/: {large}"


def test_study_runs_keep_curves_and_sidecars_not_models():
    runs = ROOT / "baselines" / "runs"
    models = [
        str(path.relative_to(ROOT))
        for path in tracked_files()
        if path.is_relative_to(runs)
        and path.suffix in BINARIES
        and not any(path.is_relative_to(runs / run) for run in REPLAYED_RUNS)
    ]
    assert not models, f"model files of study runs that nothing replays: {models[:5]} ({len(models)} in all)"
