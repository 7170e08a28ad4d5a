"""Agent files that cannot be used: each loader names the file and what is wrong with it in one line.

The damaged files are made in tmp_path from a shipped agent (baselines/agents/ppo_nominal_line.*):
a truncated .zip, a sidecar of invalid YAML, a sidecar naming an env version that does not exist,
the statistics file missing, a missing or unknown algorithm, an observation shape its env does
not have. The Python loaders raise AgentFileError; the commands print `rollbot-gym CMD: MESSAGE`
and exit non-zero; the benchmark scores the good agent beside a damaged one and lists the other.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import rollbot_gym  # noqa: F401  (registers the IDs)
from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.sb3 import load_agent
from rollbot_gym.agents.sidecar import check_agent, read_sidecar, sidecar_path
from rollbot_gym.agents.spec import load_policy

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "baselines" / "agents"
STEM = "ppo_nominal_line"
NOMINAL = "rollbot_gym/RollbotNominal-v1"


def copy_agent(folder: Path, stem: str = STEM, stats: bool = True) -> Path:
    """The shipped agent's model, sidecar and statistics (unless not ``stats``) as ``folder/stem.*``."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(SHIPPED / f"{STEM}.zip", folder / f"{stem}.zip")
    sidecar = yaml.safe_load((SHIPPED / f"{STEM}.yml").read_text())
    sidecar["vecnormalize"] = f"{stem}_vecnormalize.pkl"
    sidecar.pop("curve", None)
    (folder / f"{stem}.yml").write_text(yaml.safe_dump(sidecar, sort_keys=False))
    if stats:
        shutil.copy(SHIPPED / f"{STEM}_vecnormalize.pkl", folder / f"{stem}_vecnormalize.pkl")
    return folder / f"{stem}.zip"


def edit_sidecar(model: Path, **entries) -> None:
    path = sidecar_path(model)
    sidecar = yaml.safe_load(path.read_text())
    for key, value in entries.items():
        if value is None:
            sidecar.pop(key, None)
        else:
            sidecar[key] = value
    path.write_text(yaml.safe_dump(sidecar, sort_keys=False))


def rewrite_data(model: Path, change) -> None:
    """Rewrite the zip's ``data`` entry through ``change(data) -> data``, the other entries as they are."""
    with zipfile.ZipFile(model) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    entries["data"] = json.dumps(change(json.loads(entries["data"]))).encode()
    with zipfile.ZipFile(model, "w") as archive:
        for name, data in entries.items():
            archive.writestr(name, data)


