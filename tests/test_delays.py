"""quadlab.studies.delays: the lag a delay gives and the hidden state it adds."""

from __future__ import annotations

import numpy as np
import pytest

from quadlab.studies import delays


def test_a_delay_line_is_hidden_state():
    gallop = delays.hidden_state_divergence("gallop", warmup=20, horizon=8)
    delayed = delays.hidden_state_divergence("delayed-gallop", warmup=20, horizon=8)
    assert list(gallop["step"]) == list(range(1, 9))
    assert (gallop["max_abs_obs_difference"] == 0).all()
    assert (delayed["max_abs_obs_difference"] > 0).all()
    # with a warm-up shorter than the delay, both delay lines still start with the same zeros
    short = delays.hidden_state_divergence("delayed-gallop", warmup=10, horizon=8)["max_abs_obs_difference"]
    assert (short[:5] == 0).all() and (short[5:] > 0).all()
    with pytest.raises(ValueError):
        delays.hidden_state_divergence(warmup=0)


def test_stride_lag_of_delay():
    assert delays.stride_lag_of_delay(15, 4.0) == 0.0
    assert delays.stride_lag_of_delay(1, 4.0) == pytest.approx(0.2)
    lags = delays.stride_lag_of_delay(np.array([1, 2, 3]), 3.0)
    assert lags == pytest.approx([0.15, 0.3, 0.45])
