"""The code of the tutorials and of the pages with runnable examples runs as it is written.

Each page's ```` ```python ```` blocks run in order as one script, in a fresh interpreter, from an
empty temporary folder (a reader's own, nothing of the checkout in it), with
``ROLLBOT_TUTORIAL_QUICK=1``: the training tutorial then trains one PPO update (4096 steps) instead
of 10 M, benchmarks 2 lines instead of 20 and records 2 s of video instead of 9; the controller
tutorial scores 1 episode per comparison instead of 5. The other pages run in full.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from doc_pages import offscreen_rendering, run_page


def needs_rendering():
    problem = offscreen_rendering()
    if problem:
        pytest.skip(f"offscreen rendering with MUJOCO_GL=egl is unavailable here: {problem}")


@pytest.mark.parametrize(
    "page",
    [
        "index.md",
        "getting-started.md",
        "guides/vector-envs.md",
        "guides/energy-and-metrics.md",
        "tutorials/register-a-variant.md",
    ],
)
def test_the_page_runs(page, tmp_path):
    run_page(page, tmp_path)


def test_the_controller_tutorial_runs(tmp_path):
    out = run_page("tutorials/controller-from-python.md", tmp_path)
    assert "adaptive, bases support (target feed-forward)" in out
    for schedule in ("home", "share", "support", "support, 90 %"):
        assert f"{schedule}: " in out
    assert "controller:improved,support,0.9" in out and "improved, bases support at 0.9" in out


def test_the_rendering_guide_runs(tmp_path):
    pytest.importorskip("PIL", reason="GIFs go through Pillow (the video extra)")
    needs_rendering()
    run_page("guides/rendering.md", tmp_path)
    assert (tmp_path / "outputs" / "rendering_guide.gif").stat().st_size > 0


def test_the_training_tutorial_trains_benchmarks_and_records(tmp_path):
    pytest.importorskip("stable_baselines3", reason="training needs the train extra")
    pytest.importorskip("PIL", reason="the video needs the video extra")
    needs_rendering()
    out = run_page("tutorials/train-an-energy-saving-agent.md", tmp_path)  # from an empty folder
    assert "rollbot_gym/hyperparams/ppo.yml" in out  # the package's file, read from any folder
    run = tmp_path / "outputs" / "tutorial" / "ppo_vsslocking_v2"
    for name in (
        "ppo_vsslocking_v2_line.zip",
        "ppo_vsslocking_v2_line.yml",
        "ppo_vsslocking_v2_line_vecnormalize.pkl",
        "ppo_vsslocking_v2_line_curve.csv",
    ):
        assert (run / name).is_file(), f"the run did not write {name}"
    assert "rollbot_gym.training.shaping.VecHoldingCost" in out  # the recipe's holding cost
    assert "| agent |" in out and "| support schedule |" in out and "x the support schedule's energy" in out
    gif = Path(tmp_path / "outputs" / "tutorial" / "agent_vs_support.gif")
    assert gif.stat().st_size > 0
