"""The tables of training runs and the learning-curve figures, from committed curves.

    rollbot-gym curves table                                   # print every table
    rollbot-gym curves table --readme docs/results/learning.md  # rewrite their sections
    rollbot-gym curves plot baselines/agents/ppo_nominal_line_curve.csv \\
        --out baselines/curves/ppo_nominal_line.png

A training result is a learning curve: rollbot-gym train writes the means over the same seeded
evaluation episodes at every evaluation (RUN/eval/metrics.csv, committed beside a run as
STEM_curve.csv). "table" prints the tables that baselines/curve_tables.yml lists, read off those
curves, and rewrites their sections of a Markdown file only with --readme. "plot" draws curve files into the one
image --out names. 'rollbot-gym curves PART --help' says what each takes. In Python:
rollbot_gym.studies.curves.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.cli.common import command_parser, env_ids_text
from rollbot_gym.studies.curves import (
    ROOT,
    SPEC,
    default_labels,
    evaluation_energy,
    load_spec,
    plot,
    plot_table,
    render,
)
from rollbot_gym.tools.readme import markers, write_section
from rollbot_gym.training.hyperparams import parse_env_kwargs

TABLE_DOC = """Tables of training runs read off their committed learning curves.

    rollbot-gym curves table                                   # print every table
    rollbot-gym curves table --readme docs/results/learning.md  # rewrite the sections it holds
    rollbot-gym curves table --readme docs/results/optimum.md   # and those of the optimum study

