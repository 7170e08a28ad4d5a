"""The wheel carries the MJCF files and the tools: build it, install it elsewhere, run it from there.

The last tests install the wheel into a fresh venv (no system site-packages) with its core
dependencies only, torch and Stable-Baselines3 left out, and run ``rollbot-gym`` from an empty
folder with no checkout on the path. They skip, saying why, where pip cannot reach an index.
"""

import csv
import os
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

import rollbot_gym

ROOT = Path(__file__).resolve().parents[1]
# What pip prints when it cannot reach an index (offline), as against a package that does not resolve.
OFFLINE = (
    "NewConnectionError",
    "Network is unreachable",
    "Temporary failure in name resolution",
    "Could not fetch URL",
    "No matching distribution found",
    "ProxyError",
    "ConnectTimeout",
)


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
        "import rollbot_gym, rollbot_gym.model.robots as r\n"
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


def test_wheel_ships_the_command_and_the_hyperparameter_files(wheel):
    archive = zipfile.ZipFile(wheel)
    for algo in ("ppo", "sac", "ppo_residual"):
        shipped = ROOT / "rollbot_gym" / "hyperparams" / f"{algo}.yml"
        assert archive.read(f"rollbot_gym/hyperparams/{algo}.yml") == shipped.read_bytes()
    (entry_points,) = [n for n in archive.namelist() if n.endswith(".dist-info/entry_points.txt")]
    assert "rollbot-gym = rollbot_gym.cli:main" in archive.read(entry_points).decode()
    assert not [n for n in archive.namelist() if n.endswith((".zip", ".pkl"))]  # agents stay out of the wheel


def test_the_wheel_has_one_version_the_type_marker_and_the_licence(wheel):
    """The version is written once (``rollbot_gym.__version__``): the wheel's metadata and the
    installed distribution's say the same; ``py.typed`` marks the package as typed (PEP 561)."""
    import importlib.metadata

    archive = zipfile.ZipFile(wheel)
    names = archive.namelist()
    assert "rollbot_gym/py.typed" in names
    (metadata,) = [n for n in names if n.endswith(".dist-info/METADATA")]
    fields = archive.read(metadata).decode()
    assert f"\nVersion: {rollbot_gym.__version__}\n" in fields
    assert wheel.name.startswith(f"rollbot_gym-{rollbot_gym.__version__}-")
    assert [n for n in names if n.endswith(".dist-info/licenses/LICENSE")]
    assert importlib.metadata.version("rollbot-gym") == rollbot_gym.__version__


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> dict:
    """A fresh venv holding the wheel and its core dependencies; an empty folder to run in."""
    root = tmp_path_factory.mktemp("venv")
    venv.create(root / "venv", with_pip=True, system_site_packages=False)
    bindir = root / "venv" / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    pip = subprocess.run(
        [python, "-m", "pip", "install", "-q", "--disable-pip-version-check", "--timeout", "30", str(wheel)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    if pip.returncode != 0:
        if any(sign in pip.stderr for sign in OFFLINE):
            pytest.skip(f"pip cannot install the wheel's dependencies here (no index reachable): {pip.stderr[-500:]}")
        raise AssertionError(f"pip install of the wheel failed:\n{pip.stderr[-3000:]}")
    empty = root / "empty"
    empty.mkdir()
    # No checkout on the path: neither PYTHONPATH nor the repository as working directory.
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = os.pathsep.join([str(bindir), env.get("PATH", "")])
    return {"python": python, "command": bindir / "rollbot-gym", "cwd": empty, "env": env}


def _run(installed: dict, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(installed["command"]), *args],
        cwd=installed["cwd"],
        env=env or installed["env"],
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_venv_has_the_wheel_and_no_torch(installed):
    script = (
        "import importlib.util, rollbot_gym\n"
        "from rollbot_gym.cli.common import hyperparameter_file\n"
        "print(rollbot_gym.__file__)\n"
        "print(hyperparameter_file('ppo'))\n"
        "print([m for m in ('torch', 'stable_baselines3', 'matplotlib') if importlib.util.find_spec(m)])\n"
    )
    result = subprocess.run(
        [installed["python"], "-c", script],
        cwd=installed["cwd"],
        env=installed["env"],
        capture_output=True,
        text=True,
        check=True,
    )
    module, conf, extras = result.stdout.splitlines()
    site = Path(installed["python"]).parents[1]
    assert Path(module).is_relative_to(site) and Path(conf).is_relative_to(site)  # the package's, no checkout's
    assert extras == "[]"


def test_the_wheel_lists_validates_and_benchmarks_from_an_empty_folder(installed):
    listed = _run(installed, "list")
    assert listed.returncode == 0, listed.stderr[-3000:]
    for env_id in rollbot_gym.ALL_ENV_IDS:
        assert env_id in listed.stdout
    assert "agents: none" in listed.stdout

    validated = _run(installed, "validate", "--robots", "nominal", "--experiments", "exp1", "--duration", "1")
    assert validated.returncode == 0, validated.stderr[-3000:]
    assert "| nominal | exp1 |" in validated.stdout and "no figures: matplotlib is not installed" in validated.stderr
    assert (installed["cwd"] / "outputs" / "validation" / "validation.csv").is_file()

    scored = _run(
        installed, "benchmark", "--policies", "controller", "--robots", "nominal", "--tasks", "line", "--seeds", "0..1"
    )
    assert scored.returncode == 0, scored.stderr[-3000:]
    with open(installed["cwd"] / "outputs" / "benchmark" / "results.csv") as file:
        (row,) = csv.DictReader(file)
    assert (row["policy"], row["robot"], row["task"], row["episodes"]) == ("controller", "nominal", "line", "2")

    training = _run(installed, "train", "--help")  # without torch: says which extra to install
    assert training.returncode == 2 and "pip install 'rollbot-gym[train]'" in training.stderr


def test_the_wheel_records_a_gif_from_an_empty_folder(installed):
    env = {**installed["env"], "MUJOCO_GL": "egl"}
    env.pop("PYOPENGL_PLATFORM", None)
    probe = subprocess.run(
        [installed["python"], "-c", "import mujoco; mujoco.GLContext(16, 16).make_current()"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    if probe.returncode != 0:
        pytest.skip(f"offscreen rendering with MUJOCO_GL=egl is unavailable here: {probe.stderr[-300:]}")
    recorded = _run(
        installed,
        "record",
        "--policy",
        "controller",
        "--env-kwargs",
        "width=96",
        "height=64",
        "--max-seconds",
        "0.5",
        "--out",
        "x.gif",
        env=env,
    )
    assert recorded.returncode == 0, recorded.stderr[-3000:]
    from PIL import Image

    with Image.open(installed["cwd"] / "x.gif") as gif:
        assert gif.size == (96, 64) and gif.n_frames == 26  # reset + 25 steps of 20 ms
