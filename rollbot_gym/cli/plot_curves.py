"""Learning curves of trained agents: return, success, tracking error and energy per metre against steps.

    rollbot-gym curves plot baselines/agents/ppo_nominal_line_curve.csv --out baselines/curves/ppo_nominal_line.png
    rollbot-gym curves plot baselines/curves/seeds/ppo_nominal_line_seed*_curve.csv \\
        --labels "seed 1000" "seed 2000" "seed 3000" --out baselines/curves/ppo_nominal_line_seeds.png

Each CSV is an evaluation log of ``scripts/train.py`` (``<run>/eval/metrics.csv``, copied beside an
exported agent as ``<stem>_curve.csv``): the means over the same seeded evaluation episodes at
every evaluation (:class:`rollbot_gym.training.callbacks.MetricsEvalCallback`). Several CSVs go into one
figure, one line each, e.g. the training seeds of one agent. ``--reference NAME=VALUE`` draws a
horizontal line on the energy panel (e.g. the controller's energy per metre on the same robot);
``--reference-policy NAME=SPEC`` draws one for a policy (a benchmark spec, e.g. an analytic
schedule) simulated on the curves' own evaluation episodes: ``--env-id`` with ``--env-kwargs``, the
first reset seeded ``--eval-seed`` (the run's seed + 10000) and the next ``--episodes - 1`` not, as
:class:`rollbot_gym.training.callbacks.MetricsEvalCallback` runs them (``--eval-envs`` for a run trained with
it: :func:`rollbot_gym.training.metrics.evaluation_episodes`).
Writes the one image ``--out`` names (``python scripts/plot_curves.py`` in a checkout is the same
command; matplotlib is the ``plots`` extra).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

import gymnasium as gym
import numpy as np

import rollbot_gym  # noqa: F401  (registers the ids)
from rollbot_gym.training.callbacks import read_curve
from rollbot_gym.training.metrics import episode_metrics, evaluation_episodes
from rollbot_gym.training.policies import load_policy, parse_env_kwargs

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402

# The energy panel's horizontal lines, one style each, in order.
REFERENCE_STYLES = [{"color": "k", "ls": "--"}, {"color": "tab:red", "ls": "-."}, {"color": "tab:purple", "ls": ":"},
                    {"color": "tab:brown", "ls": "--"}]
# Panel: column, axis label, factor, log scale.
PANELS = (
    ("return", "evaluation return", 1.0, False),
    ("success", "success rate (1 cm test)", 1.0, False),
    ("tracking_rms", "RMS tracking error (mm)", 1e3, True),
    ("energy_per_m", "energy per metre (J/m)", 1.0, True),
)


def plot(curves: list[Path], labels: list[str], out: Path, title: str = "",
         references: dict[str, float] | None = None) -> Path:
    """One figure of the four panels, a line per curve file; returns the image path."""
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.9))
    for path, label in zip(curves, labels, strict=True):
        curve = read_curve(path)
        steps = curve["timesteps"] / 1e6
        for ax, (column, _, factor, _) in zip(axes, PANELS, strict=True):
            ax.plot(steps, curve[column] * factor, lw=1.4, label=label)
    for (name, value), style in zip((references or {}).items(), REFERENCE_STYLES * 4):
        axes[3].axhline(value, lw=1.0, label=name, **style)
    axes[2].axhline(10.0, color="grey", ls=":", lw=1.0, label="1 cm")
    for ax, (_, ylabel, _, log) in zip(axes, PANELS, strict=True):
        ax.set(xlabel="environment steps (millions)", ylabel=ylabel)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[1].set_ylim(-0.05, 1.05)
    # One legend for the figure, below the panels: the curves, then the reference lines.
    handles, names = {}, []
    for ax in axes:
        for handle, name in zip(*ax.get_legend_handles_labels(), strict=True):
            if name not in handles:
                handles[name] = handle
                names.append(name)
    fig.legend([handles[n] for n in names], names, loc="lower center", ncol=min(len(names), 5), fontsize=8)
    return save_figure(fig, out, title, legend_height=0.1)


def save_figure(fig, out: Path, title: str, legend_height: float) -> Path:
    """Title, lay out above a figure legend ``legend_height`` (of the height) tall, write ``out``, close."""
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, legend_height, 1, 1))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def evaluation_energy(spec: str, env_id: str, env_kwargs: dict, eval_seed: int, episodes: int,
                      eval_envs: int = 1) -> float:
    """Mean energy per metre (J/m) of policy ``spec`` on a run's evaluation episodes (module docstring)."""
    env = gym.make(env_id, **env_kwargs)
    played = evaluation_episodes(env, load_policy(spec, env), eval_seed, episodes, eval_envs)
    env.close()
    return float(np.mean([episode_metrics(episode)["energy_per_m"] for episode in played]))


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym curves plot", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("curves", nargs="+", type=Path, help="metrics.csv / <stem>_curve.csv files")
    p.add_argument("--labels", nargs="+", help="one legend label per file (default: the file stems)")
    p.add_argument("--title", default="")
    p.add_argument("--reference", nargs="*", default=[], metavar="NAME=J_PER_M",
                   help="horizontal lines on the energy panel")
    p.add_argument("--reference-policy", nargs="*", default=[], metavar="NAME=SPEC",
                   help="horizontal lines on the energy panel: policies simulated on the evaluation episodes")
    p.add_argument("--env-id", help="the runs' env id, for --reference-policy")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="the runs' env kwargs")
    p.add_argument("--eval-seed", type=int, default=11000, help="the runs' evaluation seed (default %(default)s)")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default %(default)s)")
    p.add_argument("--eval-envs", type=int, default=1, help="the runs' --eval-envs (default %(default)s)")
    p.add_argument("--out", type=Path, required=True, help="image file to write")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    labels = args.labels or [path.stem.removesuffix("_curve") for path in args.curves]
    if len(labels) != len(args.curves):
        raise SystemExit(f"{len(args.curves)} curves but {len(labels)} labels")
    references = {}
    for item in args.reference:
        name, sep, value = item.rpartition("=")
        if not sep:
            raise SystemExit(f"--reference takes NAME=VALUE, got {item!r}")
        references[name] = float(value)
    if args.reference_policy and not args.env_id:
        raise SystemExit("--reference-policy needs --env-id (and the runs' --env-kwargs)")
    for item in args.reference_policy:
        name, sep, spec = item.partition("=")
        if not sep:
            raise SystemExit(f"--reference-policy takes NAME=SPEC, got {item!r}")
        references[name] = evaluation_energy(spec, args.env_id, parse_env_kwargs(args.env_kwargs), args.eval_seed,
                                             args.episodes, args.eval_envs)
        print(f"{name}: {references[name]:.2f} J/m on the evaluation episodes")
    print(plot(args.curves, labels, args.out, args.title, references))
    return 0


if __name__ == "__main__":
    sys.exit(main())
