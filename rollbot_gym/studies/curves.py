"""Learning curves: the tables of training runs read off their committed curves, and the figures.

A training result is a learning curve: ``rollbot-gym train`` writes the means over the same
seeded evaluation episodes at every evaluation (``<run>/eval/metrics.csv``, committed beside a run
as ``<stem>_curve.csv``; :func:`rollbot_gym.training.callbacks.read_curve` reads one).

Tables. Which runs go into which table, and at which steps, is a YAML spec
(``baselines/curve_tables.yml``, :func:`load_spec`); :func:`render` only reads the curves, so a
table can be rewritten (and ``tests/studies/test_numbers.py`` can check it) without training
anything. Each cell is the evaluation nearest the column's step, within 5 % of it
(:data:`STEP_TOLERANCE`), or "—" where the run had no evaluation there. A residual run is judged
against its zero action, the controller alone through the same wrapper: a row with ``zero_action``
(a sidecar, wrapper overrides and the evaluation seed) gets that column, simulated on the
evaluation episodes the callback drew (:func:`zero_action_energy`).

Figures. :func:`plot` draws curve files into one figure of four panels (return, success, RMS
tracking, energy per metre), a line per file, with horizontal reference lines on the energy
panel; :func:`evaluation_energy` simulates a policy on a run's evaluation episodes for such a
line (:func:`rollbot_gym.agents.episodes.evaluation_episodes`). matplotlib is the ``plots`` extra.

    >>> from rollbot_gym.studies.curves import load_spec, render
    >>> for section, spec in load_spec().items():  # doctest: +SKIP
    ...     print(section, render(spec))
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import rollbot_gym  # noqa: F401  (registers the ids)
from rollbot_gym.agents.episodes import episode_metrics, evaluation_episodes
from rollbot_gym.agents.sidecar import agent_env, read_sidecar
from rollbot_gym.agents.spec import load_policy
from rollbot_gym.agents.wrapping import apply_wrappers, sidecar_wrappers
from rollbot_gym.tools.tables import made_by, markdown_table, steps_text

ROOT = Path()  # the working directory: the spec's paths are relative to it
SPEC = Path("baselines/curve_tables.yml")
PAGE = "docs/results/learning.md"  # where a table goes unless its spec names another "page"
STEP_TOLERANCE = 0.05  # an evaluation this close (relative) to a column's step stands for it


# -- tables ------------------------------------------------------------------------------------------------
def _significant(value: float, digits: int = 2) -> str:
    """``value`` to ``digits`` significant figures, without an exponent (130, 64, 3.3)."""
    return f"{float(f'{value:.{digits}g}'):g}"


def _rms(metres: float) -> str:
    return f"{_significant(metres)} m" if metres >= 1.0 else f"{_significant(metres * 1e3)} mm"


# Metric: column of the curve, the header's name, how a value is written, the caption of its table.
METRICS = {
    "success": ("success", lambda v: f"{100 * v:.0f} %", "Success"),
    "tracking_rms": ("RMS", _rms, "RMS tracking error"),
    "energy_per_m": ("J/m", lambda v: f"{v:.2f}", "Energy per metre (J/m)"),
    "tracking_max": ("max error", _rms, "Largest tracking error"),
}
# A table's figure: metric -> axis label, factor, log scale.
FIGURE_PANELS = {
    "success": ("success rate", 1.0, False),
    "tracking_rms": ("RMS tracking error (mm)", 1e3, True),
    "energy_per_m": ("energy per metre (J/m)", 1.0, True),
}


def cell(curve: dict[str, np.ndarray], step: int, metric: str) -> str:
    """The metric at the evaluation nearest ``step``; "—" if none is near."""
    nearest = int(np.argmin(np.abs(curve["timesteps"] - step)))
    if abs(curve["timesteps"][nearest] - step) > STEP_TOLERANCE * step:
        return "—"
    return METRICS[metric][1](curve[metric][nearest])


class ZeroAction:
    """The policy that always answers the zero action (through a residual wrapper: the controller alone)."""

    def __init__(self, space):
        self.action = np.zeros(space.shape, dtype=space.dtype)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action, state


def zero_action_energy(spec: dict, episodes: int, root: Path = ROOT) -> float:
    """Mean energy per metre (J/m) of ``episodes`` zero-action episodes of the run's wrapped env:
    ``spec`` names its ``sidecar``, ``wrapper_kwargs`` overriding the sidecar's, and ``eval_seed``
    (the episodes are those of the sidecar's ``eval_envs``, one env where it has none)."""
    sidecar = read_sidecar(Path(root) / spec["sidecar"])
    overrides = spec.get("wrapper_kwargs") or {}
    entries = [(cls, {**kwargs, **overrides}) for cls, kwargs in sidecar_wrappers(sidecar["wrapper"])]
    env = apply_wrappers(agent_env(sidecar), entries)
    played = evaluation_episodes(
        env, ZeroAction(env.action_space), int(spec["eval_seed"]), episodes, int(sidecar.get("eval_envs", 1))
    )
    env.close()
    return float(np.mean([episode_metrics(episode)["energy_per_m"] for episode in played]))


def table_page(table: dict) -> str:
    """The page a table of the spec is written to: its ``page``, else :data:`PAGE`."""
    return table.get("page", PAGE)


def figure_path(section: str, table: dict) -> Path:
    """Where a table's figure goes: ``curves/<section>.png`` beside its page."""
    return Path(table_page(table)).parent / "curves" / f"{section}.png"


def render(table: dict, root: Path = ROOT, section: str | None = None) -> str:
    """One table of the spec as Markdown: how it was made, its figure (with ``section``, its name),
    the runs and their curves, then a table per metric, one figure in each cell (so each fits a page)."""
    from rollbot_gym.training.callbacks import read_curve  # imports SB3: the "train" extra

    root = Path(root)
    metrics, steps = table["metrics"], table["steps"]
    unknown = sorted(set(metrics) - set(METRICS))
    if unknown:
        raise ValueError(f"unknown metrics {unknown}; known: {sorted(METRICS)}")
    zero = any("zero_action" in row for row in table["rows"])
    made = made_by(
        f"rollbot-gym curves table --readme {table_page(table)}",
        " from `baselines/curve_tables.yml`: each cell is the metric at the evaluation nearest the column's step "
        "(the mean over the run's evaluation episodes), — where the run had stopped or did not evaluate; runs are "
        "numbered as in the first table."
        + (" The zero action is the controller alone through the run's wrapper, on the same episodes." if zero else ""),
    )
    parts = [made, ""]
    if section is not None:
        figure = os.path.relpath(figure_path(section, table), Path(table_page(table)).parent)
        parts += [
            f"![success, RMS tracking and energy per metre against steps, a line per run]({figure})",
            "",
        ]
    curves = [read_curve(root / row["curve"]) for row in table["rows"]]
    key = [
        [str(i), row["label"], f"`{row['curve'].removeprefix('baselines/')}`"] for i, row in enumerate(table["rows"], 1)
    ]
    parts.append(markdown_table(["#", "run", "curve"], key))
    step_headers = [f"{steps_text(s)} steps" for s in steps]
    simulated: dict[str, float] = {}  # runs on the same env and episodes share one simulation
    for metric in metrics:
        rows = [[str(i), *(cell(curve, s, metric) for s in steps)] for i, curve in enumerate(curves, 1)]
        headers = ["#", *step_headers]
        if zero and metric == "energy_per_m":
            headers.insert(1, "zero action")
            for cells, row, curve in zip(rows, table["rows"], curves, strict=True):
                cells.insert(1, _zero_cell(row, int(curve["episodes"][0]), root, simulated))
        parts += ["", f"{METRICS[metric][2]}:", "", markdown_table(headers, rows)]
    return "\n".join(parts) + "\n"


def _zero_cell(row: dict, episodes: int, root: Path, simulated: dict[str, float]) -> str:
    spec = row.get("zero_action")
    if not spec:
        return "—"
    key = json.dumps([spec, episodes], sort_keys=True)
    if key not in simulated:
        simulated[key] = zero_action_energy(spec, episodes, root)
    return f"{simulated[key]:.2f}"


def plot_table(section: str, table: dict, root: Path = ROOT) -> Path:
    """The figure of a table: success, RMS tracking and energy per metre against steps, a line per
    run, numbered as the table's runs; written to :func:`figure_path` under ``root``."""
    from matplotlib.ticker import FuncFormatter, LogLocator

    from rollbot_gym.tools.plots import pyplot
    from rollbot_gym.training.callbacks import read_curve  # imports SB3: the "train" extra

    plt = pyplot()
    fig, axes = plt.subplots(1, len(FIGURE_PANELS), figsize=(3.6 * len(FIGURE_PANELS), 3.2))
    for i, row in enumerate(table["rows"], 1):
        curve = read_curve(Path(root) / row["curve"])
        for ax, (metric, (_, factor, _)) in zip(axes, FIGURE_PANELS.items(), strict=True):
            ax.plot(curve["timesteps"] / 1e6, curve[metric] * factor, lw=1.3, label=str(i))
    for ax, (label, _, log) in zip(axes, FIGURE_PANELS.values(), strict=True):
        ax.set(xlabel="environment steps (millions)", ylabel=label)
        if log:
            ax.set_yscale("log")
            plain = FuncFormatter(lambda value, _: f"{value:g}")  # 2, 5, 10 rather than 10^1
            ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
            ax.yaxis.set_major_formatter(plain)
            ax.yaxis.set_minor_formatter(plain)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 10), fontsize=8, title="run")
    return save_figure(fig, Path(root) / figure_path(section, table), "", legend_height=0.17)


