"""The energy study with the COM-shift controller: springs, stiffness, base drives and speed (report ch. 1, 6).

On the ``line`` task (1 m, rest to rest), at several travel times, each robot follows the same
lines with :class:`~rollbot_gym.control.controllers.ComShiftController`:

- ``nominal``: no springs;
- ``spring``: fixed springs in parallel over a stiffness sweep (rest length at home, Table 4.2);
- ``vss home``: the VSS robot with its bases held at home (the report's scheme), same sweep;
- ``vss share``: the VSS robot whose bases split each spoke's load between its two motors;
- ``vss support``: the VSS robot whose springs carry each spoke's whole load.

Neither the energy model nor the base drive changes the physics, so each variant runs once and
the forces and speeds of every physics step are charged afterwards under every energy model
(:data:`~rollbot_gym.sim.energy.ENERGY_MODELS`) and, on the VSS robot, both base drives
(:data:`~rollbot_gym.sim.energy.BASE_DRIVES`; without driven bases the two are the same). Measured per
metre of the centre's path: those energies; where the electrical joules go (copper loss of the
direct-drive motors, the rest of the mass motors' draw, the rest of the base drives'); what the
springs store and give back (each spring's energy, summed over control steps where it rises and
where it falls); and the worst tracking error.

The scheme (schedule and base drive) that spends the least over the travel times, tracking within
1 % of the path, is then checked against the controller on the nominal robot on the random lines
of the line task from ``--target-seeds`` (seeds no tuning used), at each ``--target-stiffness``,
with the robots' nominal parameters and with domain randomisation. The recommended stiffness is
the one that spends the least under randomisation, among those that track within 1 % with nominal
parameters: a robot's true stiffness is never the one its servo assumes.

Writes Markdown tables (stdout), ``energy_study.csv``, ``target_check.csv``, ``energy_study.png``
(electrical energy per metre against stiffness, one panel per travel time) and
``energy_breakdown.png`` (stacked bars of where the joules go, and the springs' store and release)
under ``--out``. ``--readme FILE`` rewrites FILE's three tables (between the ``energy-per-metre``,
``energy-breakdown`` and ``energy-target-check`` markers) with the variants of :data:`README_COLUMNS`
and :data:`README_BREAKDOWN` that the run measured.

    rollbot-gym energy-study [--quick] [--durations 7 10 15 20] [--stiffness 7.5 50 ...] [--readme FILE]
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import rollbot_gym  # noqa: F401  (registers the environments)
from rollbot_gym.model import analytic
from rollbot_gym.control.controllers import SPRING_FEEDFORWARDS, TUNINGS, ComShiftController
from rollbot_gym.sim.energy import BASE_DRIVES, BASE_EFFICIENCY, ENERGY_MODELS, EnergyMeter
from rollbot_gym.training.metrics import episode_metrics, path_length, run_episode
from rollbot_gym.tools.readme import write_section

IDS = {"nominal": "rollbot_gym/RollbotNominal-v1", "spring": "rollbot_gym/RollbotSpring-v1", "vss": "rollbot_gym/RollbotVSS-v1"}
DIRECTIONS = (90.0, 210.0, 330.0)  # degrees: three headings 120 degrees apart, the same for every variant
LENGTH = 1.0  # m
SCHEDULES = {"vss home": "home", "vss share": "share", "vss support": "support"}
PARTS = ("copper", "mass_motion", "base_drive")  # where the electrical joules go
PART_LABELS = {"copper": "copper loss (holding)", "mass_motion": "mass motors, rest", "base_drive": "base drives, rest"}
MAX_ERROR = 0.01  # of the path: the tracking bound

Pick = tuple[str, float, str]
"""A variant's label, its stiffness (N/m) and a base drive: one column or row of a README table."""