It prints the tables and writes only with --readme (a table's spec names the page it goes to): each
section then gets its tables (the runs and their curves, then a table per metric) and its figure,
curves/SECTION.png beside the page (success, RMS tracking and energy per metre against steps, a
line per run; matplotlib is the plots extra);
the spec and the curves it names are read from the working directory (the repository's root,
whose baselines/ holds them) or --root.

Which runs go into which table, and at which steps, is baselines/curve_tables.yml; this only reads
the curves, so a table can be rewritten (and tests/studies/test_numbers.py can check it) without
training anything. Each cell is the evaluation nearest the column's step, within 5 % of it, or "—"
where the run had no evaluation there. A residual run is judged against its zero action, the
controller alone through the same wrapper: a row with zero_action (a sidecar, wrapper overrides
and the evaluation seed) gets that column, simulated here on the evaluation episodes the training
run drew (the first reset seeded, the rest continuing its stream).
"""

PLOT_DOC = """Learning curves of trained agents: return, success, tracking error and energy per metre against steps.

    rollbot-gym curves plot baselines/agents/ppo_nominal_line_curve.csv --out baselines/curves/ppo_nominal_line.png
    rollbot-gym curves plot baselines/runs/bench_learning/ppo_nominal_line/seed*/ppo_nominal_line_curve.csv \\
        --labels "seed 1000" "seed 2000" "seed 3000" --out outputs/ppo_nominal_line_seeds.png

Each CSV is an evaluation log of rollbot-gym train (RUN/eval/metrics.csv, copied beside an exported
agent as STEM_curve.csv): the means over the same seeded evaluation episodes at every evaluation.
Several CSVs go into one figure, one line each, e.g. the training seeds of one agent.
--reference NAME=VALUE draws a horizontal line on the energy panel (e.g. the controller's energy
per metre on the same robot); --reference-policy NAME=SPEC draws one for a policy (a benchmark
spec, e.g. an analytic schedule) simulated on the curves' own evaluation episodes: --env-id with
--env-kwargs, the first reset seeded --eval-seed (the run's seed + 10000) and the next
--episodes - 1 not, as the training run's evaluation plays them (--eval-envs for a run trained
with several evaluation envs). Writes the one image --out names (matplotlib is the plots extra).
"""


def table_parser():
    p = command_parser("curves table", TABLE_DOC)
    p.add_argument("--spec", type=Path, default=SPEC, help="the tables' YAML file (default %(default)s)")
    p.add_argument(
        "--root",
        type=Path,
        default=ROOT,
        help="the folder the spec's paths are relative to (default: the working directory)",
    )
    p.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help="rewrite the sections of this Markdown file that hold a table (each table's spec names its page)",
    )
    return p


def plot_parser():
    p = command_parser("curves plot", PLOT_DOC)
    p.add_argument("curves", nargs="+", type=Path, help="metrics.csv or STEM_curve.csv files")
    p.add_argument("--labels", nargs="+", help="one legend label per file (default: the file stems)")
    p.add_argument("--title", default="", help="the figure's title (default none)")
    p.add_argument(
        "--reference", nargs="*", default=[], metavar="NAME=J_PER_M", help="horizontal lines on the energy panel"
    )
    p.add_argument(
        "--reference-policy",
        nargs="*",
        default=[],
        metavar="NAME=SPEC",
        help="horizontal lines on the energy panel: policies simulated on the evaluation episodes",
    )
    p.add_argument("--env-id", metavar="ID", help=f"the runs' env ID, for --reference-policy: {env_ids_text()}")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="the runs' env kwargs")
    p.add_argument("--eval-seed", type=int, default=11000, help="the runs' evaluation seed (default %(default)s)")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default %(default)s)")
    p.add_argument("--eval-envs", type=int, default=1, help="the runs' --eval-envs (default %(default)s)")
    p.add_argument("--out", type=Path, required=True, help="image file to write")
    return p


def parser():
    p = command_parser("curves", __doc__)
    p.add_argument("part", choices=PARTS, help="table or plot ('rollbot-gym curves PART --help')")
    p.add_argument("arguments", nargs=argparse.REMAINDER, help="the part's own arguments")
    return p


def _error(part: str, message: str) -> int:
    print(f"rollbot-gym curves {part}: {message}", file=sys.stderr)
    return 2


def table_main(argv: list[str] | None = None) -> int:
    args = table_parser().parse_args(argv)
    try:
        tables = load_spec(args.spec)
    except OSError as exc:
        return _error("table", f"--spec {args.spec}: {exc.strerror or exc}")
    for name, table in tables.items():
        try:
            text = render(table, args.root, name)
        except (AgentFileError, OSError) as exc:  # a curve or a zero action's sidecar that does not read
            print(f"rollbot-gym curves table: section {name!r}: {exc}", file=sys.stderr)
            return 1
        print(f"## {name}\n{text}")
        if args.readme and markers(name)[0] in args.readme.read_text():  # the tables this page holds
            print(f"wrote {plot_table(name, table, args.root)}", file=sys.stderr)
            write_section(args.readme, name, text)
    return 0


def _pairs(items: list[str], flag: str, value: str, split) -> list[tuple[str, str]]:
    pairs = []
    for item in items:
        name, sep, rest = split(item)
        if not sep:
            raise ValueError(f"{flag} takes NAME={value}, got {item!r}")
        pairs.append((name, rest))
    return pairs


def plot_main(argv: list[str] | None = None) -> int:
    args = plot_parser().parse_args(argv)
    labels = args.labels or default_labels(args.curves)
    try:
        if len(labels) != len(args.curves):
            raise ValueError(f"{len(args.curves)} curves but {len(labels)} labels")
        references = {
            name: float(value)
            for name, value in _pairs(args.reference, "--reference", "VALUE", lambda item: item.rpartition("="))
        }
        policies = _pairs(args.reference_policy, "--reference-policy", "SPEC", lambda item: item.partition("="))
        if policies and not args.env_id:
            raise ValueError("--reference-policy needs --env-id (and the runs' --env-kwargs)")
        env_kwargs = parse_env_kwargs(args.env_kwargs)
    except ValueError as exc:
        return _error("plot", str(exc))
    for name, spec in policies:
        try:
            references[name] = evaluation_energy(
                spec, args.env_id, env_kwargs, args.eval_seed, args.episodes, args.eval_envs
            )
        except (AgentFileError, PolicyUnavailable) as exc:
            print(f"rollbot-gym curves plot: {exc}", file=sys.stderr)
            return 1
        print(f"{name}: {references[name]:.2f} J/m on the evaluation episodes")
    print(plot(args.curves, labels, args.out, args.title, references))
    return 0


PARTS = {"table": table_main, "plot": plot_main}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv[:1])
    return PARTS[args.part](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
