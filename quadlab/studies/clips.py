"""Short videos of each gait for a book page, labelled learned or hand-made.

:func:`gait_clip` films a finished run's final policy when there is one, else the gait's
hand-made open-loop rhythm, and its title says which. :func:`gait_clips` films the same
episode twice: in real time (one frame per control step, 0.05 s) and in slow motion with
foot-contact markers (one frame per physics step, 0.01 s, the feet drawn red while they
touch the floor). :func:`clips_html` embeds clips side by side as small H.264 videos and
:func:`show_clips` displays them in a notebook.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadlab.analysis.shipped import ExperimentResults
from quadlab.runs.config import RunConfig
from quadlab.sim.constants import FEET
from quadlab.util.quick import is_quick

#: Colour (RGBA) of a foot while it touches the floor in a slow-motion clip; in the air a foot
#: keeps its leg's colour (orange left, blue right).
STANCE_RGBA = np.array([0.85, 0.05, 0.05, 1.0])


@dataclass
class Clip:
    """A short video of one gait. ``source`` is ``"learned"`` (a finished run's final policy)
    or ``"open-loop"`` (a hand-made rhythm, not learned); ``title`` says which.

    ``slowdown`` is how many times slower than real time the clip plays (1 for a real-time
    clip). ``contacts`` (bool, one row per frame, feet in the order LF, RF, LH, RH) is set for
    a slow-motion clip: the touch sensors' reading for the state each frame shows, the
    contacts that coloured its feet."""

    gait: str
    frames: list[np.ndarray]
    fps: float
    source: str
    title: str
    run_id: str | None = None
    slowdown: float = 1.0
    contacts: np.ndarray | None = None

    @property
    def seconds(self) -> float:
        """Length of the video (s of playing time)."""
        return len(self.frames) / self.fps

    @property
    def simulated_seconds(self) -> float:
        """Simulated time the clip covers (s): its length divided by the slowdown."""
        return self.seconds / self.slowdown


def _find_run(results: ExperimentResults | None, gait: str, target_speed: float, springs: str) -> RunConfig | None:
    if results is None:
        return None
    for c in sorted(results.finished, key=lambda c: c.seed):
        if c.gait == gait and c.target_speed == target_speed and c.springs == springs:
            return c
    return None


def _setup(
    gait: str, results: ExperimentResults | None, target_speed: float, springs: str, size: tuple[int, int]
) -> tuple[Any, Any, str, str | None, str] | None:
    """The environment (rendering), policy, source, run id and title of a clip, or None."""
    from quadlab.runs.config import make_env
    from quadlab.runs.results import load_policy
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    width, height = (int(v) for v in size)
    if width <= 0 or height <= 0:
        raise ValueError(f"size must be two positive integers (width, height), got {size!r}")
    springs_note = "" if springs == "default" else f", springs {springs}"
    springs_note = f" at speed {target_speed:g}{springs_note}"
    cfg = _find_run(results, gait, target_speed, springs)
    if cfg is not None:
        assert results is not None
        policy = load_policy(results.results_dir / cfg.run_id)
        env = make_env(cfg, render_mode="rgb_array", width=width, height=height)
        return env, policy, "learned", cfg.run_id, f"{gait}{springs_note}: learned policy (seed {cfg.seed})"
    if gait in RHYTHMS:
        config = RunConfig(gait=gait, target_speed=target_speed, springs=springs)
        env = make_env(config, render_mode="rgb_array", width=width, height=height)
        rhythm: dict[str, Any] = dict(RHYTHMS[gait])
        policy = sine_policy(env, **rhythm)
        return env, policy, "open-loop", None, f"{gait}{springs_note}: hand-made open-loop rhythm, not learned"
    return None


def _film(
    env, policy: Any, seed: int, skip: int, steps: int, slow_steps: int
) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Run one episode: ``skip`` control steps unseen, then ``steps`` rendered once per control
    step; the first ``slow_steps`` of those are also rendered at every physics step, on a copy
    of the simulation (the same trajectory), with the feet coloured by their touch sensors.
    Returns the real-time frames, the slow-motion frames and their contacts."""
    import mujoco

    from quadlab.measure.rollout import as_policy

    act = as_policy(policy)
    base = env.unwrapped
    model = base.model
    feet = [model.geom(f"{foot.lower()}_foot").id for foot in FEET]  # the touch sensors' order
    swing_rgba = model.geom_rgba[feet].copy()
    frames: list[np.ndarray] = []
    slow: list[np.ndarray] = []
    contacts: list[np.ndarray] = []
    renderer = None
    scratch = mujoco.MjData(model) if slow_steps else None
    obs, _ = env.reset(seed=seed)
    try:
        for i in range(skip + steps):
            record_slow = scratch is not None and skip <= i < skip + slow_steps
            if record_slow:
                mujoco.mj_copyData(scratch, model, base.data)
            obs, _, terminated, truncated, _ = env.step(act(obs))
            if i < skip:
                if terminated or truncated:
                    break
                continue
            frames.append(env.render())
            if record_slow:
                assert scratch is not None
                if renderer is None:
                    renderer = mujoco.Renderer(model, base.height, base.width)
                scratch.ctrl[:] = base.data.ctrl  # the controls the step applied
                for _ in range(base.frame_skip):
                    mujoco.mj_step(model, scratch)
                    # After mj_step, positions drawn and sensors read both belong to the state
                    # at the start of that physics step (MuJoCo's forward pass), as in the env.
                    touch = scratch.sensordata[: len(FEET)] > 0.0
                    model.geom_rgba[feet] = np.where(touch[:, None], STANCE_RGBA, swing_rgba)
                    renderer.update_scene(scratch, camera=base.camera)
                    slow.append(renderer.render())
                    contacts.append(touch.copy())
                model.geom_rgba[feet] = swing_rgba
            if terminated or truncated:
                break
    finally:
        model.geom_rgba[feet] = swing_rgba
        if renderer is not None:
            renderer.close()
    return frames, slow, np.asarray(contacts, dtype=bool).reshape(-1, len(FEET))


def _durations(seconds: float | None, warmup: float | None) -> tuple[float, float]:
    quick = is_quick()
    seconds = (2.0 if quick else 5.0) if seconds is None else float(seconds)
    warmup = (1.0 if quick else 2.0) if warmup is None else float(warmup)
    if not (seconds > 0 and warmup >= 0):
        raise ValueError(f"seconds must be > 0 and warmup >= 0, got {seconds!r} and {warmup!r}")
    return seconds, warmup


def gait_clip(
    gait: str,
    results: ExperimentResults | None = None,
    seconds: float | None = None,
    warmup: float | None = None,
    size: tuple[int, int] = (320, 240),
    seed: int = 0,
    target_speed: float = 3.0,
    springs: str = "default",
) -> Clip | None:
    """A clip of ``gait`` running: ``seconds`` of video (default 2 in quick mode, 5
    otherwise) after ``warmup`` seconds that are simulated but not shown (default 1, or 2).

    If ``results`` holds a finished run with this gait at ``target_speed`` and ``springs``,
    the lowest-seed one's final policy runs (``source="learned"``). Otherwise the gait's
    hand-made open-loop rhythm from :data:`quadlab.studies.controllers.RHYTHMS` runs
    (``source="open-loop"``), and the title says it is not a learned policy. ``None`` when
    there is neither (e.g. ``gait="none"`` before its run is finished).
    """
    seconds, warmup = _durations(seconds, warmup)
    setup = _setup(gait, results, target_speed, springs, size)
    if setup is None:
        return None
    env, policy, source, run_id, title = setup
    skip = int(round(warmup / env.dt))
    frames, _, _ = _film(env, policy, seed, skip, int(round(seconds / env.dt)), 0)
    env.close()
    return Clip(gait, frames, 1.0 / env.dt, source, title, run_id)


def gait_clips(
    gait: str,
    results: ExperimentResults | None = None,
    seconds: float | None = None,
    slow_seconds: float | None = None,
    warmup: float | None = None,
    size: tuple[int, int] = (320, 240),
    seed: int = 0,
    target_speed: float = 3.0,
    springs: str = "default",
    slowdown: float = 5.0,
) -> list[Clip] | None:
    """Two clips of one episode of ``gait``: real time and slow motion with contact markers.

    The episode and its policy are those of :func:`gait_clip` (same ``results``,
    ``target_speed``, ``springs``, ``warmup`` and ``seed``). The first clip shows ``seconds``
    of it in real time, one frame per control step. The second shows the first
    ``slow_seconds`` of the same stretch (default 0.6 in quick mode, 1 otherwise: a few
    strides) at every physics step of 0.01 s, played ``slowdown`` times slower than real
    time (5 by default: 20 frames per second), each foot drawn red while its touch sensor
    reads a floor contact (:data:`STANCE_RGBA`) and in its leg's colour in the air. ``None``
    when :func:`gait_clip` would give ``None``.
    """
    seconds, warmup = _durations(seconds, warmup)
    slow_seconds = (0.6 if is_quick() else 1.0) if slow_seconds is None else float(slow_seconds)
    slowdown = float(slowdown)
    if not (0 < slow_seconds <= seconds) or not slowdown > 0:
        raise ValueError(
            f"slow_seconds must be in (0, seconds] and slowdown > 0, got {slow_seconds!r} and {slowdown!r}"
        )
    setup = _setup(gait, results, target_speed, springs, size)
    if setup is None:
        return None
    env, policy, source, run_id, title = setup
    skip = int(round(warmup / env.dt))
    steps, slow_steps = int(round(seconds / env.dt)), max(1, int(round(slow_seconds / env.dt)))
    frames, slow, contacts = _film(env, policy, seed, skip, steps, slow_steps)
    env.close()
    physics_dt = float(env.unwrapped.model.opt.timestep)
    return [
        Clip(gait, frames, 1.0 / env.dt, source, f"{title}, real time", run_id),
        Clip(
            gait,
            slow,
            1.0 / (physics_dt * slowdown),
            source,
            f"{title}, {slowdown:g}× slow motion, feet red on the ground",
            run_id,
            slowdown=slowdown,
            contacts=contacts,
        ),
    ]


def clips_html(clips: Sequence[Clip | None], crf: int = 30) -> str:
    """HTML for clips side by side (wrapping when they do not fit), each an H.264 video
    embedded in the page with its title as caption; ``None`` entries are skipped."""
    import base64
    import html

    shown = [c for c in clips if c is not None]
    if not shown:
        raise ValueError("no clips to show")
    parts = []
    for c in shown:
        height, width = c.frames[0].shape[:2]
        b64 = base64.b64encode(clip_bytes(c, crf=crf)).decode("ascii")
        parts.append(
            f'<figure style="margin:0; width:{width}px">'
            f'<video controls autoplay muted loop playsinline width="{width}" height="{height}">'
            f'<source src="data:video/mp4;base64,{b64}" type="video/mp4"/>'
            f"Your browser cannot play this H.264 video.</video>"
            f'<figcaption style="font-size:small">{html.escape(c.title)}</figcaption></figure>'
        )
    return '<div class="quadlab-clips" style="display:flex; flex-wrap:wrap; gap:1.5em">' + "".join(parts) + "</div>"


def clip_bytes(clip: Clip, crf: int = 30) -> bytes:
    """The clip as an H.264 MP4 file's bytes (what :func:`clips_html` embeds); a higher
    ``crf`` makes a smaller file."""
    import mediapy

    from quadlab.measure.render import _ensure_ffmpeg

    _ensure_ffmpeg()
    return mediapy.compress_video(np.asarray(clip.frames), fps=clip.fps, codec="h264", crf=crf)


def show_clips(clips: Sequence[Clip | None]) -> None:
    """Show clips side by side in a notebook (the HTML of :func:`clips_html`)."""
    from IPython.display import HTML, display

    display(HTML(clips_html(clips)))


__all__ = [
    "STANCE_RGBA",
    "Clip",
    "gait_clip",
    "gait_clips",
    "clip_bytes",
    "clips_html",
    "show_clips",
]