# The README's three tables (their sections' names), and what they show of the sweep: the columns of
# the energy-per-metre table and the rows of the breakdown.
PER_METRE_SECTION, BREAKDOWN_SECTION, TARGET_SECTION = "energy-per-metre", "energy-breakdown", "energy-target-check"
README_COLUMNS: tuple[Pick, ...] = (
    ("nominal", 0.0, "direct"), ("spring", 400.0, "direct"), ("vss home", 200.0, "direct"),
    ("vss share", 200.0, "direct"), ("vss share", 400.0, "self_locking"), ("vss support", 400.0, "direct"),
    *(("vss support", k, "self_locking") for k in (200.0, 400.0, 800.0, 1600.0)),
)
README_BREAKDOWN: tuple[Pick, ...] = (
    ("nominal", 0.0, "direct"), ("spring", 800.0, "direct"), ("vss share", 200.0, "direct"),
    ("vss share", 200.0, "self_locking"), ("vss support", 400.0, "direct"), ("vss support", 400.0, "self_locking"),
    ("vss support", 1600.0, "self_locking"),
)


@dataclass(frozen=True)
class Variant:
    label: str
    robot: str
    stiffness: float  # N/m; 0 on the nominal robot
    spring_bases: str = "home"


def variants(stiffnesses: list[float]) -> list[Variant]:
    out = [Variant("nominal", "nominal", 0.0)]
    for k in stiffnesses:
        out.append(Variant("spring", "spring", k))
        out += [Variant(label, "vss", k, schedule) for label, schedule in SCHEDULES.items()]
    return out


class Ledger(gym.Wrapper):
    """Charges each step's physics steps under every energy model and base drive, and follows the
    energy of each spring, for one episode at a time (totals reset with the env).

    The per-physics-step forces and speeds are the env's own record (``RollbotEnv.substep_force``
    and ``substep_velocity``, not in ``info``: ``frame_skip`` rows per step); :meth:`check` compares this
    ledger's total for the env's own model and drive with what the env charged.
    """

    def __init__(self, env: gym.Env, base_efficiency: float):
        super().__init__(env)
        self.meters = {
            (model, drive): EnergyMeter(model, drive, base_efficiency)
            for model in ENERGY_MODELS for drive in BASE_DRIVES
        }
        self.totals: dict[str, float] = defaultdict(float)
        self._springs = np.zeros(4)

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        self.totals = defaultdict(float)
        self._springs = self._spring_energies()
        return out

    def step(self, action):
        out = self.env.step(action)
        core = self.env.unwrapped
        for (model, drive), meter in self.meters.items():
            energy = meter(core.substep_force[0], core.substep_velocity[0], core.model.opt.timestep)
            self.totals[f"{model}_{drive}"] += float(energy.total)
            if model == "electrical":
                self.totals[f"masses_{drive}"] += float(energy.masses)
                self.totals[f"bases_{drive}"] += float(energy.bases)
                self.totals[f"copper_{drive}"] += float(energy.joule_loss)
        self.totals["charged_by_env"] += out[4]["energy"]
        springs = self._spring_energies()
        change = springs - self._springs
        self.totals["stored"] += float(np.maximum(change, 0.0).sum())
        self.totals["released"] += float(np.maximum(-change, 0.0).sum())
        self._springs = springs
        return out

    def check(self) -> None:
        core = self.env.unwrapped
        own = self.totals[f"{core.energy_model}_{core.base_drive}"]
        if not np.isclose(own, self.totals["charged_by_env"], rtol=1e-9, atol=1e-12):
            raise RuntimeError(f"the ledger charged {own} J where the env charged {self.totals['charged_by_env']} J")

    def _spring_energies(self) -> np.ndarray:
        """Each spring's stored energy, ``k (q_i - q_s,i - l_s)^2 / 2`` (J), from the state."""
        core = self.env.unwrapped
        params, layout, qpos = core.params, core.layout, core.data.qpos
        if not params.has_springs:
            return np.zeros(4)
        base = qpos[layout.base_qpos] if layout.base_qpos.size else params.spring_base_home
        return analytic.spring_energy(qpos[layout.mass_qpos], base, params.spring_stiffness, params.spring_free_length)


