"""The tasks module on its own (no physics): the quintic, the reference tables, the option checks and
the random draws, with every expected number written out rather than read back from the code."""

from __future__ import annotations

import numpy as np
import pytest

from rollbot_gym.sim.tasks import Reference, make_task, quintic_profile, succeeded

DT = 0.02


def test_the_quintic_is_the_documented_polynomial_clipped_to_its_ends():
    tau = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    s, ds, dds = quintic_profile(tau)
    np.testing.assert_allclose(s, 10 * tau**3 - 15 * tau**4 + 6 * tau**5, rtol=1e-12)
    np.testing.assert_allclose(ds, 30 * tau**2 - 60 * tau**3 + 30 * tau**4, rtol=1e-12)
    np.testing.assert_allclose(dds, 60 * tau - 180 * tau**2 + 120 * tau**3, rtol=1e-12, atol=1e-12)
    # Before the start it rests at 0, after the end at 1: no extrapolated polynomial.
    s, ds, dds = quintic_profile(np.array([-0.5, 1.5]))
    np.testing.assert_array_equal(s, [0.0, 1.0])
    np.testing.assert_array_equal(ds, [0.0, 0.0])
    np.testing.assert_array_equal(dds, [0.0, 0.0])


def test_reference_at_indexes_the_table_and_holds_its_last_row():
    rows = np.arange(10.0).reshape(5, 2)  # every row different, so an off-by-one shows
    reference = Reference(DT, rows, -rows, 2 * rows)
    for k in range(5):
        p, v, a = reference.at(k)
        np.testing.assert_array_equal(p, rows[k])
        np.testing.assert_array_equal(v, -rows[k])
        np.testing.assert_array_equal(a, 2 * rows[k])
    for k in (5, 6, 100):
        np.testing.assert_array_equal(reference.at(k)[0], rows[4])


def test_success_needs_all_three_criteria():
    # (elapsed, error, speed) against success from 1 s, within 0.01 m, slower than 0.02 m/s.
    cases = {(1.5, 0.005, 0.01): True, (0.5, 0.005, 0.01): False, (1.5, 0.02, 0.01): False, (1.5, 0.005, 0.03): False}
    for (elapsed, error, speed), expected in cases.items():
        assert succeeded(elapsed, error, speed, 1.0, 0.01, 0.02) == expected
    # Elementwise over arrays, as the batched env calls it.
    result = succeeded(np.array([1.5, 0.5]), np.array([0.005, 0.005]), np.array([0.01, 0.01]), 1.0, 0.01, 0.02)
    assert result.tolist() == [True, False]


def test_the_goal_and_velocity_tasks_test_success_from_the_first_step():
    """Only the line task waits (for its travel time): the others may succeed at step 0."""
    goal, velocity = make_task("goal", DT), make_task("velocity", DT)
    goal.reset(np.random.default_rng(0), np.zeros(2), {"goal": (0.5, 0.0)})
    velocity.reset(np.random.default_rng(0), np.zeros(2), None)
    assert goal.success(0, 0.0, np.zeros(2)) and velocity.success(0, 0.0, np.zeros(2))


