"""Short videos of each gait for a book page, labelled learned or hand-made.

:func:`gait_clip` films a finished run's final policy when there is one, else the gait's
hand-made open-loop rhythm, and its title says which; :func:`clips_html` embeds clips side
by side as small H.264 videos and :func:`show_clips` displays them in a notebook.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadlab.analysis.shipped import ExperimentResults
from quadlab.runs.config import RunConfig
from quadlab.util.quick import is_quick


@dataclass
class Clip:
    """A short video of one gait. ``source`` is ``"learned"`` (a finished run's final policy)
    or ``"open-loop"`` (a hand-made rhythm, not learned); ``title`` says which."""

    gait: str
    frames: list[np.ndarray]
    fps: float
    source: str
    title: str
    run_id: str | None = None

    @property
    def seconds(self) -> float:
        return len(self.frames) / self.fps


def gait_clip(
    gait: str,
    results: ExperimentResults | None = None,
    seconds: float | None = None,
    warmup: float | None = None,
    size: tuple[int, int] = (320, 240),
    seed: int = 0,
    target_speed: float = 3.0,
) -> Clip | None:
    """A clip of ``gait`` running: ``seconds`` of video (default 2 in quick mode, 5
    otherwise) after ``warmup`` seconds that are simulated but not shown (default 1, or 2).

    If ``results`` holds a finished run with this gait at ``target_speed`` and the default
    springs, the lowest-seed one's final policy runs (``source="learned"``). Otherwise the
    gait's hand-made open-loop rhythm from :data:`quadlab.studies.controllers.RHYTHMS` runs
    (``source="open-loop"``), and the title says it is not a learned policy. ``None`` when
    there is neither (e.g. ``gait="none"`` before its run is finished).
    """
    from quadlab.measure.render import render_episode
    from quadlab.runs.config import make_env
    from quadlab.runs.results import load_policy
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    quick = is_quick()
    seconds = (2.0 if quick else 5.0) if seconds is None else float(seconds)
    warmup = (1.0 if quick else 2.0) if warmup is None else float(warmup)
    if not (seconds > 0 and warmup >= 0):
        raise ValueError(f"seconds must be > 0 and warmup >= 0, got {seconds!r} and {warmup!r}")
    width, height = (int(v) for v in size)
    cfg = None
    if results is not None:
        for c in sorted(results.finished, key=lambda c: c.seed):
            if c.gait == gait and c.target_speed == target_speed and c.springs == "default":
                cfg = c
                break
    if cfg is not None:
        policy = load_policy(results.results_dir / cfg.run_id)
        env = make_env(cfg, render_mode="rgb_array", width=width, height=height)
        source, run_id = "learned", cfg.run_id
        title = f"{gait}: learned policy (seed {cfg.seed})"
    elif gait in RHYTHMS:
        env = make_env(
            RunConfig(gait=gait, target_speed=target_speed), render_mode="rgb_array", width=width, height=height
        )
        policy = sine_policy(env, **RHYTHMS[gait])
        source, run_id = "open-loop", None
        title = f"{gait}: hand-made open-loop rhythm, not learned"
    else:
        return None
    skip = int(round(warmup / env.dt))
    frames, _ = render_episode(policy, env, seed=seed, steps=skip + int(round(seconds / env.dt)))
    env.close()
    return Clip(gait, frames[skip + 1 :], 1.0 / env.dt, source, title, run_id)


def clips_html(clips: Sequence[Clip | None], crf: int = 30) -> str:
    """HTML for clips side by side (wrapping when they do not fit), each an H.264 video
    embedded in the page with its title as caption; ``None`` entries are skipped."""
    import base64
    import html

    import mediapy

    from quadlab.measure.render import _ensure_ffmpeg

    shown = [c for c in clips if c is not None]
    if not shown:
        raise ValueError("no clips to show")
    _ensure_ffmpeg()
    parts = []
    for c in shown:
        height, width = c.frames[0].shape[:2]
        data = mediapy.compress_video(np.asarray(c.frames), fps=c.fps, codec="h264", crf=crf)
        b64 = base64.b64encode(data).decode("ascii")
        parts.append(
            f'<figure style="margin:0; width:{width}px">'
            f'<video controls autoplay muted loop playsinline width="{width}" height="{height}">'
            f'<source src="data:video/mp4;base64,{b64}" type="video/mp4"/>'
            f"Your browser cannot play this H.264 video.</video>"
            f'<figcaption style="font-size:small">{html.escape(c.title)}</figcaption></figure>'
        )
    return '<div class="quadlab-clips" style="display:flex; flex-wrap:wrap; gap:1.5em">' + "".join(parts) + "</div>"


def show_clips(clips: Sequence[Clip | None]) -> None:
    """Show clips side by side in a notebook (the HTML of :func:`clips_html`)."""
    from IPython.display import HTML, display

    display(HTML(clips_html(clips)))


__all__ = [
    "Clip",
    "gait_clip",
    "clips_html",
    "show_clips",
]
