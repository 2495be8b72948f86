"""Gait mode specification: how a policy's action becomes the 12 applied controls.

One mechanism serves every gait. A :class:`GaitMap` is a linear map with an optional delay::

    u(t) = clip(now @ a(t) + delayed @ a(t - delay), -1, 1)

where ``a`` is the policy's action (``action_dim`` values) and ``u`` the 12 controls in
actuator order (left hind thigh, shin, foot, left fore thigh, shin, foot, then the right
side). Actions from before the episode start count as zero.

Named gaits (paper Eq. 4 and 5, and the variants the book compares):

========================  ==========  ===================================================
name                      action dim  right-side controls
========================  ==========  ===================================================
``none``                  12          free (the policy drives all 12 motors)
``gallop``                6           copy of the left controls (Eq. 4)
``trot``                  6           negated left controls (Eq. 5)
``gallop-12d``            12          copy of the left half; the right half of the action
                                      is ignored (the authors' released code)
``trot-12d``              12          negated left half; right half ignored (released code)
``delayed-gallop``        6           the left controls of ``delay`` control steps ago
========================  ==========  ===================================================
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

N_MOTORS = 12
HALF = 6
#: Longest delay in control steps: the default episode (1000 steps, 50 s). A longer one never
#: drives the right legs within such an episode, and its delay line only costs memory.
MAX_GAIT_DELAY = 1000
#: Delay of ``delayed-gallop`` when none is given (the value tried in the authors' code).
DEFAULT_GAIT_DELAY = 15
#: Largest magnitude of a map entry. Beyond it any action of 0.001 or more saturates the
#: motor, and the products of entries near the float limit (1e308) overflow to inf - inf.
MAX_GAIT_ENTRY = 1000.0


@dataclass(frozen=True)
class GaitMap:
    """A linear map (plus optional delayed term) from actions to the 12 motor controls.

    :param name: a label for tables and plots.
    :param now: ``(12, action_dim)`` matrix applied to the current action.
    :param delayed: ``(12, action_dim)`` matrix applied to the action ``delay`` steps ago, or
        ``None``.
    :param delay: delay in control steps (an integer from 0 to :data:`MAX_GAIT_DELAY`; ignored
        without ``delayed``).

    Both matrices must hold finite entries of magnitude at most :data:`MAX_GAIT_ENTRY`. The
    map keeps read-only copies of them (a frozen map whose arrays could be edited would apply
    what it never checked), and the applied controls are always clipped to [-1, 1].
    """

    name: str
    now: np.ndarray
    delayed: np.ndarray | None = None
    delay: int = 0
    _has_delay: bool = field(init=False, repr=False, default=False)

    def __post_init__(self) -> None:
        now = _matrix("now", self.now)
        if now.ndim != 2 or now.shape[0] != N_MOTORS or now.shape[1] < 1:
            raise ValueError(f"GaitMap.now must have shape (12, action_dim), got {now.shape}")
        _check_finite("now", now)
        object.__setattr__(self, "now", now)
        if (
            not isinstance(self.delay, (int, np.integer))
            or isinstance(self.delay, bool)
            or not 0 <= self.delay <= MAX_GAIT_DELAY
        ):
            raise ValueError(
                f"delay must be an integer number of control steps >= 0 and <= {MAX_GAIT_DELAY}, got {self.delay!r}"
            )
        if self.delayed is not None:
            delayed = _matrix("delayed", self.delayed)
            if delayed.shape != now.shape:
                raise ValueError(f"GaitMap.delayed must have shape {now.shape}, got {delayed.shape}")
            _check_finite("delayed", delayed)
            object.__setattr__(self, "delayed", delayed)
            object.__setattr__(self, "_has_delay", True)

    @property
    def action_dim(self) -> int:
        return self.now.shape[1]

    def mapper(self) -> GaitMapper:
        """A stateful applier for one episode (holds the delay line)."""
        return GaitMapper(self)


def _matrix(name: str, value) -> np.ndarray:
    """A read-only float64 copy of ``value`` (a copy: the caller's array stays theirs)."""
    try:
        matrix = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"GaitMap.{name} must be a (12, action_dim) array of numbers, got {value!r}") from None
    matrix.setflags(write=False)
    return matrix


