"""Tables of training runs read off their committed learning curves.

    rollbot-gym curves table                                   # print every table
    rollbot-gym curves table --readme baselines/README.md      # rewrite their sections

(``python scripts/curve_table.py`` in a checkout is the same command.) It prints the tables and
writes only with ``--readme``; the spec and the curves it names are read from the working directory
(the repository's root, whose ``baselines/`` holds them).

A training result is a learning curve: ``scripts/train.py`` writes the means over the same seeded
evaluation episodes at every evaluation (``<run>/eval/metrics.csv``, committed beside a run as
``<stem>_curve.csv``). Which runs go into which table, and at which steps, is
``baselines/curve_tables.yml``; this script only reads the curves, so a table can be rewritten
(and ``tests/studies/test_numbers.py`` can check it) without training anything. Each cell is the evaluation
nearest the column's step, within 5 % of it, or "—" where the run had no evaluation there.

A residual run is judged against its zero action, the controller alone through the same wrapper:
a row with ``zero_action`` (a sidecar, wrapper overrides and the evaluation seed) gets that column,
simulated here on the evaluation episodes the callback drew (the first reset seeded, the rest
continuing its stream).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from rollbot_gym.training.callbacks import read_curve
from rollbot_gym.training.metrics import episode_metrics, evaluation_episodes
from rollbot_gym.training.policies import agent_env, apply_wrappers, read_sidecar, sidecar_wrappers
from rollbot_gym.tools.readme import write_section

ROOT = Path()  # the working directory: the spec's paths are relative to it
SPEC = Path("baselines/curve_tables.yml")
COMMAND = "python scripts/curve_table.py --readme baselines/README.md"
STEP_TOLERANCE = 0.05  # an evaluation this close (relative) to a column's step stands for it


def _significant(value: float, digits: int = 2) -> str:
    """``value`` to ``digits`` significant figures, without an exponent (130, 64, 3.3)."""
    return f"{float(f'{value:.{digits}g}'):g}"


def _rms(metres: float) -> str:
    return f"{_significant(metres)} m" if metres >= 1.0 else f"{_significant(metres * 1e3)} mm"


# Metric: column of the curve, the header's name, how a value is written.
METRICS = {
    "success": ("success", lambda v: f"{100 * v:.0f} %"),
    "tracking_rms": ("RMS", _rms),
    "energy_per_m": ("J/m", lambda v: f"{v:.2f}"),
}


def _steps(step: int) -> str:
    return f"{step / 1e6:g} M" if step >= 1_000_000 else f"{step / 1e3:g} k"


def cell(curve: dict[str, np.ndarray], step: int, metrics: list[str]) -> str:
    """The metrics at the evaluation nearest ``step``, joined by " / "; "—" if none is near."""
    nearest = int(np.argmin(np.abs(curve["timesteps"] - step)))
    if abs(curve["timesteps"][nearest] - step) > STEP_TOLERANCE * step:
        return "—"
    return " / ".join(METRICS[m][1](curve[m][nearest]) for m in metrics)


def zero_action_energy(spec: dict, episodes: int, root: Path = ROOT) -> float:
    """Mean energy per metre (J/m) of ``episodes`` zero-action episodes of the run's wrapped env:
    ``spec`` names its ``sidecar``, ``wrapper_kwargs`` overriding the sidecar's, and ``eval_seed``
    (the episodes are those of the sidecar's ``eval_envs``, one env where it has none)."""
    sidecar = read_sidecar(root / spec["sidecar"])
    overrides = spec.get("wrapper_kwargs") or {}
    entries = [(cls, {**kwargs, **overrides}) for cls, kwargs in sidecar_wrappers(sidecar["wrapper"])]
    env = apply_wrappers(agent_env(sidecar), entries)
    played = evaluation_episodes(env, ZeroAction(env.action_space), int(spec["eval_seed"]), episodes,
                                 int(sidecar.get("eval_envs", 1)))
    env.close()
    return float(np.mean([episode_metrics(episode)["energy_per_m"] for episode in played]))


class ZeroAction:
    """The policy that always answers the zero action (through a residual wrapper: the controller alone)."""

    def __init__(self, space):
        self.action = np.zeros(space.shape, dtype=space.dtype)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action, state


def render(table: dict, root: Path = ROOT) -> str:
    """One table of the spec as Markdown, with the line that says how it was made."""
    metrics, steps = table["metrics"], table["steps"]
    unknown = sorted(set(metrics) - set(METRICS))
    if unknown:
        raise ValueError(f"unknown metrics {unknown}; known: {sorted(METRICS)}")
    what = " / ".join(METRICS[m][0] for m in metrics)
    zero = any("zero_action" in row for row in table["rows"])
    lines = [
        f"Made by `{COMMAND}` from `baselines/curve_tables.yml`: each cell is {what} at the "
        "evaluation nearest the column's step (the mean over the run's evaluation episodes), "
        "— where the run had stopped or did not evaluate."
        + (" The zero action is the controller alone through the run's wrapper, on the same episodes." if zero else ""),
        "",
        "| run | curve |" + (" zero action |" if zero else "") + "".join(f" {_steps(s)} steps |" for s in steps),
        "|---|---|" + "---|" * (len(steps) + zero),
    ]
    simulated: dict[str, float] = {}  # runs on the same env and episodes share one simulation
    for row in table["rows"]:
        curve = read_curve(root / row["curve"])
        cells = [cell(curve, s, metrics) for s in steps]
        if zero:
            spec, episodes = row.get("zero_action"), int(curve["episodes"][0])
            if spec:
                key = json.dumps([spec, episodes], sort_keys=True)
                if key not in simulated:
                    simulated[key] = zero_action_energy(spec, episodes, root)
            cells.insert(0, f"{simulated[key]:.2f} J/m" if spec else "—")
        lines.append(f"| {row['label']} | `{row['curve'].removeprefix('baselines/')}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def load_spec(path: Path = SPEC) -> dict[str, dict]:
    """The tables, by README section name."""
    return yaml.safe_load(path.read_text())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="rollbot-gym curves table", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spec", type=Path, default=SPEC, help="the tables' YAML file (default %(default)s)")
    p.add_argument("--root", type=Path, default=ROOT,
                   help="the folder the spec's paths are relative to (default: the working directory)")
    p.add_argument("--readme", type=Path, help="rewrite each table's section of this Markdown file")
    args = p.parse_args(argv)
    for name, table in load_spec(args.spec).items():
        text = render(table, args.root)
        print(f"## {name}\n{text}")
        if args.readme:
            write_section(args.readme, name, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
