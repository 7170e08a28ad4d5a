"""The benchmark's pages: the Markdown tables of ``docs/results/benchmark.md`` (:func:`report`, the
benchmark section; :func:`agents_table`, the agents section) and the README's headline
(:func:`headline_table`), each a function of the rows of :func:`rollbot_gym.studies.benchmark.benchmark`
alone, written by :func:`rollbot_gym.tools.tables.markdown_table`."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import rollbot_gym
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.studies.benchmark import HOME_SCHEDULE, Results, Row, Skipped, Unscored, env_key, success_target
from rollbot_gym.studies.benchmark_targets import nominal_controller, reference_row, targets_met
from rollbot_gym.tools.tables import made_by, seed_text
from rollbot_gym.tools.tables import markdown_table as markdown

ENERGY_HEADER = "energy/m ÷ best schedule's energy/m"
FLOOR_HEADER = "tracking max ÷ tracking floor (mean / max)"
WORST_ENERGY_HEADER = "energy/m, worst line (J/m)"
# Table columns: header, metric, statistic ("mean±std", "mean" or "max"), factor, decimals. The
# scores, with the worst line beside the mean (a mean hides one line that spends five times the
# others), then the rest of each row in a second table, so that each fits a page.
SCORE_COLUMNS = (
    ("success", "success", "mean", 1.0, 2),
    ("tracking RMS (mm)", "tracking_rms", "mean±std", 1e3, 2),
    ("tracking max, worst line (% of path)", "tracking_max_path", "max", 100.0, 3),
    ("energy/m (J/m)", "energy_per_m", "mean±std", 1.0, 2),
    (WORST_ENERGY_HEADER, "energy_per_m", "max", 1.0, 2),
)
DETAIL_COLUMNS = (
    ("tracking max (mm)", "tracking_max", "max", 1e3, 2),
    ("distance (m)", "distance", "mean", 1.0, 2),
    ("positive work/m (J/m)", "work_positive_per_m", "mean", 1.0, 2),
    ("Joule loss/m (J/m)", "joule_loss_per_m", "mean", 1.0, 2),
    ("peak force (N)", "peak_force", "max", 1.0, 1),
    ("CoT", "cost_of_transport", "mean", 1.0, 3),
    ("return", "return", "mean±std", 1.0, 1),
)
COLUMNS = SCORE_COLUMNS + DETAIL_COLUMNS
AGENT_HEADERS = ["agent", "from scratch", "steps", "wall time", "success", "RMS tracking", "energy/m", "targets"]
REFERENCE_HEADERS = [
    "agent",
    "reference",
    "its energy/m",
    "energy target (× the reference)",
    ENERGY_HEADER,
    FLOOR_HEADER,
]
RANDOMISED_HEADERS = [
    "agent",
    "success",
    "RMS tracking",
    "tracking max, worst line",
    "energy/m",
    "energy/m, worst line",
]


def _cell(summary: dict[str, dict[str, float]], metric: str, statistic: str, factor: float, decimals: int) -> str:
    values = summary[metric]
    if statistic == "mean±std":
        mean, std = values["mean"] * factor, values["std"] * factor
        return "n/a" if math.isnan(mean) else f"{mean:.{decimals}f} ± {std:.{decimals}f}"
    value = values[statistic] * factor
    return "n/a" if math.isnan(value) else f"{value:.{decimals}f}"


def energy_cell(row: Row) -> str:
    """``1.95 (support 0.9)``: the row's energy ratio and the best schedule; ``n/a`` where none succeeded."""
    if not math.isfinite(row.energy_vs_best):
        return "n/a"
    return f"{row.energy_vs_best:.2f} ({row.best_schedule.schedule_name if row.best_schedule else ''})"


def floor_cell(row: Row) -> str:
    """``2.41 / 3.60``: the mean and the largest of the episodes' tracking max over their floor."""
    stats = row.summary.get("tracking_max_floor", {"mean": math.nan, "max": math.nan})
    if not math.isfinite(stats["mean"]):
        return "n/a"
    return f"{stats['mean']:.2f} / {stats['max']:.2f}"


def table_headers() -> list[str]:
    """The scores table's headers, in order (the details table's: :func:`detail_headers`)."""
    return ["policy", *(column[0] for column in SCORE_COLUMNS), ENERGY_HEADER, FLOOR_HEADER]


def detail_headers() -> list[str]:
    return ["policy", *(column[0] for column in DETAIL_COLUMNS)]


def policy_cell(row: Row) -> str:
    """The table's policy name, and for a controller named without its settings what it ran:
    ``controller (adaptive, support)``."""
    settings, spec = row.controller, str(row.spec)
    if not settings or row.policy != spec or "," in spec:
        return row.policy
    return f"{row.policy} ({settings['tuning']}, {settings['spring_bases']})"


