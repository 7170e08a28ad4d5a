"""Episode videos of any policy: rendered frames with the step's numbers on them, side by side, to a file.

:func:`episode_frames` runs one episode from ``reset(seed=seed)``, as :func:`rollbot_gym.agents.episodes.run_episode`
does, and yields a frame at reset and after every step, each captioned with the policy's name, the
sim time, the step's tracking error (mm) and the energy charged so far (J). :func:`side_by_side`
joins two episodes into one picture; :func:`write_video` writes MP4 (imageio's ffmpeg plugin, the
``imageio-ffmpeg`` wheel) or GIF (Pillow), by the file's extension. Frames stream from the env to
an ffmpeg file, so a long episode at full size never sits in memory whole. The env must be made
with ``render_mode="rgb_array"``; its markers (:mod:`rollbot_gym.envs.markers`) show the task.
Recording reads the env and changes nothing in it: the episode is the one the benchmark scores.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, cast

import gymnasium as gym
import numpy as np

from rollbot_gym.agents.spec import Policy, PolicySpec

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


def caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """``frame`` with ``lines`` written at its top left, white on a dark outline, sized to the frame."""
    from PIL import Image, ImageDraw, ImageFont  # Pillow: in the "video" extra

    image = Image.fromarray(frame)
    font = ImageFont.load_default(size=max(8, frame.shape[0] // 18))
    ImageDraw.Draw(image).multiline_text(
        (4, 2), "\n".join(lines), fill=(255, 255, 255), font=font, stroke_width=1, stroke_fill=(0, 0, 0)
    )
    return np.asarray(image)


def _frame(env: gym.Env, info: dict, title: str) -> np.ndarray:
    core = cast("RollbotEnv", env.unwrapped)
    numbers = (
        f"t {core.data.time:.2f} s   error {1e3 * info['tracking_error']:.2f} mm   "
        f"energy {info['episode_energy']:.2f} J"
    )
    return caption(cast(np.ndarray, env.render()), [title, numbers] if title else [numbers])  # (an rgb_array env)


def episode_frames(
    env: gym.Env,
    policy: Policy,
    seed: int | None,
    max_seconds: float | None = None,
    title: str = "",
    deterministic: bool = True,
) -> Iterator[np.ndarray]:
    """Captioned frames of one episode, as it runs: ``n + 1`` for ``n`` steps, the episode cut after
    ``max_seconds`` (s of sim time) if it lasts longer."""
    limit = math.inf if max_seconds is None else round(max_seconds / cast("RollbotEnv", env.unwrapped).dt)
    observation, info = env.reset(seed=seed)
    yield _frame(env, info, title)
    state, start, steps, done = None, np.array([True]), 0, False
    while not done and steps < limit:
        action, state = policy.predict(observation, state=state, episode_start=start, deterministic=deterministic)
        observation, _, terminated, truncated, info = env.step(action)
        start, steps, done = np.array([False]), steps + 1, terminated or truncated
        yield _frame(env, info, title)


def side_by_side(left: Sequence[np.ndarray], right: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
    """Frames of two videos (neither empty) joined left to right; the shorter one holds its last frame.
    ``left`` is kept whole, ``right`` may stream (two envs must not render in turns: each has a GL
    context of its own, which Gymnasium's renderer does not make current again)."""
    shown = 0
    for shown, frame in enumerate(right, start=1):
        yield np.concatenate([left[min(shown, len(left)) - 1], frame], axis=1)
    for index in range(shown, len(left)):
        yield np.concatenate([left[index], frame], axis=1)


def write_video(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> int:
    """Write ``frames`` to ``path`` at ``fps``: a GIF for ``.gif``, else a video through ffmpeg (H.264
    for ``.mp4``), frame by frame. Returns the number of frames written."""
    import imageio.v2
    import imageio.v3 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        frames = list(frames)  # Pillow writes a GIF at once
        iio.imwrite(path, frames, plugin="pillow", duration=1000.0 / fps, loop=0)  # duration: ms per frame
        return len(frames)
    count = 0
    with imageio.v2.get_writer(path, format="FFMPEG", fps=fps) as writer:
        for frame in frames:
            writer.append_data(frame)  # type: ignore[attr-defined]  # imageio types the v2 writer as its base class
            count += 1
    return count


def record(
    policy: str | PolicySpec,
    out: str | Path,
    env_id: str = "rollbot_gym/RollbotNominal-v1",
    *,
    env_kwargs: dict | None = None,
    seed: int | None = 0,
    compare: str | PolicySpec | None = None,
    max_seconds: float | None = None,
    every: int = 1,
) -> tuple[int, float]:
    """One seeded episode of the policy spec ``policy`` on ``env_id`` (with ``env_kwargs``, the
    picture's ``width`` and ``height`` among them) as a video at ``out``: ``.gif`` a GIF, any other
    extension an ffmpeg video, in real time at the env's ``render_fps`` (``every`` keeps every
    K-th frame, at ``render_fps / K``). ``compare`` puts a second policy to the right, on the same
    episode; ``max_seconds`` cuts the episode. Every policy is loaded before the first frame, so a
    spec that cannot serve the env (``PolicyUnavailable``, ``AgentFileError`` of
    :mod:`rollbot_gym.agents.errors`) writes nothing. Returns the frames written and the fps."""
    from contextlib import ExitStack
    from itertools import islice

    if every < 1:
        raise ValueError("every must be at least 1")
    with ExitStack() as envs:
        episodes = []
        for spec in [PolicySpec.parse(item) for item in (policy, compare) if item]:
            env = envs.enter_context(gym.make(env_id, render_mode="rgb_array", **(env_kwargs or {})))
            episodes.append(episode_frames(env, spec.load(env), seed, max_seconds, title=spec.label))
        frames = side_by_side(list(episodes[0]), episodes[1]) if compare else episodes[0]
        fps = env.metadata["render_fps"] / every
        count = write_video(out, islice(frames, 0, None, every), fps)
    return count, fps
