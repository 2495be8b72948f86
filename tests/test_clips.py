"""quadlab.studies.clips: labelled videos of each gait."""

from __future__ import annotations

import pytest

from quadlab.studies import clips


def test_gait_clip_falls_back_to_a_labelled_open_loop_rhythm():
    clip = clips.gait_clip("trot", None, seconds=0.5, warmup=0.25, size=(80, 60))
    assert clip.source == "open-loop" and "not learned" in clip.title and clip.run_id is None
    assert len(clip.frames) == 10 and clip.frames[0].shape == (60, 80, 3) and clip.fps == pytest.approx(20.0)
    assert clip.seconds == pytest.approx(0.5)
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