@dataclass(frozen=True)
class Control:
    """The controller every variant runs: its tuning, and the spring feed-forward of the moving
    schedules (``share``, ``support``; bases at home keep the servo's own). The defaults hold on
    the randomised robot (:mod:`rollbot_gym.control.controllers`): ``adaptive`` takes out the bias of
    randomised masses, ``target`` keeps the servos from fighting through a spring whose stiffness is
    off. The first study ran ``improved`` and ``measured`` (``--tuning``, ``--spring-feedforward``)."""

    tuning: str = "adaptive"
    spring_feedforward: str = "target"

    def of(self, env: gym.Env, spring_bases: str) -> ComShiftController:
        feedforward = self.spring_feedforward if spring_bases != "home" else "measured"
        return ComShiftController(env, self.tuning, spring_bases=spring_bases, spring_feedforward=feedforward)


def make(variant: Variant, base_efficiency: float, base_drive: str = "direct",
         randomize: bool = False, control: Control = Control()) -> tuple[Ledger, ComShiftController]:
    """The variant's env, in a :class:`Ledger`, and its controller; ``base_drive`` on the VSS robot only."""
    kwargs: dict = {"randomize": randomize}
    if variant.robot != "nominal":
        kwargs["spring_stiffness"] = variant.stiffness
    if variant.robot == "vss":
        kwargs.update(base_drive=base_drive, base_efficiency=base_efficiency)
    env = Ledger(gym.make(IDS[variant.robot], task="line", **kwargs), base_efficiency)
    return env, control.of(env, variant.spring_bases)


def per_metre(totals: dict[str, float], distance: float) -> dict[str, float]:
    """The ledger's totals per metre (J/m): every energy model and drive, the electrical joules split
    into :data:`PARTS` per drive, and the springs' store and release."""
    out = {f"{model}_{drive}_per_m": totals[f"{model}_{drive}"] / distance
           for model in ENERGY_MODELS for drive in BASE_DRIVES}
    mass_copper = totals["copper_self_locking"]  # a self-locking drive leaves only the mass motors' copper loss
    for drive in BASE_DRIVES:
        copper = totals[f"copper_{drive}"]
        out[f"copper_{drive}_per_m"] = copper / distance
        out[f"mass_motion_{drive}_per_m"] = (totals[f"masses_{drive}"] - mass_copper) / distance
        out[f"base_drive_{drive}_per_m"] = (totals[f"bases_{drive}"] - (copper - mass_copper)) / distance
    out["stored_per_m"], out["released_per_m"] = totals["stored"] / distance, totals["released"] / distance
    return out


def measure(variant: Variant, duration: float, seed: int, base_efficiency: float,
            control: Control = Control()) -> dict[str, float]:
    """Mean energies per metre and worst tracking errors of the variant over :data:`DIRECTIONS`."""
    env, controller = make(variant, base_efficiency, control=control)
    energies, metrics = [], []
    for heading in np.radians(DIRECTIONS):
        goal = (LENGTH * np.cos(heading), LENGTH * np.sin(heading))
        episode = run_episode(env, controller, seed, options={"goal": goal, "duration": duration})
        env.check()
        metrics.append(episode_metrics(episode))
        energies.append(per_metre(env.totals, metrics[-1]["distance"]))
    env.close()
    return {
        **{key: float(np.mean([e[key] for e in energies])) for key in energies[0]},
        "tracking_max_mm": 1e3 * max(m["tracking_max"] for m in metrics),
        "final_error_mm": 1e3 * max(m["final_error"] for m in metrics),
        "success": float(np.mean([m["success"] for m in metrics])),
    }