def load_spec(path: Path = SPEC) -> dict[str, dict]:
    """The tables, by README section name."""
    import yaml  # in the "train" extra

    return yaml.safe_load(Path(path).read_text())


# -- figures -----------------------------------------------------------------------------------------------
# The energy panel's horizontal lines, one style each, in order.
REFERENCE_STYLES = [
    {"color": "k", "ls": "--"},
    {"color": "tab:red", "ls": "-."},
    {"color": "tab:purple", "ls": ":"},
    {"color": "tab:brown", "ls": "--"},
]
# Panel: column, axis label, factor, log scale.
PANELS = (
    ("return", "evaluation return", 1.0, False),
    ("success", "success rate (1 cm test)", 1.0, False),
    ("tracking_rms", "RMS tracking error (mm)", 1e3, True),
    ("energy_per_m", "energy per metre (J/m)", 1.0, True),
)


def save_figure(fig: Any, out: str | Path, title: str, legend_height: float) -> Path:
    """Title, lay out above a figure legend ``legend_height`` (of the height) tall, write ``out``, close."""
    from rollbot_gym.tools.plots import pyplot

    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, legend_height, 1, 1))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    pyplot().close(fig)
    return out


def plot(
    curves: Sequence[str | Path],
    labels: Sequence[str],
    out: str | Path,
    title: str = "",
    references: dict[str, float] | None = None,
) -> Path:
    """One figure of the four panels, a line per curve file; ``references`` (name -> J/m) are
    horizontal lines on the energy panel. Returns the image path."""
    from rollbot_gym.tools.plots import pyplot
    from rollbot_gym.training.callbacks import read_curve  # imports SB3: the "train" extra

    plt = pyplot()
    if len(labels) != len(curves):
        raise ValueError(f"{len(curves)} curves but {len(labels)} labels")
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.9))
    for path, label in zip(curves, labels, strict=True):
        curve = read_curve(path)
        steps = curve["timesteps"] / 1e6
        for ax, (column, _, factor, _) in zip(axes, PANELS, strict=True):
            ax.plot(steps, curve[column] * factor, lw=1.4, label=label)
    for (name, value), style in zip((references or {}).items(), REFERENCE_STYLES * 4, strict=False):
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


def default_labels(curves: Sequence[str | Path]) -> list[str]:
    """A curve file's legend label by default: its stem without ``_curve``."""
    return [Path(path).stem.removesuffix("_curve") for path in curves]


def evaluation_energy(
    spec: str, env_id: str, env_kwargs: dict, eval_seed: int, episodes: int, eval_envs: int = 1
) -> float:
    """Mean energy per metre (J/m) of policy ``spec`` on a run's evaluation episodes: the first reset
    of each of ``eval_envs`` envs seeded from ``eval_seed`` (the run's seed + 10000), the others not,
    as :class:`rollbot_gym.training.callbacks.MetricsEvalCallback` runs them."""
    env = gym.make(env_id, **env_kwargs)
    played = evaluation_episodes(env, load_policy(spec, env), eval_seed, episodes, eval_envs)
    env.close()
    return float(np.mean([episode_metrics(episode)["energy_per_m"] for episode in played]))
