"""Reproduce the controller experiments of the report's ch. 5 on the three robots.

- Constant moment (sec. 5.2.1, Figs. 5.2-5.4): the masses' centre held 10 mm from the shell centre
  along world +x (the script reads the shell's rotation to hold it; the controller itself never
  does); the centre's measured acceleration against the moment/inertia prediction
  4 m g d R / I_c.
- Straight line (sec. 5.2.2, Figs. 5.6-5.7): the line task, 1 m in 10 s plus the task's 3 s of
  settling, in several directions, with the COM-shift controller; maximum and final tracking
  error and the energy spent.

Prints a table, writes figures to outputs/ch5/ of the working directory (--out) and exits with
status 1 if a bar is missed (the bars apply to the improved tuning; the report tuning is
shown for comparison). --evaluate adds SB3's evaluate_policy on each robot's default task (random
lines) over fixed seeds. --readme FILE rewrites FILE's ch. 5 table (between the ch5-table markers;
it quotes the evaluation, so the evaluation runs too); tests/studies/test_numbers.py checks that
table.

    rollbot-gym ch5 [--evaluate] [--episodes 10] [--seed 0] [--out outputs/ch5] [--readme docs/results/controller.md]

--evaluate needs
Stable-Baselines3 (the train extra), the figures matplotlib (plots). The experiments themselves
are rollbot_gym.studies.ch5.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rollbot_gym.cli.common import command_parser
from rollbot_gym.studies import ch5, ch5_pages
from rollbot_gym.tools.plots import pyplot
from rollbot_gym.tools.readme import write_section


def parser() -> argparse.ArgumentParser:
    p = command_parser("ch5", __doc__)
    p.add_argument("--evaluate", action="store_true", help="also run evaluate_policy on the default task")
    p.add_argument(
        "--episodes",
        type=int,
        default=ch5.EPISODES,
        help="episodes of the evaluation on each robot and tuning (default %(default)s)",
    )
    p.add_argument("--seed", type=int, default=ch5.SEED, help="seed of the evaluation's episodes (default %(default)s)")
    p.add_argument("--out", type=Path, default=Path("outputs/ch5"), help="folder of the figures (default %(default)s)")
    p.add_argument(
        "--readme", type=Path, metavar="FILE", help="Markdown file whose ch. 5 table to rewrite (runs --evaluate)"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    pyplot()  # the figures need matplotlib (the plots extra): say so now, not after the runs
    args.out.mkdir(parents=True, exist_ok=True)

    moments = ch5.constant_moments()
    ch5_pages.moment_figures(moments, args.out)
    print(ch5_pages.moment_text(moments))
    print()
    lines = ch5.line_runs()
    ch5_pages.line_figures(lines, args.out)
    print(ch5_pages.line_text(lines))
    evaluation = {}
    if args.evaluate or args.readme:
        evaluation = ch5.evaluation(args.episodes, args.seed)
        print()
        print(ch5_pages.evaluation_text(evaluation, args.episodes, args.seed))
    if args.readme:
        write_section(
            args.readme,
            ch5_pages.README_SECTION,
            ch5_pages.readme_table(ch5.summaries(moments, lines, evaluation), args.episodes),
        )
        print(f"\nrewrote the ch. 5 table of {args.readme}")
    passed = ch5.passed(moments, lines)
    print()
    print(f"figures in {args.out}/; bars {'met' if passed else 'MISSED'}")
    return 0 if passed else 1


if __name__ == "__main__":
    raise SystemExit(main())
