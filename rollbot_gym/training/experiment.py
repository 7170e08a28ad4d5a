"""One run's configuration, written once: the :class:`Experiment` that ``rollbot-gym train`` and
``rollbot-gym bench-learning`` build from their options, that :func:`rollbot_gym.training.run.train`
and :func:`rollbot_gym.studies.bench_learning.bench_learning` take, and that a run's sidecar holds.

An experiment names the env (ID and arguments, task), the algorithm and its hyperparameters (a file
in rl-zoo3's layout or a section of one, and overrides of its entries; the file's ``env_wrapper`` and
``vec_env_wrapper`` entries are the run's wrappers, its ``policy`` and ``policy_kwargs`` the policy's
options), the budget, the seed, the vector envs, the evaluation, the checkpoints and the output
folder. :meth:`Experiment.resolve` reads the file once into a :class:`Recipe`, what the envs and the
learner are built from.

The sidecar that a run writes is :meth:`Recipe.sidecar_entries` (the experiment, resolved: its
hyperparameter section with the overrides in it, its env arguments with the task) plus what the run
measured (steps, wall time, the files it wrote); :meth:`Experiment.from_sidecar` reads one back into
the experiment that reproduces the run. Sidecars written before these entries existed read back with
the defaults for what they lack.

What varies from run to run without a new field: the wrappers are the section's ``env_wrapper``
and ``vec_env_wrapper`` entries (dotted class paths with their arguments, as rl-zoo3 writes them;
the sidecar records both), the policy and its options the section's ``policy`` and
``policy_kwargs``, and a learner is a name of :data:`rollbot_gym.training.hyperparams.LEARNERS`
(``register_learner`` adds one).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import rollbot_gym
from rollbot_gym.agents.errors import AgentFileError
from rollbot_gym.agents.sidecar import sidecar_path
from rollbot_gym.agents.wrapping import env_wrappers, wrapper_entry
from rollbot_gym.training.hyperparams import (
    Hyperparameters,
    algorithm,
    bare_env_id,
    learner_hyperparameters,
    load_section,
    parse_overrides,
    parse_section,
)

DEFAULT_ENV_ID = rollbot_gym.RECOMMENDED_ID
TRAIN_FOLDER = Path("outputs/train")  # relative: the working directory's
VEC_ENVS = ("dummy", "subproc", "batched")


@dataclass
class Experiment:
    """What one run trains, on what, for how long, how it is evaluated and where it is saved.

    ``hyperparams``: None for the package's ``<algo>.yml`` (``rollbot_gym/hyperparams/``), a file's
    path or the name of one of the package's files (``"ppo_residual"``), or a
    section as a dict (what one env ID's key of a file holds). ``overrides`` replace its entries
    (rl-zoo3's ``--hyperparams``: a dict, or ``KEY=VALUE`` strings). ``n_timesteps``: env steps to
    train (the budget; None: the section's). ``env_kwargs`` go over the section's, ``task`` over both
    (default line). ``n_envs``: None for the section's. ``vec_env``: ``"dummy"``, ``"subproc"`` or
    ``"batched"`` (on ``nthread`` MuJoCo threads). Evaluation every ``eval_freq`` env steps on
    ``eval_episodes`` fixed episodes in ``eval_envs`` envs side by side; a checkpoint every
    ``checkpoint_freq`` steps. ``out``: the run folder (None: ``outputs/train/<name>``), ``name`` the
    stem of the agent's files (None: ``<algo>_<robot>_<task>``).
    """

    env_id: str = DEFAULT_ENV_ID
    algo: str = "ppo"
    hyperparams: str | Path | dict[str, Any] | None = None
    overrides: dict[str, Any] | Sequence[str] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    task: str | None = None
    n_timesteps: int | None = None
    seed: int = 0
    n_envs: int | None = None
    vec_env: str = "dummy"
    nthread: int = 1
    torch_threads: int = 1
    eval_freq: int = 25_000
    eval_episodes: int = 5
    eval_envs: int = 1
    checkpoint_freq: int = 100_000
    out: str | Path | None = None
    name: str | None = None

    def check(self) -> None:
        """Refuse, before anything is built, what no run can do (``ValueError``, or ``ImportError``
        for a learner whose extra is missing)."""
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env {self.vec_env!r}: one of {', '.join(VEC_ENVS)}")
        if not 1 <= self.eval_envs <= self.eval_episodes:
            raise ValueError(f"--eval-envs {self.eval_envs}: between 1 and --eval-episodes ({self.eval_episodes})")
        algorithm(self.algo)

    def resolve(self) -> Recipe:
        """The hyperparameter section (file and overrides), the env arguments and the run's name."""
        conf, section = load_section(self.algo, self.env_id, self.hyperparams, self.overrides)
        hyper = learner_hyperparameters(self.algo, parse_section(section))
        kwargs = {"task": "line", **hyper.env_kwargs, **self.env_kwargs}
        if self.task:
            kwargs["task"] = self.task
        from rollbot_gym.training.envs import run_name  # imports SB3

        name = self.name or run_name(self.algo, self.env_id, kwargs["task"], residual=bool(hyper.env_wrapper))
        return Recipe(self, conf, section, hyper, self.n_envs or hyper.n_envs, kwargs, name)

    @classmethod
    def from_sidecar(cls, path: str | Path) -> Experiment:
        """The experiment that reproduces the run whose sidecar (or model ``.zip``) ``path`` is: its
        section as trained (overrides in), its env arguments, seed, envs, evaluation and budget, the
        run folder the sidecar lies in and the name of its files."""
        import yaml  # in the "train" extra

        path = sidecar_path(Path(path).with_suffix(".zip"))  # the sidecar, given it or its model
        sidecar = yaml.safe_load(Path(path).read_text()) or {}
        if not sidecar.get("hyperparameters"):
            raise AgentFileError(path, "the sidecar records no hyperparameters: the run it describes cannot be rerun")
        defaults = cls()
        return cls(
            env_id=sidecar["env_id"],
            algo=sidecar["algo"],
            hyperparams=dict(sidecar["hyperparameters"]),
            env_kwargs=dict(sidecar["env_kwargs"]),
            n_timesteps=sidecar.get("budget"),
            seed=int(sidecar["seed"]),
            n_envs=sidecar.get("n_envs"),
            vec_env=sidecar.get("vec_env", defaults.vec_env),
            nthread=sidecar.get("nthread", defaults.nthread),
            eval_freq=sidecar.get("eval_freq", defaults.eval_freq),
            eval_episodes=sidecar.get("eval_episodes", defaults.eval_episodes),
            eval_envs=sidecar.get("eval_envs", defaults.eval_envs),
            checkpoint_freq=sidecar.get("checkpoint_freq", defaults.checkpoint_freq),
            out=Path(path).parent,
            name=Path(path).stem,
        )

    def with_seed(self, seed: int) -> Experiment:
        """The same experiment on another seed (the learning benchmark runs one per seed)."""
        return replace(self, seed=seed)


@dataclass
class Recipe:
    """An :class:`Experiment` read once: its section (with the overrides), split by consumer, and
    the env arguments and name every piece of the run is built from."""

    experiment: Experiment
    conf: Path | None  # the file the section came from; None for a section given as a dict
    section: dict[str, Any]
    hyper: Hyperparameters
    n_envs: int
    env_kwargs: dict[str, Any]
    name: str  # <algo>_<robot>_<task>

    @property
    def env_id(self) -> str:
        return self.experiment.env_id

    @property
    def algo(self) -> str:
        return self.experiment.algo

    @property
    def out(self) -> Path:
        """The run folder: the experiment's, or ``outputs/train/<name>``."""
        return Path(self.experiment.out) if self.experiment.out else TRAIN_FOLDER / self.name

    def overrides(self) -> dict[str, Any]:
        return parse_overrides(self.experiment.overrides)

    def sidecar_entries(self, hyperparameters: dict[str, Any] | None = None) -> dict[str, Any]:
        """The sidecar's entries that do not change as the run goes on: the experiment, resolved
        (``hyperparameters``: what the model was trained with, default the section), and what a
        replay reads (``wrapper``, ``from_scratch``). ``timesteps`` and ``wall_time_s`` are filled in
        when it is written, ``vecnormalize`` and ``curve`` where the files are saved."""
        from rollbot_gym.training.run import versions  # imports SB3 and torch

        experiment, hyper = self.experiment, self.hyper
        return {
            "algo": self.algo,
            "env_id": bare_env_id(self.env_id),
            "env_kwargs": self.env_kwargs,
            "vecnormalize": None,
            "wrapper": wrapper_entry(env_wrappers(hyper.env_wrapper)) if hyper.env_wrapper else None,
            "from_scratch": not hyper.env_wrapper,
            "vec_env_wrapper": wrapper_entry(env_wrappers(hyper.vec_env_wrapper)) if hyper.vec_env_wrapper else None,
            "timesteps": 0,
            "seed": experiment.seed,
            "wall_time_s": 0.0,
            "n_envs": self.n_envs,
            "vec_env": experiment.vec_env,
            "nthread": experiment.nthread,
            "eval_freq": experiment.eval_freq,
            "eval_episodes": experiment.eval_episodes,
            "eval_envs": experiment.eval_envs,
            "checkpoint_freq": experiment.checkpoint_freq,
            "budget": experiment.n_timesteps,
            "hyperparameters": self.section if hyperparameters is None else hyperparameters,
            "versions": versions(self.algo),
        }