def truncated(model: Path) -> None:
    data = model.read_bytes()
    model.write_bytes(data[: len(data) // 2])


def invalid_yaml(model: Path) -> None:
    path = sidecar_path(model)
    lines = path.read_text().splitlines()
    lines[3] = "  timestep: [0.005"  # an unclosed flow sequence on line 4
    path.write_text("\n".join(lines) + "\n")


def unknown_version(model: Path) -> None:
    edit_sidecar(model, env_id="rollbot_gym/RollbotVSS-v9")


def statistics_missing(model: Path) -> None:
    (model.parent / f"{model.stem}_vecnormalize.pkl").unlink()


def no_algorithm(model: Path) -> None:
    edit_sidecar(model, algo=None)


def unknown_algorithm(model: Path) -> None:
    edit_sidecar(model, algo="qlearning")


def no_policy_class(model: Path) -> None:
    rewrite_data(model, lambda data: {k: v for k, v in data.items() if k != "policy_class"})


def foreign_policy(model: Path) -> None:
    rewrite_data(
        model, lambda data: {**data, "policy_class": {**data["policy_class"], "__module__": "someone.else.policies"}}
    )


def another_robots_env(model: Path) -> None:
    edit_sidecar(model, env_id="rollbot_gym/RollbotVSS-v1")  # 4 more observations: the spring bases


# damage -> what the one line says after the path
DAMAGES = {
    "truncated zip": (truncated, ".zip", r"not a zip file"),
    "invalid YAML": (
        invalid_yaml,
        ".yml",
        r"invalid YAML at line 5: expected ',' or '\]', but got ':' "
        r"\(while parsing a flow sequence from line 4\)",
    ),
    "unknown env version": (
        unknown_version,
        ".yml",
        r"unknown env ID 'rollbot_gym/RollbotVSS-v9': "
        r"rollbot_gym/RollbotVSS is registered in versions v0, v1",
    ),
    "statistics missing": (
        statistics_missing,
        ".zip",
        r"its statistics file ppo_nominal_line_damaged_vecnormalize\.pkl "
        r"\(VecNormalize, named by its sidecar\) is missing",
    ),
    "no algorithm": (no_algorithm, ".yml", r"the sidecar lacks \['algo'\]"),
    "unknown algorithm": (unknown_algorithm, ".yml", r"unknown algorithm 'qlearning'; known: a2c, "),
    "no policy class": (no_policy_class, ".zip", r"names no policy class: the algorithm that saved it is missing"),
    "foreign policy": (foreign_policy, ".zip", r"unknown algorithm: its policy is not from stable_baselines3 or sbx"),
    "observation shape": (
        another_robots_env,
        ".zip",
        r"trained with observation shape \(\d+,\); this env has "
        r"\(\d+,\) \(rollbot_gym/RollbotVSS-v1, the env its sidecar names\)",
    ),
}
CHEAP = [name for name in DAMAGES if name != "observation shape"]  # found without unpickling anything


def damaged(tmp_path: Path, name: str) -> tuple[Path, Path, str]:
    """A copy of the agent with damage ``name``: the model path, the file the message names, the pattern."""
    model = copy_agent(tmp_path / "agents", f"{STEM}_damaged")
    damage, suffix, pattern = DAMAGES[name]
    damage(model)
    return model, model.with_suffix(suffix), pattern


def assert_one_line(exc: BaseException, path: Path, pattern: str) -> None:
    import re

    message = str(exc)
    assert "\n" not in message, message
    assert message.startswith(f"{path}: "), message
    assert re.search(pattern, message), message


@pytest.mark.parametrize("name", list(DAMAGES))
def test_load_agent_names_the_file_and_what_is_wrong(tmp_path, name):
    model, path, pattern = damaged(tmp_path, name)
    with pytest.raises(AgentFileError) as error:
        load_agent(model)
    assert_one_line(error.value, path, pattern)
    assert isinstance(error.value, ValueError) and error.value.path == path


@pytest.mark.parametrize("name", CHEAP)
def test_check_agent_finds_it_without_loading(tmp_path, name):
    model, path, pattern = damaged(tmp_path, name)
    with pytest.raises(AgentFileError) as error:
        check_agent(model)
    assert_one_line(error.value, path, pattern)


@pytest.mark.parametrize("name", ["truncated zip", "invalid YAML", "statistics missing", "no policy class"])
def test_load_policy_raises_it_for_an_sb3_spec(tmp_path, name):
    model, path, pattern = damaged(tmp_path, name)
    with gym.make(NOMINAL, task="line", timestep=0.005, frame_skip=4) as env, pytest.raises(AgentFileError) as error:
        load_policy(f"sb3:{model}", env)
    assert_one_line(error.value, path, pattern)


def test_a_missing_model_and_a_missing_sidecar(tmp_path):
    with pytest.raises(AgentFileError, match=r"nowhere\.zip: no such model file \(nor its sidecar nowhere\.yml\)"):
        load_agent(tmp_path / "nowhere.zip")
    model = copy_agent(tmp_path)
    sidecar_path(model).unlink()
    with pytest.raises(AgentFileError, match=r"\.yml: no such sidecar file"):
        check_agent(model)
    with gym.make(NOMINAL) as env, pytest.raises(PolicyUnavailable, match="no agent file"):  # a spec's: skip
        load_policy(f"sb3:{tmp_path}/other.zip", env)


def test_unknown_names_list_the_namespace(tmp_path):
    model = copy_agent(tmp_path)
    edit_sidecar(model, env_id="rollbot_gym/RollbotVSX-v1")
    with pytest.raises(
        AgentFileError,
        match=r"unknown env ID 'rollbot_gym/RollbotVSX-v1' \(.*\); registered in "
        r"rollbot_gym: .*rollbot_gym/RollbotVSS-v1",
    ):
        read_sidecar(sidecar_path(model))


def test_a_good_copy_loads_and_acts(tmp_path):
    env, policy = load_agent(copy_agent(tmp_path))
    observation, _ = env.reset(seed=0)
    assert policy.predict(observation)[0].shape == env.action_space.shape
    env.close()


# -- the commands ----------------------------------------------------------------------------------------
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
MEASURED = ["truncated zip", "invalid YAML", "unknown env version", "statistics missing"]  # issue 32's four


@pytest.mark.parametrize("name", MEASURED + ["observation shape"])
def test_benchmark_scores_the_good_agent_and_lists_the_damaged_one(tmp_path, name):
    """`rollbot-gym benchmark --agents DIR`, DIR holding a good agent beside a damaged one: the good
    one is scored, the other is listed as not scored in the output with its one line, and the
    command exits non-zero, without a traceback."""

    good = copy_agent(tmp_path / "agents")
    model, path, pattern = damaged(tmp_path, name)
    out = tmp_path / "out"
    readme = tmp_path / "README.md"
    readme.write_text("<!-- benchmark:start -->\n<!-- benchmark:end -->\n<!-- agents:start -->\n<!-- agents:end -->\n")
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "rollbot_gym",
            "benchmark",
            "--policies",
            "--baselines",
            "--no-schedules",
            "--agents",
            str(tmp_path / "agents"),
            "--tasks",
            "line",
            "--seeds",
            "0",
            "--out",
            str(out),
            "--readme",
            str(readme),
        ],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 1, result.stderr[-3000:]
    assert "Traceback" not in result.stderr
    import re

    lines = [line for line in result.stderr.splitlines() if line.startswith("rollbot-gym benchmark: ")]
    assert len(lines) == 1 and re.search(re.escape(f"rollbot-gym benchmark: {path}: ") + pattern, lines[0]), lines
    document = json.loads((out / "results.json").read_text())
    assert [row["agent"] for row in document["results"]] == [str(good)]
    assert [u["agent"] for u in document["unscored"]] == [str(path)]
    for text in (result.stdout, (out / "table.md").read_text(), readme.read_text()):
        assert f"- `{path}`: " in text and "not scored" in text.lower()
    assert f"| `{good.stem}` |" in readme.read_text() and f"| `{model.stem}` |" not in readme.read_text()


@pytest.mark.parametrize("command", ["record", "spring-bases", "view"])
def test_the_other_loaders_say_it_in_one_line(tmp_path, command):
    model, path, pattern = damaged(tmp_path, "truncated zip")
    argv = {
        "record": [
            "--policy",
            f"sb3:{model}",
            "--env-kwargs",
            "timestep=0.005",
            "frame_skip=4",
            "--out",
            str(tmp_path / "x.mp4"),
        ],
        "spring-bases": [
            "--policies",
            f"sb3:{model}",
            "--env-id",
            NOMINAL,
            "--env-kwargs",
            "timestep=0.005",
            "frame_skip=4",
        ],
        "view": ["--policy", f"sb3:{model}", "--env-kwargs", "timestep=0.005", "frame_skip=4"],
    }[command]
    result = subprocess.run(
        [sys.executable, "-m", "rollbot_gym", command, *argv],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 1, result.stderr[-3000:]
    err = result.stderr.strip().splitlines()
    assert "Traceback" not in result.stderr and len(err) == 1, result.stderr
    import re

    assert re.match(re.escape(f"rollbot-gym {command}: {path}: ") + pattern, err[0]), err
    assert not (tmp_path / "x.mp4").exists()
