"""Score policies on the same seeded episodes of every robot and task: table, CSV, JSON and figures.

    rollbot-gym benchmark --policies controller random --robots nominal --tasks line --seeds 0..4 \\
        --agents --out outputs/benchmark_quick     # a quick look: 5 lines, no agents
    rollbot-gym benchmark --seeds 0..19 --randomised-column --readme docs/results/benchmark.md \\
        --headline README.md    # the results page's tables and the README's headline numbers

(In Python it is rollbot_gym.studies.benchmark.benchmark, which returns the rows as data.)

Each policy is a spec: controller (the robot's defaults), controller:TUNING,BASES,FRACTION,FEEDFORWARD
(an empty or missing field takes its default, e.g. controller:adaptive,support,,target), random, ppo,
sac, sb3:path/to/agent.zip (with optional {robot} and {task} placeholders) or rllib:checkpoint. Each runs
one episode per seed on each robot and task, every episode from reset(seed=s): all policies face the
same goals, start orientations and, with --env-kwargs randomize=True, the same drawn robots. SB3
agents see observations normalised by their saved statistics and act deterministically. A policy
that cannot serve a robot and task (no agent file for it, an optional module absent) is listed as
not scored. --agents names agent .zip files and folders of them (each agent found by its sidecar),
by default the folder baselines/agents of the working directory where it exists; each is scored on
the env of its sidecar beside the --baselines policies. An agent file that cannot be used (not a
zip, a sidecar that does not read or names an unknown env ID, its statistics missing, ...) is
listed as not scored with one line that says why, and the command then exits with status 1. Agents
are pickles: score only agents you trust.

Beside them, on every env, the controller's analytic spring-base schedules (home, share, support,
support at 0.9) are scored where the robot has them (--no-schedules: not), and every row gets two
ratios: its energy per metre over the best schedule's that succeeds on the same env and episodes,
and each line episode's maximum tracking error over its tracking floor (the least any controller
can reach from that episode's first state). The env column is the registered ID and the arguments
that differ from the ID's own. The worst line stands beside each mean: the largest tracking error
and the most energy per metre of any one episode.

The seeds default to the benchmark's lines, 0..19, which are for scoring only: tune and check
controllers and schedules on the validation lines (rollbot_gym.seeds; rollbot-gym controller-targets).

Written to --out (default outputs/benchmark): table.md; agents.md (the agents table, where agents
were scored); results.csv (mean, std and max of every metric per row, and the ratios);
episodes.csv (one row per episode); results.json (all of it, with the settings); and, where
matplotlib is installed (the plots extra), trajectory_TASK.png (the centre's path over the
reference, first seed), energy_per_metre.png and pareto_ROBOT.png (energy per metre against RMS
tracking, every row a point, the schedules marked). --video N also writes
videos/POLICY_ROBOT_TASK_ENV_seedS.mp4 for the first N episodes of each row, as they were scored
(rendering needs an OpenGL backend: MUJOCO_GL=egl on a headless machine).

Each row is kept in OUT/kept_rows/ once scored. Ctrl-C stops the run with one line and exit
status 130, and the same command then resumes: the kept rows are read back instead of scored again
(delete the folder after changing the code). A run that completes writes its outputs and removes
the kept rows.

--readme FILE writes only when it is given (its sections are checked before the run): it rewrites
FILE's section "benchmark" (between the comments <!-- benchmark:start --> and <!-- benchmark:end -->)
with the tables (the scores, then the rest of each row), and the section "agents" with each agent's
training (from the sidecar), its scores against the benchmark's line targets, its reference
controller and the two ratios and, with --randomised-column, its success, RMS tracking, largest
error in % of the path and energy per metre, mean and worst line, under randomize=True (every agent
and its references scored once more on randomised robots, in the same run). --section NAME sends
the tables to another section instead (then the agents tables are not written).
--headline FILE rewrites FILE's section "headline" with a few rows of the run: on the recommended
robot (rollbot_gym/RollbotVSSLocking-v2, line task) its default controller, the best analytic
schedule and the best agent, and on the nominal robot its controller, each with energy per metre
over the nominal robot's controller on the same lines and settings; the run must have scored the
recommended robot's agents (or --env-ids with it) and the nominal robot's controller on the same
arguments (the shipped ppo_nominal_line beside it does).
"""

from __future__ import annotations

import importlib.util
import shlex
import sys
from pathlib import Path

from rollbot_gym import ROBOT_IDS
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import agents_folder, command_parser, parse_seeds
from rollbot_gym.seeds import BENCHMARK_SEEDS
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.studies.benchmark import Results, agent_files, benchmark
from rollbot_gym.studies.benchmark_files import write_outputs
from rollbot_gym.studies.benchmark_pages import agents_table, headline_table, report
from rollbot_gym.studies.benchmark_store import RowStore
from rollbot_gym.tools.interrupts import plain_interrupts
from rollbot_gym.tools.readme import read_section, write_section
from rollbot_gym.tools.tables import seed_text
from rollbot_gym.training import set_torch_threads
from rollbot_gym.training.hyperparams import parse_env_kwargs