def best_scheme(rows: list[dict], durations: list[float]) -> tuple[str, str, float]:
    """The VSS schedule and base drive, and the stiffness, with the least mean electrical energy over
    the travel times, among those tracking within :data:`MAX_ERROR` of the path at every one."""
    runs: dict[tuple[str, str, float], list[dict]] = defaultdict(list)
    for r in rows:
        for drive in BASE_DRIVES if r["variant"].startswith("vss") else ():
            runs[r["variant"], drive, r["stiffness"]].append(r)
    scores = {
        key: np.mean([r[f"electrical_{key[1]}_per_m"] for r in here])
        for key, here in runs.items()
        if len(here) == len(durations) and all(r["tracking_max_mm"] <= 1e3 * MAX_ERROR * LENGTH for r in here)
    }
    return min(scores, key=scores.get)


def target_check(variant: str, drive: str, stiffnesses: list[float], seeds: list[int],
                 base_efficiency: float, control: Control = Control()) -> list[dict]:
    """The scheme at each stiffness against the controller on the nominal robot, on the random lines of
    ``seeds``, without and with domain randomisation (each seed draws the same line and physics on
    every robot of one setting). Energy per metre is the mean over episodes."""
    rows = []
    for randomize in (False, True):
        robots = [Variant("nominal", "nominal", 0.0)]
        robots += [Variant(variant, "vss", k, SCHEDULES[variant]) for k in stiffnesses]
        energies = []
        for robot in robots:
            env, controller = make(robot, base_efficiency, drive, randomize=randomize, control=control)
            energy, error = [], []
            for seed in seeds:
                episode = run_episode(env, controller, seed)
                env.check()
                metrics = episode_metrics(episode)
                energy.append(metrics["energy_per_m"])
                error.append(metrics["tracking_max"] / path_length(episode.reference_path))
            env.close()
            energies.append(np.array(energy))
            rows.append({
                "randomize": randomize, "variant": robot.label, "stiffness": robot.stiffness,
                "energy_per_m": float(np.mean(energy)),
                "vs_nominal": float(np.mean(energy) / np.mean(energies[0])),
                "worst_episode_vs_nominal": float(np.max(energies[-1] / energies[0])),
                "max_error_pct": 100 * float(np.max(error)),
            })
    return rows


def recommended(target: list[dict]) -> dict:
    """The stiffness that spends the least under domain randomisation, among those tracking within
    :data:`MAX_ERROR` of the path with nominal physics."""
    tracking = {r["stiffness"] for r in target if not r["randomize"] and r["max_error_pct"] <= 100 * MAX_ERROR}
    return min((r for r in target if r["randomize"] and r["stiffness"] in tracking and r["variant"] != "nominal"),
               key=lambda r: r["energy_per_m"])


def _styles():
    colours = {"spring": "C0", "vss home": "C1", "vss share": "C2", "vss support": "C3"}
    return colours, {"direct": "-", "self_locking": "--"}


