import gymnasium as gym

import quadlab
from quadlab.measure.render import render_episode, write_video
from quadlab.measure.rollout import random_policy


def test_render_frames_and_a_small_video(tmp_path):
    env = gym.make(quadlab.ENV_ID, gait="gallop", render_mode="rgb_array", width=96, height=64)
    frames, rollout = render_episode(random_policy(env), env, seed=0, steps=20, every=2)
    assert len(frames) == 11 and frames[0].shape == (64, 96, 3)
    assert frames[0].std() > 5, "the frame shows a scene, not a blank image"
    path = write_video(frames, tmp_path / "clip.mp4", fps=10)
    assert 0 < path.stat().st_size < 100_000
    assert not list(tmp_path.glob(".*tmp*")), "no temporary file is left behind"
