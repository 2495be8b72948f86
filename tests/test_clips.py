"""quadlab.studies.clips: labelled videos of each gait, in real time and in slow motion."""

from __future__ import annotations

import numpy as np
import pytest

from quadlab.measure.rollout import run_episode
from quadlab.runs.config import RunConfig, make_env
from quadlab.studies import clips
from quadlab.studies.controllers import RHYTHMS, sine_policy


def test_gait_clip_falls_back_to_a_labelled_open_loop_rhythm():
    clip = clips.gait_clip("trot", None, seconds=0.5, warmup=0.25, size=(80, 60))
    assert clip.source == "open-loop" and "not learned" in clip.title and clip.run_id is None
    assert len(clip.frames) == 10 and clip.frames[0].shape == (60, 80, 3) and clip.fps == pytest.approx(20.0)
    assert clip.seconds == pytest.approx(0.5) and clip.slowdown == 1.0 and clip.contacts is None
    assert clips.gait_clip("none", None) is None
    with pytest.raises(ValueError, match="seconds"):
        clips.gait_clip("trot", None, seconds=0)


def test_clips_html_embeds_h264_videos_side_by_side():
    clip = clips.gait_clip("gallop", None, seconds=0.25, warmup=0.0, size=(64, 48))
    html = clips.clips_html([clip, None])
    assert html.count("<video") == 1 and "data:video/mp4;base64," in html
    assert "not learned" in html and 'width="64"' in html and "flex-wrap" in html
    with pytest.raises(ValueError, match="no clips"):
        clips.clips_html([None])


def _red_pixels(frame: np.ndarray) -> int:
    f = frame.astype(int)
    return int(((f[..., 0] > 100) & (f[..., 1] < 0.4 * f[..., 0]) & (f[..., 2] < 0.4 * f[..., 0])).sum())


@pytest.fixture(scope="module")
def gallop_pair():
    # The gallop map's open-loop rhythm, after half a second: stance phases and short flights.
    return clips.gait_clips("gallop", None, seconds=0.6, slow_seconds=0.6, warmup=0.5, size=(80, 60))


def test_slow_motion_clip_renders_every_physics_step_of_the_same_episode(gallop_pair):
    real, slow = gallop_pair
    assert "real time" in real.title and "slow motion" in slow.title and "not learned" in slow.title
    assert len(real.frames) == 12 and len(slow.frames) == 60 and slow.frames[0].shape == (60, 80, 3)
    assert slow.fps == pytest.approx(20.0) and slow.slowdown == 5.0
    assert slow.seconds == pytest.approx(3.0) and slow.simulated_seconds == pytest.approx(0.6)
    # The markers are the environment's own contacts, physics step by physics step.
    env = make_env(RunConfig(gait="gallop"))
    rollout, _ = run_episode(sine_policy(env, **RHYTHMS["gallop"]), env, seed=0, max_steps=22)
    assert slow.contacts.shape == (60, 4)
    assert np.array_equal(slow.contacts, rollout.foot_contact_substeps[10:].reshape(-1, 4))
    in_air = ~slow.contacts.any(axis=1)
    assert in_air.any() and not in_air.all()


def test_feet_turn_red_in_stance_and_keep_their_colour_in_the_air(gallop_pair):
    real, slow = gallop_pair
    for frame, contact in zip(slow.frames, slow.contacts):
        red = _red_pixels(frame)
        assert (red > 0) == bool(contact.any()), (red, contact)
    assert all(_red_pixels(frame) == 0 for frame in real.frames)  # real time: no markers
    for j, frame in enumerate(real.frames):
        # The real-time frame after control step j shows the state of the slow-motion frame of
        # that step's last physics step: the two differ only where a foot is marked.
        marked = slow.frames[5 * j + 4].astype(int)
        changed = np.abs(marked - frame.astype(int)).sum(axis=-1) > 0
        assert changed.any() == bool(slow.contacts[5 * j + 4].any())


def test_slow_motion_clips_are_small_and_check_their_arguments(gallop_pair):
    _, slow = gallop_pair
    assert 0 < len(clips.clip_bytes(slow)) < 30_000
    assert clips.gait_clips("none", None) is None
    with pytest.raises(ValueError, match="slow_seconds"):
        clips.gait_clips("trot", None, seconds=0.5, slow_seconds=1.0)
    with pytest.raises(ValueError, match="size"):
        clips.gait_clips("trot", None, size=(0, 60))