README_SECTION = "benchmark"
AGENTS_SECTION = "agents"
HEADLINE_SECTION = "headline"
NAME = "benchmark"
KEPT_ROWS = "kept_rows"  # OUT's folder of the rows scored so far (studies.benchmark_store)


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument(
        "--policies",
        nargs="*",
        default=["controller", "random"],
        metavar="SPEC",
        help="policy specs scored on every robot and task of the grid (default: %(default)s)",
    )
    p.add_argument(
        "--agents",
        nargs="*",
        type=Path,
        metavar="PATH",
        help="agent .zip files with sidecars and folders of them, each agent scored on its own env "
        "(default: every agent under baselines/agents of the working directory, where it exists; "
        "give the flag alone for none)",
    )
    p.add_argument(
        "--baselines",
        nargs="*",
        default=["controller"],
        metavar="SPEC",
        help="policies scored beside the agents on each agent's env (default: %(default)s)",
    )
    p.add_argument(
        "--robots",
        nargs="+",
        default=list(ROBOT_IDS),
        choices=list(ROBOT_IDS),
        help="robots of the grid, each by its latest env ID (default: all)",
    )
    p.add_argument(
        "--env-ids",
        nargs="+",
        metavar="ID",
        help="registered env IDs of the grid instead of --robots' (e.g. rollbot_gym/RollbotVSSLocking-v2)",
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        default=list(TASKS),
        choices=list(TASKS),
        help="tasks of the grid; agents of other tasks are not scored (default: all)",
    )
    p.add_argument(
        "--seeds",
        nargs="+",
        default=[seed_text(BENCHMARK_SEEDS)],
        metavar="SEED",
        help=f"integers and inclusive ranges A..B, one episode each (default {seed_text(BENCHMARK_SEEDS)}: the "
        "benchmark's lines, for scoring only; tune on the validation lines, rollbot_gym.seeds.VALIDATION_SEEDS)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments for every env, e.g. energy_model=positive_work or randomize=True",
    )
    p.add_argument(
        "--no-schedules",
        action="store_true",
        help="do not score the analytic spring-base schedules beside the policies (the energy ratio "
        "is then over the schedules among --policies alone)",
    )
    p.add_argument(
        "--randomised-column",
        action="store_true",
        help="also score every agent and its references with randomize=True, for the agents table's randomised column",
    )
    p.add_argument("--out", default="outputs/benchmark", help="output folder (default %(default)s)")
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose benchmark section to rewrite")
    p.add_argument(
        "--section",
        default=README_SECTION,
        help=f"the --readme section the table goes to (default %(default)s; the agents table goes to "
        f"{AGENTS_SECTION!r} only with the default)",
    )
    p.add_argument(
        "--headline",
        type=Path,
        metavar="FILE",
        help=f"Markdown file whose {HEADLINE_SECTION!r} section to rewrite with the headline numbers "
        "(the recommended robot's controller, best schedule and best agent beside the nominal "
        "robot's controller)",
    )
    p.add_argument(
        "--video",
        type=int,
        default=0,
        metavar="N",
        help="also record the first N episodes of each row to OUT/videos (default %(default)s)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        metavar="N",
        help="torch threads for SB3 agents (default %(default)s: one observation at a time gains "
        "nothing from more, and on a busy machine extra threads cost about 10 times)",
    )
    return p


def _error(message: str) -> None:
    print(f"rollbot-gym {NAME}: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    try:
        seeds, env_kwargs = parse_seeds(args.seeds), parse_env_kwargs(args.env_kwargs)
        policies = [PolicySpec.parse(spec) for spec in args.policies]  # parsed once, to the scored episode
        baselines = [PolicySpec.parse(spec) for spec in args.baselines]
        folder = agents_folder()
        agents = agent_files(args.agents if args.agents is not None else [folder] if folder else [])
        for page, section in ((args.readme, args.section), (args.headline, HEADLINE_SECTION)):
            if page is not None:  # before the run, not after it
                read_section(page, section)
    except (ValueError, OSError) as exc:
        _error(str(exc))
        return 2
    set_torch_threads(args.torch_threads)
    out = Path(args.out)
    store = RowStore(out / KEPT_ROWS)
    if len(store):
        print(f"resuming: the rows an earlier run scored ({len(store)}) are kept in {store.folder}", file=sys.stderr)
    try:
        with plain_interrupts():
            results = _score(args, policies, baselines, agents, seeds, env_kwargs, out)
    except KeyboardInterrupt:
        _error(
            f"interrupted; the rows scored so far ({len(store)}) are kept in {store.folder}: the same command resumes"
        )
        return 130
    command = shlex.join(["rollbot-gym", "benchmark", *argv])
    figures = importlib.util.find_spec("matplotlib") is not None
    if results and not figures:
        print("no figures: matplotlib is not installed (pip install 'rollbot-gym[plots]')", file=sys.stderr)
    write_outputs(results, out, command, figures=figures)
    store.clear()  # the run is whole: its outputs hold every row

    section = report(results, command)
    if args.readme:
        write_section(args.readme, args.section, section)
        if (agents or results.unscored) and args.section == README_SECTION:
            write_section(args.readme, AGENTS_SECTION, agents_table(results))
    print(section)
    failed = bool(results.unscored)
    if args.headline:
        try:
            write_section(args.headline, HEADLINE_SECTION, headline_table(results, command))
        except ValueError as exc:
            _error(f"--headline: {exc}")
            failed = True
    for unscored in results.unscored:
        _error(unscored.message)
    return 1 if failed else 0


def _score(args, policies, baselines, agents, seeds, env_kwargs, out: Path) -> Results:
    return benchmark(
        policies,
        robots=args.robots,
        env_ids=args.env_ids,
        tasks=args.tasks,
        seeds=seeds,
        env_kwargs=env_kwargs,
        agents=agents,
        agent_robots=None if args.env_ids else args.robots,
        agent_tasks=args.tasks,
        baselines=baselines,
        schedules=not args.no_schedules,
        randomised=args.randomised_column,
        videos=args.video,
        video_dir=out / "videos",
        progress=lambda line: print(line, file=sys.stderr),
        keep=out / KEPT_ROWS,
    )


if __name__ == "__main__":
    sys.exit(main())
