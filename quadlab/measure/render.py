"""Render rollouts to frames and small videos (headless via ``MUJOCO_GL=egl``).

mediapy writes the video through an ``ffmpeg`` binary; when the system has none, the one
shipped in the ``imageio-ffmpeg`` wheel is used.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np

from quadlab.measure.rollout import Rollout, run_episode
from quadlab.util.validate import integer


def _ensure_ffmpeg() -> None:
    import mediapy

    if shutil.which("ffmpeg") is None:
        import imageio_ffmpeg

        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


def render_episode(
    policy: Any, env, seed: int | None = None, steps: int | None = None, every: int = 1
) -> tuple[list[np.ndarray], Rollout]:
    """Roll ``policy`` out in ``env`` (created with ``render_mode="rgb_array"``) and return
    every ``every``-th frame and the rollout."""
    every = integer("every", every)
    if env.unwrapped.render_mode != "rgb_array":
        raise ValueError("create the environment with render_mode='rgb_array' to render it")
    rollout, frames = run_episode(policy, env, seed=seed, max_steps=steps, render=True)
    return frames[::every], rollout


def write_video(
    frames: list[np.ndarray], path: str | Path, fps: float = 20.0, codec: str = "h264", crf: int = 30
) -> Path:
    """Write frames to ``path`` (mp4 or webm; gif with ``codec="gif"``; written under a
    temporary name, then renamed). A higher ``crf`` makes a smaller file."""
    import mediapy

    if not frames:
        raise ValueError("no frames to write")
    _ensure_ffmpeg()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        mediapy.write_video(tmp, np.asarray(frames), fps=fps, codec=codec, crf=crf)
    except BaseException:
        tmp.unlink(missing_ok=True)  # ffmpeg may have begun the file before it failed
        raise
    tmp.replace(path)
    return path


def show_video(frames: list[np.ndarray], fps: float = 20.0, **kwargs) -> None:
    """Display frames inline in a notebook (embedded as a small H.264 video)."""
    import mediapy

    _ensure_ffmpeg()
    mediapy.show_video(np.asarray(frames), fps=fps, **kwargs)