CAPTION = re.compile(r"^`(?P<env>[^`]+)` \((?P<robot>\w+) robot, (?P<task>\w+) task\):$")


def caption(row: Row) -> str:
    """The line above an env's tables, which names what its rows share: `env` (robot, task)."""
    return f"`{row.env}` ({row.robot} robot, {row.task} task):"


def markdown_table(rows: Sequence[Row]) -> str:
    """The scores and the rest of each row, a pair of tables per env and task (:func:`caption` above
    them), so that each fits a page: policy, :data:`SCORE_COLUMNS` and the two ratios; policy and
    :data:`DETAIL_COLUMNS`."""
    groups: dict[tuple[str, str, str], list[Row]] = {}
    for r in rows:
        groups.setdefault((r.env, r.robot, r.task), []).append(r)
    parts = []
    for group in groups.values():
        scores = [[f"`{policy_cell(r)}`", *_cells(r, SCORE_COLUMNS), energy_cell(r), floor_cell(r)] for r in group]
        details = [[f"`{policy_cell(r)}`", *_cells(r, DETAIL_COLUMNS)] for r in group]
        parts += [caption(group[0]), "", markdown(table_headers(), scores), "", markdown(detail_headers(), details), ""]
    return "\n".join(parts).rstrip("\n")


def _cells(r: Row, columns: Sequence[tuple[str, str, str, float, int]]) -> list[str]:
    return [_cell(r.summary, *column[1:]) for column in columns]


def skipped_lines(skipped: Sequence[Skipped]) -> list[str]:
    """One line per policy that was not scored somewhere, with where and the first reason."""
    by_policy: dict[str, list[Skipped]] = {}
    for s in skipped:
        by_policy.setdefault(s.policy, []).append(s)
    lines = []
    for policy, items in by_policy.items():
        reasons = {s.reason for s in items}
        why = items[0].reason if len(reasons) == 1 else f"{items[0].reason} (and the like for the others)"
        lines.append(f"- `{policy}` on {', '.join(f'{s.robot}/{s.task}' for s in items)}: {why}")
    return lines


def unscored_lines(unscored: Sequence[Unscored]) -> list[str]:
    """One line per agent file that could not be used: its path and what is wrong."""
    return [f"- `{u.agent}`: {u.reason}" for u in unscored]


def report(results: Results, command: str) -> str:
    """The Markdown section: how it was made, the table, what was not scored."""
    seeds = results.settings.get("seeds") or (results[0].seeds if results else [])
    energy_model = results.settings.get("energy_model", "default")
    lines = [
        made_by(
            command,
            f": {len(seeds)} episodes per row (seeds {seed_text(seeds) if seeds else 'none'}), the "
            f"same for every policy; energy model `{energy_model}`. Mean over episodes (± standard deviation); the "
            "worst line's columns, tracking max and peak force are the largest over all episodes. Each env's rows "
            "come in two tables under its name: the registered ID and the arguments that differ from its own. "
            "Energy/m ÷ best schedule's: over the least energy per "
            "metre of the controller's analytic spring-base schedules that succeed on the same env and episodes "
            "(named in brackets). Tracking max ÷ tracking floor: each line episode's maximum error over the least "
            "any controller can reach from its first state (mean / largest over the episodes).",
        ),
        "",
        markdown_table(results) if results else "(no policy could be scored)",
    ]
    if results.skipped:
        lines += ["", "Not scored:", *skipped_lines(results.skipped)]
    if results.unscored:
        lines += ["", "Agent files not scored:", *unscored_lines(results.unscored)]
    return "\n".join(lines) + "\n"


