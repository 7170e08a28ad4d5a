"""The wheel carries the MJCF files: build it, install it elsewhere, load every robot from there."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    pytest.importorskip("hatchling", reason="building the wheel needs hatchling (the dev extra)")
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(ROOT)],
        check=True,
    )
    (path,) = out.glob("rollbot_gym-*.whl")
    return path


def test_wheel_contains_the_robot_files(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for robot in ("nominal", "spring", "vss"):
        assert f"rollbot_gym/envs_assets/{robot}.xml" in names


def test_installed_wheel_loads_robots_from_another_directory(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)], check=True
    )
    script = (
        "import rollbot_gym, rollbot_gym.robots as r\n"
        "print(rollbot_gym.__file__); print(r.assets_dir())\n"
        "for name in r.ROBOTS: r.build_model(name)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    result = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
    )
    module_file, assets = result.stdout.split()
    assert Path(module_file).is_relative_to(target)
    assert Path(assets) == target / "rollbot_gym" / "envs_assets"