def plot(rows: list[dict], durations: list[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours, lines = _styles()
    fig, axes = plt.subplots(1, len(durations), figsize=(4.4 * len(durations), 4.0), sharey=True, squeeze=False)
    for ax, duration in zip(axes[0], durations):
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")
        ax.axhline(nominal["electrical_direct_per_m"], color="k", ls=":", label="nominal")
        for label, colour in colours.items():
            for drive in BASE_DRIVES if label.startswith("vss") else ("direct",):
                series = sorted((r["stiffness"], r[f"electrical_{drive}_per_m"]) for r in here if r["variant"] == label)
                name = label if label == "spring" else f"{label}, {drive.replace('_', '-')}"
                ax.plot(*zip(*series), marker="o", ms=3, color=colour, ls=lines[drive], label=name)
        ax.set(xscale="log", yscale="log", xlabel="spring stiffness k (N/m)",
               title=f"1 m in {duration:g} s (mean {LENGTH / duration:.3f} m/s)")
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("electrical energy per metre (J/m)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Electrical energy per metre against stiffness and base drive (COM-shift controller)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_breakdown(rows: list[dict], duration: float, stiffnesses: list[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    here = [r for r in rows if r["duration_s"] == duration]
    chosen = [r for r in here if r["variant"] == "nominal"]
    chosen += [r for k in stiffnesses for r in here if r["stiffness"] == k and r["variant"] != "nominal"]
    bars = [(r, drive) for r in chosen for drive in (BASE_DRIVES if r["variant"].startswith("vss") else ("direct",))]
    names = [r["variant"] + ("" if r["variant"] == "nominal" else f" {r['stiffness']:g}")
             + (f", {drive.replace('_', '-')}" if r["variant"].startswith("vss") else "") for r, drive in bars]
    fig, (ax, springs) = plt.subplots(2, 1, figsize=(max(8.0, 0.55 * len(bars)), 8.5))
    x = np.arange(len(bars))
    bottom = np.zeros(len(bars))
    for part in PARTS:
        height = np.array([r[f"{part}_{drive}_per_m"] for r, drive in bars])
        ax.bar(x, height, bottom=bottom, label=PART_LABELS[part])
        bottom += height
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set(ylabel="electrical energy per metre (J/m)", title=f"Where the joules go: 1 m lines in {duration:g} s")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    springy = [r for r in chosen if r["variant"] != "nominal"]
    x = np.arange(len(springy))
    springs.bar(x - 0.2, [r["stored_per_m"] for r in springy], 0.4, label="stored")
    springs.bar(x + 0.2, [r["released_per_m"] for r in springy], 0.4, label="released")
    springs.set_xticks(x, [f"{r['variant']} {r['stiffness']:g}" for r in springy], rotation=60, ha="right", fontsize=8)
    springs.set(ylabel="spring energy per metre (J/m)",
                title="What the springs store and give back (sum over the four)")
    springs.legend()
    springs.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# -- README tables ----------------------------------------------------------------------------------------
def _minus(text: str) -> str:
    return text.replace("-", "−")  # the README's typographic minus


def _joules(value: float) -> str:
    """J/m with two decimals, three below 0.1 J/m (where two would round most of it away)."""
    return _minus(f"{value:.2f}" if abs(value) >= 0.1 else f"{value:.3f}")


def _robot(variant: str, stiffness: float) -> str:
    return variant if variant == "nominal" else f"{variant.replace('vss', 'VSS')} {stiffness:g}"


def _drive(variant: str, drive: str) -> str:
    """The drive as a README names it: only where the schedule moves the bases."""
    return drive.replace("_", "-") if variant in ("vss share", "vss support") else ""


def _row(rows: list[dict], duration: float, variant: str, stiffness: float) -> dict | None:
    return next((r for r in rows if (r["duration_s"], r["variant"], r["stiffness"]) == (duration, variant, stiffness)),
                None)


def per_metre_table(rows: list[dict], durations: list[float]) -> str:
    """Electrical energy per metre of :data:`README_COLUMNS` per travel time, and the change against nominal."""
    picks = [p for p in README_COLUMNS if _row(rows, durations[0], p[0], p[1])]
    names = [", ".join(filter(None, (_robot(v, k), _drive(v, d)))) for v, k, d in picks]
    lines = ["| travel time (mean speed) | " + " | ".join(names) + " |", "|---" * (len(picks) + 1) + "|"]
    for duration in durations:
        nominal = _row(rows, duration, "nominal", 0.0)["electrical_direct_per_m"]
        cells = []
        for variant, stiffness, drive in picks:
            value = _row(rows, duration, variant, stiffness)[f"electrical_{drive}_per_m"]
            change = _minus(f" ({100 * (value / nominal - 1):+.0f} %)") if variant != "nominal" else ""
            cells.append(f"{value:.2f}{change}")
        lines.append(f"| {duration:g} s ({LENGTH / duration:#.2g} m/s) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def breakdown_table(rows: list[dict], duration: float) -> str:
    """Where the joules of :data:`README_BREAKDOWN` go on the ``duration`` lines, and the springs' store."""
    lines = ["| robot | drive | copper loss (holding) | mass motors, the rest | base drives, the rest | springs store "
             "| springs give back |", "|---|---|---|---|---|---|---|"]
    for variant, stiffness, drive in README_BREAKDOWN:
        r = _row(rows, duration, variant, stiffness)
        if r is None:
            continue
        cells = [_robot(variant, stiffness), _drive(variant, drive), _joules(r[f"copper_{drive}_per_m"]),
                 _joules(r[f"mass_motion_{drive}_per_m"]),
                 _joules(r[f"base_drive_{drive}_per_m"]) if variant.startswith("vss") else "",
                 *((_joules(r["stored_per_m"]), _joules(r["released_per_m"])) if variant != "nominal" else ("", ""))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def target_table(target: list[dict], drive: str) -> str:
    """The target check's rows."""
    lines = ["| randomised | robot | energy/m (J/m) | × nominal | worst episode, × nominal | max tracking error "
             "(% of path) |", "|---|---|---|---|---|---|"]
    for r in target:
        robot = ", ".join(filter(None, (_robot(r["variant"], r["stiffness"]), _drive(r["variant"], drive))))
        lines.append(f"| {'yes' if r['randomize'] else 'no'} | {robot} | {r['energy_per_m']:.2f} | "
                     f"{r['vs_nominal']:.3f} | {r['worst_episode_vs_nominal']:.3f} | {r['max_error_pct']:.3f} |")
    return "\n".join(lines) + "\n"


def seed_list(text: str) -> list[int]:
    """``A..B`` (inclusive) or one integer."""
    first, _, last = text.partition("..")
    return list(range(int(first), int(last or first) + 1))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="rollbot-gym energy-study", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--durations", type=float, nargs="+", default=[7.0, 10.0, 15.0, 20.0], help="travel times, s")
    parser.add_argument("--stiffness", type=float, nargs="+", default=[7.5, 50.0, 200.0, 400.0, 800.0, 1600.0],
                        help="spring stiffnesses, N/m")
    parser.add_argument("--base-efficiency", type=float, default=BASE_EFFICIENCY, help="eta of the self-locking drive")
    parser.add_argument("--bars", type=float, nargs="+", default=[200.0, 800.0],
                        help="stiffnesses of the stacked-bar figure, N/m")
    parser.add_argument("--target-seeds", type=seed_list, default=seed_list("500..509"),
                        help="random lines of the target check, A..B (default 500..509)")
    parser.add_argument("--target-stiffness", type=float, nargs="+", default=[200.0, 400.0, 800.0, 1600.0],
                        help="stiffnesses of the target check, N/m")
    parser.add_argument("--quick", action="store_true",
                        help="10 s lines, 200 and 800 N/m, 3 target seeds: a smoke run of a few minutes")
    parser.add_argument("--tuning", choices=TUNINGS, default="adaptive",
                        help="the controller's tuning on every robot (default %(default)s; the first study's: improved)")
    parser.add_argument("--spring-feedforward", choices=SPRING_FEEDFORWARDS, default="target",
                        help="the servo's spring term under the share and support schedules (default %(default)s; "
                             "the first study's: measured)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/energy_study"),
                        help="folder of the CSVs and figures (default %(default)s)")
    parser.add_argument("--readme", type=Path, help="Markdown file whose energy-study tables to rewrite")
    args = parser.parse_args(argv)
    if args.quick:
        args.durations, args.stiffness, args.bars = [10.0], [200.0, 800.0], [200.0, 800.0]
        args.target_seeds, args.target_stiffness = args.target_seeds[:3], [200.0, 800.0]
    args.out.mkdir(parents=True, exist_ok=True)
    control = Control(args.tuning, args.spring_feedforward)

    rows = []
    for duration in args.durations:
        for variant in variants(args.stiffness):
            result = measure(variant, duration, args.seed, args.base_efficiency, control)
            rows.append({"duration_s": duration, "variant": variant.label, "stiffness": variant.stiffness, **result})
            print(f"T={duration:g} s {variant.label:11s} k={variant.stiffness:6.1f}: "
                  f"{result['electrical_direct_per_m']:.2f} J/m direct, {result['electrical_self_locking_per_m']:.2f} "
                  f"self-locking, max err {result['tracking_max_mm']:.2f} mm", flush=True)

    with open(args.out / "energy_study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, args.durations, args.out / "energy_study.png")
    bar_duration = 10.0 if 10.0 in args.durations else args.durations[0]
    plot_breakdown(rows, bar_duration, args.bars, args.out / "energy_breakdown.png")

    models = [(model, drive) for model in ENERGY_MODELS for drive in BASE_DRIVES]
    print("\nEnergy per metre (J/m) under each energy model and base drive (d: direct, s: self-locking); "
          f"self-locking efficiency {args.base_efficiency:g}")
    print("\n| T (s) | variant | k (N/m) | " + " | ".join(f"{m} {d[0]}" for m, d in models)
          + " | electrical s vs nominal | copper d | copper s | stored | released | max error (mm) |")
    print("|---" * (len(models) + 9) + "|")
    for duration in args.durations:
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")["electrical_direct_per_m"]
        for r in here:
            print(f"| {duration:g} | {r['variant']} | {r['stiffness']:g} | "
                  + " | ".join(f"{r[f'{m}_{d}_per_m']:.2f}" for m, d in models)
                  + f" | {100 * (r['electrical_self_locking_per_m'] / nominal - 1):+.0f} % | "
                  f"{r['copper_direct_per_m']:.2f} | {r['copper_self_locking_per_m']:.2f} | "
                  f"{r['stored_per_m']:.3f} | {r['released_per_m']:.3f} | {r['tracking_max_mm']:.2f} |")

    variant, drive, stiffness = best_scheme(rows, args.durations)
    print(f"\nleast energy within {100 * MAX_ERROR:g} % tracking: {variant}, {drive}, k = {stiffness:g} N/m")
    target = target_check(variant, drive, args.target_stiffness, args.target_seeds, args.base_efficiency, control)
    seeds = f"{args.target_seeds[0]}..{args.target_seeds[-1]}"
    print(f"\nTarget check: {variant}, {drive}, on the random lines of seeds {seeds} (mean over episodes)\n")
    print("| randomised | robot | k (N/m) | energy/m (J/m) | vs nominal | worst episode vs nominal "
          "| max error (% of path) |")
    print("|---|---|---|---|---|---|---|")
    for r in target:
        print(f"| {'yes' if r['randomize'] else 'no'} | {r['variant']} | {r['stiffness']:g} | "
              f"{r['energy_per_m']:.2f} | "
              f"{r['vs_nominal']:.3f} | {r['worst_episode_vs_nominal']:.3f} | {r['max_error_pct']:.3f} |")
    pick = recommended(target)
    print(f"\nrecommended: {variant}, {drive}, k = {pick['stiffness']:g} N/m "
          f"({pick['vs_nominal']:.3f} x nominal with domain randomisation)")
    with open(args.out / "target_check.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(target[0]))
        writer.writeheader()
        writer.writerows(target)
    print(f"\nwritten: {args.out}/energy_study.csv, energy_study.png, energy_breakdown.png, target_check.csv")
    if args.readme:
        write_section(args.readme, PER_METRE_SECTION, per_metre_table(rows, args.durations))
        write_section(args.readme, BREAKDOWN_SECTION, breakdown_table(rows, bar_duration))
        write_section(args.readme, TARGET_SECTION, target_table(target, drive))
        print(f"rewrote the energy-study tables of {args.readme}")


if __name__ == "__main__":
    main()