def _check_finite(name: str, matrix: np.ndarray) -> None:
    bad = np.argwhere(~np.isfinite(matrix))
    if len(bad):
        row, col = (int(i) for i in bad[0])
        raise ValueError(
            f"GaitMap.{name} must contain finite numbers, got {float(matrix[row, col])!r} at [{row}, {col}]"
        )
    big = np.argwhere(np.abs(matrix) > MAX_GAIT_ENTRY)
    if len(big):
        row, col = (int(i) for i in big[0])
        raise ValueError(
            f"GaitMap.{name} entries must be at most {MAX_GAIT_ENTRY:g} in magnitude, "
            f"got {float(matrix[row, col])!r} at [{row}, {col}]"
        )


class GaitMapper:
    """Applies a :class:`GaitMap` step by step, keeping the delayed actions."""

    def __init__(self, gait: GaitMap) -> None:
        self.gait = gait
        self._history: deque[np.ndarray] = deque(maxlen=max(gait.delay, 1))
        self.reset()

    def reset(self) -> None:
        self._history.clear()
        zero = np.zeros(self.gait.action_dim)
        for _ in range(self._history.maxlen or 1):
            self._history.append(zero)

    @property
    def delay_line(self) -> np.ndarray:
        """The actions held for the delayed term, oldest first (a copy)."""
        return np.array(list(self._history), dtype=np.float64)

    @delay_line.setter
    def delay_line(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions, dtype=np.float64)
        expected = (self._history.maxlen, self.gait.action_dim)
        if actions.shape != expected:
            raise ValueError(f"delay line must have shape {expected}, got {actions.shape}")
        self._history.clear()
        self._history.extend(row.copy() for row in actions)

    def __call__(self, action: np.ndarray) -> np.ndarray:
        """Map an action with entries in [-1, 1] to the 12 controls."""
        gait = self.gait
        u = gait.now @ action
        if gait._has_delay:
            if gait.delay == 0:
                u += gait.delayed @ action
            else:
                u += gait.delayed @ self._history[0]
                self._history.append(np.array(action, dtype=np.float64))
        # The motors saturate at |u| = 1; clip so the energy terms see applied values. Always,
        # not only for maps that can exceed 1: it costs little and holds whatever the map.
        np.maximum(u, -1.0, out=u)
        np.minimum(u, 1.0, out=u)
        return u


def _blocks(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    return np.vstack([left, right])


def make_gait(name: str, delay: int | None = None) -> GaitMap:
    """Build a named gait (see the module table). ``delay`` applies to ``delayed-gallop``
    (default :data:`DEFAULT_GAIT_DELAY`, 15 control steps, the value tried in the authors' code)."""
    eye = np.eye(HALF)
    zero = np.zeros((HALF, HALF))
    if delay is not None and name != "delayed-gallop":
        raise ValueError(f"delay is only used by gait 'delayed-gallop', not {name!r}")
    if name == "none":
        return GaitMap(name, np.eye(N_MOTORS))
    if name == "gallop":
        return GaitMap(name, _blocks(eye, eye))
    if name == "trot":
        return GaitMap(name, _blocks(eye, -eye))
    if name == "gallop-12d":
        return GaitMap(name, _blocks(np.hstack([eye, zero]), np.hstack([eye, zero])))
    if name == "trot-12d":
        return GaitMap(name, _blocks(np.hstack([eye, zero]), np.hstack([-eye, zero])))
    if name == "delayed-gallop":
        d = DEFAULT_GAIT_DELAY if delay is None else delay
        return GaitMap(name, _blocks(eye, zero), delayed=_blocks(zero, eye), delay=d)
    raise ValueError(f"unknown gait {name!r}; allowed: {list(GAITS)} or a GaitMap")


#: Names accepted by :func:`~quadlab.sim.gaits.make_gait` and by the environment's ``gait`` argument.
GAITS: tuple[str, ...] = ("none", "gallop", "trot", "gallop-12d", "trot-12d", "delayed-gallop")


def resolve_gait(gait: str | GaitMap, delay: int | None = None) -> GaitMap:
    """Accept a gait name or a user-defined :class:`GaitMap`."""
    if isinstance(gait, GaitMap):
        if delay is not None:
            raise ValueError("pass the delay inside the GaitMap, not separately")
        return gait
    if not isinstance(gait, str):
        raise ValueError(f"gait must be a name from {list(GAITS)} or a GaitMap, got {gait!r}")
    return make_gait(gait, delay)