def agents_table(results: Results, controller: str | PolicySpec = HOME_SCHEDULE) -> str:
    """The agents section: a table of each agent's sidecar training (steps, wall time, from scratch or
    not), its scores and its targets; one of its reference controller on the same env and episodes
    and the two ratios; and, where the run scored it (``randomised``), one of its scores under
    ``randomize=True``, the worst line beside the mean."""
    scores, references, randomised = [], [], []
    for r in results:
        if not r.agent or r.randomised_pass or r.sidecar is None:
            continue
        name = f"`{Path(r.agent).stem}`"
        base, ratio, whose = reference_row(results, r, controller)
        scratch = bool(r.sidecar["from_scratch"])
        scores.append(
            [
                name,
                "yes" if scratch else "no",
                f"{r.sidecar['timesteps'] / 1e6:.1f} M",
                f"{r.sidecar['wall_time_s'] / 60:.0f} min",
                f"{r.mean('success'):.0%}",
                f"{r.mean('tracking_rms') * 1e3:.2f} mm",
                f"{r.mean('energy_per_m'):.2f} J/m",
                targets_met(r.task, r.summary, base.summary, ratio) if scratch and base else "n/a",
            ]
        )
        references.append(
            [name, whose or "none found", f"{base.mean('energy_per_m'):.2f} J/m" if base else "n/a"]
            + [f"{ratio:g} x", energy_cell(r), floor_cell(r)]
        )
        mine = next((o for o in results if o.agent == r.agent and o.env_kwargs.get("randomize")), None)
        if mine is not None:
            randomised.append(
                [
                    name,
                    f"{mine.mean('success'):.0%}",
                    f"{mine.mean('tracking_rms') * 1e3:.2f} mm",
                    f"{mine.summary['tracking_max_path']['max'] * 100:.3f} %",
                    f"{mine.mean('energy_per_m'):.2f} J/m",
                    f"{mine.summary['energy_per_m']['max']:.2f} J/m",
                ]
            )
    lines = [
        markdown(AGENT_HEADERS, scores),
        "",
        "Each agent's reference controller, on the same env and episodes, and the two ratios:",
        "",
        markdown(REFERENCE_HEADERS, references),
    ]
    if randomised:
        lines += ["", "The same agents on randomised robots (`randomize=True`), in the same run:", ""]
        lines.append(markdown(RANDOMISED_HEADERS, randomised))
    if results.unscored:
        lines += ["", "Not scored:", *unscored_lines(results.unscored)]
    return "\n".join(lines) + "\n"


def headline_table(results: Sequence[Row], command: str | None = None) -> str:
    """The README's headline numbers, from a benchmark run that scored the agents of the recommended
    robot (:data:`rollbot_gym.RECOMMENDED_ID`) and the nominal robot's controller on the same line
    episodes and arguments: on the recommended robot its default controller, the best analytic
    schedule and the best agent (the least energy per metre among those that reach the success
    target, else among all), and on the nominal robot its controller; each with energy per metre,
    that over the nominal robot's controller on the same lines and settings, RMS tracking and
    success. Raises ``ValueError`` naming what the run lacks."""
    line = [r for r in results if r.task == "line" and not r.randomised_pass]
    recommended = [r for r in line if r.env_id == rollbot_gym.RECOMMENDED_ID]
    agents = [r for r in recommended if r.agent]
    best_agent = min(
        agents, key=lambda r: (r.mean("success") < success_target(r.task), r.mean("energy_per_m")), default=None
    )
    if not recommended:
        raise ValueError(f"no line rows on {rollbot_gym.RECOMMENDED_ID}: score its agents, or give it in --env-ids")
    key = env_key((best_agent or recommended[0]).env_id, (best_agent or recommended[0]).env_kwargs)
    group = [r for r in recommended if env_key(r.env_id, r.env_kwargs) == key]
    controller = next((r for r in group if str(r.spec) == "controller"), None)
    best = next((r for r in group if r.schedule and r.schedule == r.best_schedule), None)
    nominal = nominal_controller(line, group[0])
    if nominal is None:
        raise ValueError(f"no row of the nominal robot's controller on the seeds and arguments of {group[0].env}")
    entries: list[tuple[str, Row]] = []
    for name, row in (
        ("its default controller", controller),
        ("the best analytic schedule", best),
        ("the best agent", best_agent),
        ("its controller: the ratio's denominator", nominal),
    ):
        if row is None:
            continue
        if any(other is row for _, other in entries):  # the controller is the best schedule: one row, both names
            entries = [(f"{label}, {name}" if other is row else label, other) for label, other in entries]
        else:
            entries.append((name, row))
    seeds = group[0].seeds
    made = made_by(command, ": ") if command else ""
    headers = [
        "robot",
        "what",
        "policy",
        "energy/m (J/m)",
        f"× the nominal robot's controller on the same {len(seeds)} line{'s' * (len(seeds) != 1)}",
        "tracking RMS (mm)",
        "success",
    ]
    cells = [
        [
            "nominal" if row is nominal else "recommended",
            name,
            f"`{policy_cell(row)}`",
            f"{row.mean('energy_per_m'):.2f}",
            f"{row.mean('energy_per_m') / nominal.mean('energy_per_m'):.3f}",
            f"{row.mean('tracking_rms') * 1e3:.2f}",
            f"{row.mean('success'):.0%}",
        ]
        for name, row in entries
    ]
    lines = [
        f"{made}the line task, seeds {seed_text(seeds)}, every row on the same episodes and env arguments "
        f"({group[0].env}; the nominal robot: {nominal.env}). Energy per metre and RMS tracking are means over "
        "the episodes, success the share of them that passed the task's test.",
        "",
        markdown(headers, cells),
    ]
    return "\n".join(lines) + "\n"