def test_references_start_at_the_centres_start():
    start = np.array([1.0, -2.0])
    line = make_task("line", DT)
    line.reset(np.random.default_rng(0), start, {"goal": (0.3, 0.4), "duration": 2.0})
    np.testing.assert_allclose(line.reference.position[0], [1.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(line.reference.position[-1], [1.3, -1.6], atol=1e-12)
    goal = make_task("goal", DT)
    goal.reset(np.random.default_rng(0), start, {"goal": (0.3, 0.4)})
    np.testing.assert_allclose(goal.reference.position, [[1.3, -1.6]] * len(goal.reference.position), atol=1e-12)


@pytest.mark.parametrize(
    "name, options, horizon, rows",
    [
        ("line", {"goal": (0.5, 0.0), "duration": 2.0}, 250, 250 + 50 + 1),  # 2 + 3 s, plus the 1 s preview
        ("goal", {"goal": (0.5, 0.0)}, 750, 750 + 1),  # 15 s, no preview
        ("velocity", {"commands": [(0.2, 0.0)]}, 1000, 1000 + 50 + 1),  # 20 s, plus the 1 s preview
    ],
)
def test_the_table_covers_the_episode_and_its_farthest_preview(name, options, horizon, rows):
    task = make_task(name, DT)
    task.reset(np.random.default_rng(0), np.zeros(2), options)
    assert task.horizon_steps == horizon
    reference = task.reference
    # Planar rows in all three, also where velocity and acceleration are only zeros (the goal task).
    assert reference.position.shape == reference.velocity.shape == reference.acceleration.shape == (rows, 2)


def test_the_velocity_reference_is_tabulated_up_to_the_last_preview_point():
    """One command (0.2, 0) blended in over the first second: the centre then runs 0.5 s behind a
    constant-speed point, p(t) = 0.2 (t - 0.5); the last step's 1 s preview is at t = 21 s."""
    task = make_task("velocity", DT)
    task.reset(np.random.default_rng(0), np.zeros(2), {"commands": [(0.2, 0.0)]})
    farthest = task.horizon_steps + 50
    np.testing.assert_allclose(task.reference.at(farthest)[0], [0.2 * (21.0 - 0.5), 0.0], atol=1e-5)
    np.testing.assert_allclose(task.reference.position[500], [0.2 * (10.0 - 0.5), 0.0], atol=1e-5)


def test_each_velocity_command_is_blended_in_from_the_one_before():
    """Three commands, 4 s each, 1 s blends: half-way through each blend the velocity is the mean of
    the two commands; the last one holds after its segment."""
    task = make_task("velocity", DT)
    task.reset(np.random.default_rng(0), np.zeros(2), {"commands": [(0.1, 0.0), (0.0, 0.1), (-0.1, 0.0)]})
    v = task.reference.velocity
    np.testing.assert_allclose(v[[25, 225, 425]], [[0.05, 0.0], [0.05, 0.05], [-0.05, 0.05]], atol=1e-12)
    np.testing.assert_allclose(v[[100, 300, 500, 900]], [[0.1, 0.0], [0.0, 0.1], [-0.1, 0.0], [-0.1, 0.0]], atol=1e-12)


def test_a_shorter_blend_time_gives_consistent_velocity_and_acceleration():
    """With a 0.5 s blend (not the default 1 s, where dividing and multiplying by it agree) the
    acceleration is still the velocity's derivative and the blend is half done at 0.25 s."""
    task = make_task("velocity", DT)
    task.blend_time = 0.5
    task.reset(np.random.default_rng(0), np.zeros(2), {"commands": [(0.2, 0.0), (0.0, 0.1)]})
    v, a = task.reference.velocity, task.reference.acceleration
    np.testing.assert_allclose(
        v[[12, 13]].mean(axis=0), [0.1, 0.0], atol=2e-3
    )  # t = 0.25 s lies between steps 12 and 13
    np.testing.assert_allclose(v[25], [0.2, 0.0], atol=1e-12)  # blended in by 0.5 s
    np.testing.assert_allclose(np.gradient(v, DT, axis=0)[1:-1], a[1:-1], atol=2e-2)
    assert a[:26, 0].max() == pytest.approx(1.875 * 0.2 / 0.5, rel=1e-2)  # 15/8 dv/T at mid-blend


def test_a_line_goal_may_lie_on_an_axis():
    """Only the start itself is refused as a line goal, not a goal with one zero coordinate."""
    task = make_task("line", DT)
    for goal in ((0.5, 0.0), (0.0, -0.5)):
        task.reset(np.random.default_rng(0), np.zeros(2), {"goal": goal})
        np.testing.assert_allclose(task.reference.position[-1], goal, atol=1e-12)
    with pytest.raises(ValueError, match="differ from the start"):
        task.reset(np.random.default_rng(0), np.zeros(2), {"goal": (0.0, 0.0)})


@pytest.mark.parametrize(
    "commands",
    [
        [(0.1, np.nan)],  # one coordinate not finite
        [(0.1, 0.0), (1.5, 0.0)],  # the fast one is not the first
        [(1.5, 0.0), (0.1, 0.0)],  # nor the last
    ],
)
def test_every_velocity_command_is_checked(commands):
    with pytest.raises(ValueError, match="commands must be"):
        make_task("velocity", DT).check_options({"commands": commands})


def test_random_directions_cover_the_circle():
    """Line goals and velocity commands point anywhere: every 45-degree sector gets some."""
    rng = np.random.default_rng(0)
    line, velocity = make_task("line", DT), make_task("velocity", DT)
    angles = []
    for _ in range(40):
        line.reset(rng, np.zeros(2), None)
        velocity.reset(rng, np.zeros(2), None)
        angles += [np.arctan2(line.goal[1], line.goal[0])] + list(
            np.arctan2(velocity.commands[:, 1], velocity.commands[:, 0])
        )
    sectors = np.floor((np.array(angles) % (2 * np.pi)) / (np.pi / 4)).astype(int)
    assert set(sectors.tolist()) == set(range(8))
