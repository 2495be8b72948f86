"""Grade the assignment notebooks by what their code does, not by what they print.

    python book/assignments/grade.py                      # the templates in book/assignments/
    python book/assignments/grade.py --solutions          # the instructor solutions
    python book/assignments/grade.py my_a1.ipynb ...      # a student's copies

Each notebook is executed from top to bottom in a fresh ``python3`` kernel (the current
environment's), in quick mode (``QUADLAB_QUICK=1``) with MuJoCo's headless EGL renderer, and
with errors allowed, so that a cell a student has not written yet only fails its own checks.
Then, in the same kernel, the assignment's checks run against what the notebook defined:
they call the student's functions on inputs the notebook never saw (other recorded episodes,
fresh episodes, artificial ones with known answers) and compare the results with the grader's
own computation of the same quantity or with properties any correct answer has (scaling,
sign, closed forms). Variables the notebook computes are checked against the student's own
functions and against the grader's computation; a free-text answer must quote the numbers
of the student's own result. While the checks run, the library functions that would answer
a task outright (:data:`SHORTCUTS`) raise instead, wherever the notebook refers to them, so a
function that merely calls the library fails; the grader's own computations do not use them
either. The grader prints one line per check, a score per notebook, and exits with status 1
unless every check passes.

Which assignment a notebook is comes from its metadata (``metadata.quadlab.assignment``), so a
renamed copy is graded all the same; a notebook without it is recognised by the start of its
file name (``a1``, ``a2``, ``a3``).

The module is importable: :func:`grade_notebook` grades one notebook and returns a
:class:`Report`; :func:`run_checks` is what the kernel calls after the notebook has run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
SOLUTIONS = HERE / "solutions"
#: The assignments, in order: the stem of each template (and of its solution).
ASSIGNMENTS: tuple[str, ...] = ("a1_energy", "a2_phase_delay", "a3_seeds")
#: Seconds one cell of a notebook (or the checks) may run before the notebook counts as stuck.
CELL_TIMEOUT = 300
_MARKER = "@@quadlab-grade@@"


class CheckFailed(Exception):
    """A check found something wrong; its message is the one-line reason shown to the student."""


class LibraryHidden(CheckFailed):
    """A student's function called a library function that answers its task (see :data:`SHORTCUTS`)."""


#: Library functions that would answer a task outright, by assignment and module. While an
#: assignment's checks run, each raises :class:`LibraryHidden` instead, under every name the
#: notebook or a quadlab module holds it by (see :func:`library_hidden`).
SHORTCUTS: dict[str, dict[str, tuple[str, ...]]] = {
    "a1_energy": {
        "quadlab.measure.metrics": (
            "distance",
            "energy_index",
            "positive_work",
            "cost_of_transport",
            "rollout_metrics",
            "episode_record",
            "evaluate",
        ),
    },
    "a2_phase_delay": {"quadlab.sim.gaits": ("make_gait",)},  # resolve_gait("delayed-gallop") goes through it
    "a3_seeds": {
        "quadlab.analysis.statistics": (
            "welch_test",
            "welch_coverage",
            "bootstrap_ci",
            "bootstrap_diff",
            "hierarchical_bootstrap",
            "hierarchical_bootstrap_diff",
        ),
        "quadlab.analysis.energy_speed": ("t_interval", "cell_table", "run_table"),
        "quadlab.analysis.curves": ("final_values",),
        "quadlab.analysis.claims": ("run_finals",),
        "scipy.stats": ("ttest_ind",),  # Welch's interval in one call; the task is to write it
    },
}


@dataclass
class CheckResult:
    name: str
    passed: bool
    reason: str = ""


@dataclass
class Report:
    """The grade of one notebook: every check with its outcome, and how the run went."""

    notebook: Path
    assignment: str | None
    checks: list[CheckResult] = field(default_factory=list)
    seconds: float = 0.0
    cell_errors: list[str] = field(default_factory=list)
    problem: str = ""  # why the checks could not run at all (then every check fails)

    @property
    def n_passed(self) -> int:
        return sum(c.passed for c in self.checks)

    @property
    def passed(self) -> bool:
        return bool(self.checks) and self.n_passed == len(self.checks)

    def lines(self) -> list[str]:
        label = self.assignment or self.notebook.stem
        out = [
            f"{label}: {self.n_passed}/{len(self.checks)} checks pass  ({_shown(self.notebook)}, {self.seconds:.0f} s)"
        ]
        if self.problem:
            out.append(f"  note: {self.problem}")
        if self.cell_errors:
            first = self.cell_errors[0]
            more = f" and {len(self.cell_errors) - 1} more" if len(self.cell_errors) > 1 else ""
            out.append(f"  note: cells that raised an error: {first}{more}")
        for c in self.checks:
            out.append(f"  ok    {c.name}" if c.passed else f"  FAIL  {c.name}: {c.reason}")
        return out


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


# ------------------------------------------------------------------ the check registry

Check = Callable[[dict], None]
CHECKS: dict[str, list[tuple[str, Check]]] = {name: [] for name in ASSIGNMENTS}


def check(assignment: str, name: str) -> Callable[[Check], Check]:
    """Register ``function(namespace)`` as a check of ``assignment``; it fails by raising."""

    def register(function: Check) -> Check:
        CHECKS[assignment].append((name, function))
        return function

    return register


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text if len(text) <= 200 else text[:197] + "..."


def _stand_in(label: str) -> Callable:
    def hidden(*args, **kwargs):
        raise LibraryHidden(
            f"the library's {label} is not available while your function is graded; compute it yourself"
        )

    hidden.__name__ = hidden.__qualname__ = label.rsplit(".", 1)[-1]
    return hidden


@contextmanager
def library_hidden(assignment: str, namespace: dict | None = None) -> Iterator[None]:
    """Within the block, every function of ``SHORTCUTS[assignment]`` raises :class:`LibraryHidden`.

    Each is replaced under every name that refers to it in the quadlab modules, in its own
    module and in ``namespace``: ``from ... import`` copies, aliases, and the library's own
    calls through its module (so ``rollout_metrics`` fails too while ``energy_index`` is
    hidden). Everything is put back afterwards, also when the block raises.
    """
    import importlib

    hidden: dict[int, tuple[Any, Callable]] = {}
    for module_name, names in SHORTCUTS.get(assignment, {}).items():
        module = importlib.import_module(module_name)  # imported now: a later import finds the stand-ins
        for name in names:
            original = getattr(module, name)
            hidden[id(original)] = (original, _stand_in(f"{module_name}.{name}"))
    listed = set(SHORTCUTS.get(assignment, {}))
    holders = [
        vars(m)
        for n, m in list(sys.modules.items())
        if (n == "quadlab" or n.startswith("quadlab.") or n in listed) and hasattr(m, "__dict__")
    ]
    if namespace is not None:
        holders.append(namespace)
    replaced: list[tuple[dict, str, Any]] = []
    try:
        for holder in holders:
            for key, value in list(holder.items()):
                entry = hidden.get(id(value))
                if entry is not None and entry[0] is value:
                    holder[key] = entry[1]
                    replaced.append((holder, key, value))
        yield
    finally:
        for holder, key, value in reversed(replaced):
            holder[key] = value


def run_checks(assignment: str, namespace: dict) -> list[dict[str, Any]]:
    """Run every check of ``assignment`` against a notebook's namespace (its ``globals()``),
    with the assignment's library shortcuts hidden (:func:`library_hidden`).

    Returns one ``{"name", "passed", "reason"}`` dict per check; a check never raises.
    """
    results = []
    with library_hidden(assignment, namespace):
        for name, function in CHECKS[assignment]:
            try:
                function(namespace)
            except CheckFailed as err:
                results.append({"name": name, "passed": False, "reason": _one_line(err)})
            except Exception as err:  # a bug the check did not foresee still gives one line
                results.append({"name": name, "passed": False, "reason": f"{type(err).__name__}: {_one_line(err)}"})
            else:
                results.append({"name": name, "passed": True, "reason": ""})
    return results


# ------------------------------------------------------------------ helpers for checks


def _defined(ns: dict, name: str) -> Any:
    if name not in ns:
        raise CheckFailed(f"`{name}` is not defined (did its cell run without an error?)")
    value = ns[name]
    if value is Ellipsis:
        raise CheckFailed(f"`{name}` is still the placeholder `...`")
    return value


def _function(ns: dict, name: str) -> Callable:
    value = _defined(ns, name)
    if not callable(value):
        raise CheckFailed(f"`{name}` should be a function, got {type(value).__name__}")
    return value


def _call(ns: dict, name: str, *args, **kwargs) -> Any:
    function = _function(ns, name)
    try:
        return function(*args, **kwargs)
    except NotImplementedError:
        raise CheckFailed(f"`{name}` is not written yet (it raises NotImplementedError)") from None
    except CheckFailed as err:  # a library shortcut it called, hidden while the checks run
        raise CheckFailed(f"`{name}`: {err}") from None
    except Exception as err:
        raise CheckFailed(f"`{name}` raised {type(err).__name__}: {_one_line(err)}") from None


def _number(value: Any, what: str) -> float:
    import numbers

    import numpy as np

    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise CheckFailed(f"{what} should return a number, got {type(value).__name__}: {value!r:.60}")
    return float(value)


def _same(mine: float, ref: float, rtol: float = 1e-9, atol: float = 1e-9) -> bool:
    if math.isnan(ref) or math.isnan(mine):
        return math.isnan(ref) and math.isnan(mine)
    return abs(mine - ref) <= atol + rtol * abs(ref)


def _expect(mine: float, ref: float, what: str, rtol: float = 1e-9, atol: float = 1e-9, hint: str = "") -> None:
    if not _same(mine, ref, rtol, atol):
        extra = f"; {hint}" if hint else ""
        raise CheckFailed(f"{what}: got {mine:.6g}, expected {ref:.6g}{extra}")


def _triple(value: Any, what: str) -> tuple[float, float, float]:
    try:
        items = list(value)
    except TypeError:
        raise CheckFailed(f"{what} should return three numbers (estimate, lo, hi), got {value!r:.60}") from None
    if len(items) != 3:
        raise CheckFailed(f"{what} should return three numbers (estimate, lo, hi), got {len(items)} values")
    return tuple(_number(v, what) for v in items)  # type: ignore[return-value]


# ------------------------------------------------------------------ A1: energy, work, cost of transport

_GEAR = (85.0, 40.0, 20.0, 70.0, 40.0, 20.0) * 2


def _synthetic_rollout(steps=50, dt=0.05, mass=50.0, speed=2.0, ctrl=None, power=None):
    """An artificial episode whose measures are known in closed form."""
    import numpy as np

    from quadlab.measure.rollout import Rollout

    gear = np.array(_GEAR)
    ctrl = np.zeros((steps, 12)) if ctrl is None else np.asarray(ctrl, dtype=float)
    power = np.zeros((steps, 12)) if power is None else np.asarray(power, dtype=float)
    v = np.full(steps, float(speed))
    return Rollout(
        velocity=v,
        x_position=np.cumsum(v * dt),
        torso_height=np.full(steps, 0.6),
        ctrl=ctrl,
        torque=ctrl * gear,
        joint_power=power,
        foot_contact=np.zeros((steps, 4), dtype=bool),
        foot_force=np.zeros((steps, 4)),
        reward=-np.abs(v - 3.0) - 0.1 * np.sum(ctrl**2, axis=1),
        dt=dt,
        target_speed=3.0,
        energy_weight=0.1,
        mass=mass,
        gear=gear,
    )


@cache
def _fresh_rollouts() -> tuple:
    """Episodes the notebook did not use: the last recorded episode of a shipped trot run at
    5 m/s and a new random-action trot episode at 2 m/s. Without the shipped runs this raises
    ShippedResultsMissing, whose one line says how to get them."""
    import gymnasium as gym

    import quadlab
    from quadlab.analysis.shipped import shipped_run
    from quadlab.measure.rollout import load_rollouts, random_policy, run_episode
    from quadlab.runs.config import RunConfig

    out = [load_rollouts(shipped_run(RunConfig(gait="trot", target_speed=5.0, seed=1)) / "rollouts.npz")[-1]]
    env = gym.make(quadlab.ENV_ID, gait="trot", target_speed=2.0, episode_steps=80)
    out.append(run_episode(random_policy(env, seed=2024), env, seed=2024)[0])
    return tuple(out)


def _reference(r) -> dict[str, float]:
    """The grader's own measures of a rollout: Eq. 2 and 3, W+ and CoT, as quadlab.measure.metrics
    defines them (the library's are hidden while the checks run)."""
    import numpy as np

    from quadlab.sim.constants import G

    d = float(np.sum(np.asarray(r.velocity, dtype=float)) * r.dt)
    work = float(np.sum(np.maximum(np.asarray(r.joint_power, dtype=float), 0.0)) * r.dt)
    return {
        "distance": d,
        "energy_index": float(np.sum(np.asarray(r.ctrl, dtype=float) ** 2)),
        "positive_work": work,
        "cost_of_transport": work / (r.mass * G * d) if d > 0 else math.nan,
    }


def _against_reference(ns: dict, name: str) -> None:
    for k, r in enumerate(_fresh_rollouts()):
        mine = _number(_call(ns, name, r), f"`{name}`")
        _expect(mine, _reference(r)[name], f"`{name}` on fresh episode {k + 1} ({r.steps} steps)", rtol=1e-9)


@check("a1_energy", "energy_index is right on episodes the notebook never saw")
def _a1_energy_fresh(ns: dict) -> None:
    _against_reference(ns, "energy_index")


@check("a1_energy", "energy_index is Eq. 3: 0 when passive, 12 x T x c^2 for a constant command c, no dt")
def _a1_energy_properties(ns: dict) -> None:
    import dataclasses

    import numpy as np

    def ei(r, what):
        return _number(_call(ns, "energy_index", r), f"`energy_index` ({what})")

    _expect(ei(_synthetic_rollout(), "passive"), 0.0, "`energy_index` of a passive episode")
    half = _synthetic_rollout(steps=40, ctrl=np.full((40, 12), 0.5))
    _expect(ei(half, "constant 0.5"), 40 * 12 * 0.25, "`energy_index` of 40 steps of command 0.5 on every motor")
    rng = np.random.default_rng(11)
    c = rng.uniform(-0.5, 0.5, size=(60, 12))
    base = ei(_synthetic_rollout(steps=60, ctrl=c), "random commands")
    doubled = ei(_synthetic_rollout(steps=60, ctrl=2 * c), "doubled commands")
    _expect(doubled, 4 * base, "doubling every command should multiply the energy index by 4")
    fine = ei(dataclasses.replace(_synthetic_rollout(steps=60, ctrl=c), dt=0.01), "dt = 0.01")
    _expect(fine, base, "the energy index has no dt in it (Eq. 3), but changing dt changed it")


@check("a1_energy", "positive_work is right on episodes the notebook never saw")
def _a1_work_fresh(ns: dict) -> None:
    _against_reference(ns, "positive_work")


@check("a1_energy", "positive_work counts only positive power, in joules (power x dt)")
def _a1_work_properties(ns: dict) -> None:
    import numpy as np

    def pw(r, what):
        return _number(_call(ns, "positive_work", r), f"`positive_work` ({what})")

    steps, dt = 40, 0.05
    power = np.zeros((steps, 12))
    power[:, 0] = 100.0  # one motor pushes at 100 W ...
    power[:, 7] = -250.0  # ... another brakes at 250 W
    _expect(
        pw(_synthetic_rollout(steps=steps, dt=dt, power=power), "100 W and -250 W"),
        100.0 * steps * dt,
        "`positive_work` with one joint at +100 W and one at -250 W for 2 s (braking must not count)",
    )
    _expect(
        pw(_synthetic_rollout(steps=steps, dt=dt, power=-np.abs(power)), "all braking"),
        0.0,
        "`positive_work` when every joint only brakes",
    )
    _expect(
        pw(_synthetic_rollout(steps=steps, dt=dt / 2, power=power), "dt halved"),
        100.0 * steps * dt / 2,
        "`positive_work` should be proportional to dt (work = power x time)",
    )


@check("a1_energy", "cost_of_transport is right on episodes the notebook never saw")
def _a1_cot_fresh(ns: dict) -> None:
    _against_reference(ns, "cost_of_transport")


@check("a1_energy", "cost_of_transport is W+ / (m g d): P / (m g v) at constant power P and speed v")
def _a1_cot_closed_form(ns: dict) -> None:
    import numpy as np

    from quadlab.sim.constants import G

    power = np.zeros((50, 12))
    power[:, 2] = 300.0
    for mass, speed in ((50.0, 2.0), (100.0, 2.0), (50.0, 4.0)):
        r = _synthetic_rollout(steps=50, mass=mass, speed=speed, power=power)
        mine = _number(_call(ns, "cost_of_transport", r), "`cost_of_transport`")
        _expect(
            mine,
            300.0 / (mass * G * speed),
            f"`cost_of_transport` at 300 W, {mass:g} kg, {speed:g} m/s",
            rtol=1e-6,
            hint="distance is Eq. 2, the sum of v dt, and g is quadlab.sim.constants.G",
        )


@check("a1_energy", "cost_of_transport is NaN for a body that did not move forward")
def _a1_cot_nan(ns: dict) -> None:
    import numpy as np

    power = np.full((30, 12), 5.0)
    for speed in (0.0, -0.5):
        mine = _number(
            _call(ns, "cost_of_transport", _synthetic_rollout(steps=30, speed=speed, power=power)),
            "`cost_of_transport`",
        )
        if not math.isnan(mine):
            raise CheckFailed(f"`cost_of_transport` at speed {speed:g} m/s gave {mine:.4g}; expected NaN (d <= 0)")


@check("a1_energy", "the notebook's `comparison` table: your functions' values on `rollout` next to the library's")
def _a1_comparison(ns: dict) -> None:
    import pandas as pd

    table = _defined(ns, "comparison")
    rollout = _defined(ns, "rollout")
    if not isinstance(table, pd.DataFrame):
        raise CheckFailed(f"`comparison` should be a pandas DataFrame, got {type(table).__name__}")
    missing = [c for c in ("mine", "library") if c not in table.columns]
    if missing:
        raise CheckFailed(f"`comparison` has no column(s) {missing}; it has {list(table.columns)}")
    reference = _reference(rollout)
    for metric in ("energy_index", "positive_work", "cost_of_transport"):
        if metric not in table.index:
            raise CheckFailed(f"`comparison` has no row {metric!r}; its rows are {list(table.index)}")
        lib = _number(table.loc[metric, "library"], f"comparison.loc[{metric!r}, 'library']")
        mine = _number(table.loc[metric, "mine"], f"comparison.loc[{metric!r}, 'mine']")
        _expect(lib, reference[metric], f"comparison's library value of {metric} is not rollout_metrics(rollout)'s")
        own = _number(_call(ns, metric, rollout), f"`{metric}`")
        _expect(mine, own, f"comparison's 'mine' value of {metric} is not what your `{metric}` gives for `rollout`")
        _expect(own, reference[metric], f"your `{metric}` of `rollout` differs from the library's")


# ------------------------------------------------------------------ A2: a gait map with a phase delay


def _play(gait, actions):
    """The 12 controls a fresh mapper of ``gait`` produces for a sequence of actions."""
    import numpy as np

    mapper = gait.mapper()
    return np.array([np.array(mapper(a), dtype=float) for a in actions])


def _follows(controls, delay: int, sign: float, atol: float = 1e-9) -> bool:
    """The grader's own rule: right = sign x (left ``delay`` steps earlier), silent before."""
    import numpy as np

    controls = np.asarray(controls, dtype=float)
    expected = np.zeros_like(controls[:, 6:])
    expected[delay:] = sign * controls[: len(controls) - delay, :6]
    return bool(np.allclose(controls[:, 6:], expected, atol=atol, rtol=0))


def _rule(actions, delay: int, sign: float):
    """The grader's own map: left legs the action, right legs sign x the action ``delay``
    steps earlier, silent before (``make_gait`` is hidden while the checks run)."""
    import numpy as np

    actions = np.asarray(actions, dtype=float)
    out = np.zeros((len(actions), 12))
    out[:, :6] = actions
    out[delay:, 6:] = sign * actions[: len(actions) - delay]
    return out


def _actions(seed: int, steps: int = 40):
    import numpy as np

    return np.random.default_rng(seed).uniform(-1, 1, size=(steps, 6))


def _gait(ns: dict, name: str, delay: int):
    from quadlab.sim.gaits import GaitMap

    gait = _call(ns, name, delay)
    if not isinstance(gait, GaitMap):
        raise CheckFailed(f"`{name}({delay})` should return a quadlab GaitMap, got {type(gait).__name__}")
    if gait.action_dim != 6:
        raise CheckFailed(f"`{name}({delay})` takes {gait.action_dim} actions; the policy drives the 6 left motors")
    return gait


@check("a2_phase_delay", "delayed_copy(N) is a GaitMap with 6 actions and a delay of N steps")
def _a2_copy_shape(ns: dict) -> None:
    for delay in (1, 4, 15):
        gait = _gait(ns, "delayed_copy", delay)
        if gait.delayed is None or gait.delay != delay:
            raise CheckFailed(f"`delayed_copy({delay})` has delay {gait.delay} and delayed={gait.delayed is not None}")


@check("a2_phase_delay", "delayed_copy(N): left legs get the action, right legs the action N steps ago")
def _a2_copy_rule(ns: dict) -> None:
    import numpy as np

    for delay, seed in ((1, 1), (3, 2), (15, 3)):
        actions = _actions(seed)
        mine = _play(_gait(ns, "delayed_copy", delay), actions)
        ref = _rule(actions, delay, 1.0)
        if not np.allclose(mine, ref, atol=1e-12, rtol=0):
            t, i = (int(x) for x in np.argwhere(~np.isclose(mine, ref, atol=1e-12, rtol=0))[0])
            raise CheckFailed(
                f"with delay {delay}, control {i} at step {t} is {mine[t, i]:.4f}, "
                f"the library's delayed-gallop gives {ref[t, i]:.4f}"
            )


@check("a2_phase_delay", "delayed_trot(N): left legs get the action, right legs minus the action N steps ago")
def _a2_trot_rule(ns: dict) -> None:
    import numpy as np

    for delay, seed in ((0, 4), (1, 5), (2, 6), (7, 7)):
        actions = _actions(seed)
        out = _play(_gait(ns, "delayed_trot", delay), actions)
        if not np.allclose(out[:, :6], actions, atol=1e-12, rtol=0):
            raise CheckFailed(f"`delayed_trot({delay})`: the left controls are not the current action")
        if not np.allclose(out[delay:, 6:], -actions[: len(actions) - delay], atol=1e-12, rtol=0):
            raise CheckFailed(f"`delayed_trot({delay})`: the right controls are not minus the action {delay} steps ago")


@check("a2_phase_delay", "delayed_trot(N): right legs are silent for the first N steps of every episode")
def _a2_trot_start(ns: dict) -> None:
    import numpy as np

    delay = 5
    gait = _gait(ns, "delayed_trot", delay)
    mapper = gait.mapper()
    for episode in (1, 2):  # the second after reset(), as the environment does
        mapper.reset()
        out = np.array([np.array(mapper(a), dtype=float) for a in _actions(10 + episode, steps=12)])
        if np.any(np.abs(out[:delay, 6:]) > 1e-12):
            raise CheckFailed(
                f"episode {episode}: the right controls of `delayed_trot({delay})` are not zero in the "
                f"first {delay} steps (actions before the start count as zero)"
            )


def _rule_sequences():
    """Control sequences that follow the rule (delay, sign): a delayed gallop, a delayed trot,
    the trot and the gallop."""
    return [
        (_rule(_actions(21), 3, 1.0), 3, 1.0),
        (_rule(_actions(22), 5, -1.0), 5, -1.0),
        (_rule(_actions(23), 0, -1.0), 0, -1.0),
        (_rule(_actions(24), 0, 1.0), 0, 1.0),
    ]


def _verdict(ns: dict, controls, delay, sign) -> bool:
    import numpy as np

    value = _call(ns, "right_follows_left", controls.copy(), delay, sign)
    if not isinstance(value, (bool, np.bool_)):
        raise CheckFailed(f"`right_follows_left` should return True or False, got {type(value).__name__}")
    return bool(value)


@check("a2_phase_delay", "right_follows_left accepts control sequences that follow the rule")
def _a2_test_accepts(ns: dict) -> None:
    for controls, delay, sign in _rule_sequences():
        if not _verdict(ns, controls, delay, sign):
            raise CheckFailed(f"`right_follows_left` rejected a correct sequence (delay {delay}, sign {sign:+g})")


@check(
    "a2_phase_delay", "right_follows_left rejects an off-by-one delay, a wrong sign, one wrong entry, an early start"
)
def _a2_test_rejects(ns: dict) -> None:
    for controls, delay, sign in _rule_sequences():
        cases = [(controls, delay + 1, sign, "a delay one step too long"), (controls, delay, -sign, "the wrong sign")]
        if delay > 0:
            cases.append((controls, delay - 1, sign, "a delay one step too short"))
        bad = controls.copy()
        bad[-3, 9] += 0.01
        cases.append((bad, delay, sign, "one right control changed by 0.01"))
        if delay > 0:
            early = controls.copy()
            early[0, 6:] = 0.3
            cases.append((early, delay, sign, "right legs that move before the delay is over"))
        for c, d, s, why in cases:
            if _verdict(ns, c, d, s):
                raise CheckFailed(f"`right_follows_left` accepted {why} (true rule: delay {delay}, sign {sign:+g})")


@check("a2_phase_delay", "trot_delay is the whole number of control steps nearest to half a period")
def _a2_trot_delay(ns: dict) -> None:
    import numbers

    cases = [
        ((2.0, 0.05), 5),
        ((1.0, 0.05), 10),
        ((0.5, 0.05), 20),
        ((2.0, 0.01), 25),
        ((2.2, 0.05), 5),
        ((3.0, 0.05), 3),
    ]
    for (f, dt), expected in cases:
        got = _call(ns, "trot_delay", f, dt)
        if isinstance(got, bool) or not isinstance(got, numbers.Integral):
            raise CheckFailed(f"`trot_delay({f:g}, {dt:g})` should return an int, got {type(got).__name__} {got!r}")
        if got != expected:
            raise CheckFailed(f"`trot_delay({f:g}, {dt:g})` gave {got}, expected {expected} (half a period in steps)")


@check("a2_phase_delay", "delayed_trot(3) drives the environment: its applied controls follow the rule")
def _a2_env(ns: dict) -> None:
    import gymnasium as gym

    import quadlab
    from quadlab.measure.rollout import random_policy, run_episode

    delay = 3
    gait = _gait(ns, "delayed_trot", delay)
    env = gym.make(quadlab.ENV_ID, gait=gait, target_speed=3.0, episode_steps=60)
    if env.action_space.shape != (6,):
        raise CheckFailed(f"the environment with `delayed_trot({delay})` has actions {env.action_space.shape}")
    for seed in (7, 8):  # two episodes: the delay line must start empty in both
        rollout, _ = run_episode(random_policy(env, seed=seed), env, seed=seed)
        if not _follows(rollout.ctrl, delay, -1.0):
            raise CheckFailed(f"episode with seed {seed}: the applied controls (rollout.ctrl) break the rule")


@check("a2_phase_delay", "Task 5: `delayed_rollout` is the trot rhythm (seed 0) through your delayed trot, delay 3")
def _a2_task5(ns: dict) -> None:
    import gymnasium as gym
    import numpy as np

    import quadlab
    from quadlab.measure.rollout import Rollout, run_episode
    from quadlab.sim.gaits import GaitMap
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    env = _defined(ns, "delayed_env")
    rollout = _defined(ns, "delayed_rollout")
    if not isinstance(rollout, Rollout):
        raise CheckFailed(f"`delayed_rollout` should be the Rollout run_episode returns, got {type(rollout).__name__}")
    base = getattr(env, "unwrapped", env)
    gait, speed = getattr(base, "gait", None), getattr(base, "target_speed", None)
    if not isinstance(gait, GaitMap) or gait.delayed is None or gait.delay != 3:
        raise CheckFailed("`delayed_env` should run your delayed_trot(trot_delay(3.0)), a delay of 3 steps")
    if speed != 3.0:
        raise CheckFailed(f"`delayed_env` has target speed {speed}; the task asks for 3 m/s")
    steps = 200 if quadlab.is_quick() else 1000
    if rollout.steps != steps:
        raise CheckFailed(f"`delayed_rollout` has {rollout.steps} steps; an episode of STEPS = {steps} was asked for")
    if not _follows(rollout.ctrl, 3, -1.0):
        raise CheckFailed("the commands of `delayed_rollout` (its ctrl) break the rule of delay 3 and sign -1")
    eye, zero = np.eye(6), np.zeros((6, 6))
    trot3 = GaitMap("grader-delayed-trot", np.vstack([eye, zero]), delayed=np.vstack([zero, -eye]), delay=3)
    ref_env = gym.make(quadlab.ENV_ID, gait=trot3, target_speed=3.0, episode_steps=steps)
    ref, _ = run_episode(sine_policy(ref_env, **RHYTHMS["trot"]), ref_env, seed=0)
    if not (np.allclose(rollout.ctrl, ref.ctrl, atol=1e-9) and np.allclose(rollout.velocity, ref.velocity, atol=1e-9)):
        raise CheckFailed(
            "`delayed_rollout` is not the episode of sine_policy(delayed_env, **RHYTHMS['trot']) with seed 0"
        )


# ------------------------------------------------------------------ A3: intervals over seeds


def _t_reference(values, level):
    import numpy as np
    from scipy import stats

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    half = stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size)
    return float(v.mean()), float(v.mean() - half), float(v.mean() + half)


def _t(ns: dict, values, level=0.95):
    return _triple(_call(ns, "t_interval", values, level=level), "`t_interval`")


@check("a3_seeds", "t_interval is mean -+ t(n-1) s / sqrt(n) on fresh samples (n = 3, 5, 10; 90-99 %)")
def _a3_t_closed_form(ns: dict) -> None:
    import numpy as np

    rng = np.random.default_rng(31)
    for n in (3, 5, 10):
        values = rng.normal(2.0, 0.7, size=n)
        for level in (0.9, 0.95, 0.99):
            mine, ref = _t(ns, values, level), _t_reference(values, level)
            for part, m, r in zip(("estimate", "lo", "hi"), mine, ref):
                _expect(
                    m,
                    r,
                    f"`t_interval` {part} for {n} values at level {level:g}",
                    rtol=1e-7,
                    hint="use the sample standard deviation (ddof=1) and t with n - 1 degrees of freedom",
                )


@check("a3_seeds", "t_interval drops non-finite values; fewer than two values give NaN bounds")
def _a3_t_edges(ns: dict) -> None:
    import numpy as np

    clean = np.array([1.0, 3.0, 2.5])
    mine, ref = _t(ns, np.array([1.0, np.nan, 3.0, np.inf, 2.5])), _t_reference(clean, 0.95)
    for part, m, r in zip(("estimate", "lo", "hi"), mine, ref):
        _expect(m, r, f"`t_interval` {part} of [1, nan, 3, inf, 2.5] (should equal that of [1, 3, 2.5])", rtol=1e-7)
    est, lo, hi = _t(ns, np.array([4.0]))
    if not (_same(est, 4.0) and math.isnan(lo) and math.isnan(hi)):
        raise CheckFailed(f"`t_interval([4.0])` gave ({est:.4g}, {lo:.4g}, {hi:.4g}); expected (4, nan, nan)")
    est, lo, hi = _t(ns, np.array([]))
    if not (math.isnan(est) and math.isnan(lo) and math.isnan(hi)):
        raise CheckFailed(f"`t_interval([])` gave ({est:.4g}, {lo:.4g}, {hi:.4g}); expected (nan, nan, nan)")


@check("a3_seeds", "the 95 % interval of 3 seeds covers the true mean 93-97 % of the time (2000 samples)")
def _a3_t_coverage(ns: dict) -> None:
    import numpy as np

    samples = np.random.default_rng(32).normal(1.7, 0.4, size=(2000, 3))
    hits = 0
    for s in samples:
        _, lo, hi = _t(ns, s)
        hits += lo <= 1.7 <= hi
    coverage = hits / len(samples)
    if not 0.93 <= coverage <= 0.97:
        raise CheckFailed(f"coverage {coverage:.1%}; a normal (z) quantile instead of t would give about 81 %")


@check("a3_seeds", "t_interval follows a change of units: a x + b gives a (interval) + b")
def _a3_t_units(ns: dict) -> None:
    import numpy as np

    values = np.random.default_rng(33).normal(0.0, 1.0, size=6)
    base = _t(ns, values)
    scaled = _t(ns, 2.5 * values - 3.0)
    for part, m, r in zip(("estimate", "lo", "hi"), scaled, base):
        _expect(m, 2.5 * r - 3.0, f"`t_interval` {part} of 2.5 x - 3", rtol=1e-7)


def _welch_reference(a, b, level=0.95):
    """Welch's interval of mean(a) - mean(b) from its formula, with the Welch-Satterthwaite df."""
    import numpy as np
    from scipy import stats

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    diff = float(a.mean() - b.mean())
    half = float(stats.t.ppf(0.5 + level / 2, df) * np.sqrt(va + vb))
    return diff, diff - half, diff + half


def _welch(ns: dict, a, b, level=0.95):
    return _triple(_call(ns, "welch_interval", a, b, level=level), "`welch_interval`")


@check("a3_seeds", "welch_interval matches Welch's t interval of mean(a) - mean(b)")
def _a3_welch(ns: dict) -> None:
    import numpy as np

    rng = np.random.default_rng(34)
    a, b = rng.normal(5.0, 1.0, size=3), rng.normal(3.0, 3.0, size=5)
    for level in (0.95, 0.9):
        mine, ref = _welch(ns, a, b, level), _welch_reference(a, b, level)
        for part, m, r in zip(("difference", "lo", "hi"), mine, ref):
            _expect(
                m,
                r,
                f"`welch_interval` {part} at level {level:g}",
                rtol=1e-7,
                hint="mean(a) - mean(b), with the Welch-Satterthwaite degrees of freedom",
            )


def _synthetic_history(seed: int = 35):
    """A tidy history in load_history's layout: 4 runs, 12 evaluations of 3 episodes each."""
    import numpy as np
    import pandas as pd

    rng = np.random.default_rng(seed)
    rows = []
    for condition in ("gallop-v3-default", "trot-v3-default"):
        for s in (0, 1):
            run_id = f"{condition}-s{s}-grader"
            for k in range(12):
                for episode in range(3):
                    rows.append(
                        {
                            "run_id": run_id,
                            "condition": condition,
                            "gait": condition.split("-")[0],
                            "target_speed": 3.0,
                            "springs": "default",
                            "seed": s,
                            "timesteps": 1000 * (k + 1),
                            "wall_time": 10.0 * k,
                            "episode": episode,
                            "eval_seed": episode,
                            "distance": 10.0 * k + rng.normal(0, 3),
                            "energy_index": 100 * k + rng.normal(0, 9),
                        }
                    )
    return pd.DataFrame(rows)


def _run_values(ns: dict, history, metric, window):
    import pandas as pd

    out = _call(ns, "run_level_values", history.copy(), metric, window=window)
    if not isinstance(out, pd.DataFrame):
        raise CheckFailed(f"`run_level_values` should return a DataFrame, got {type(out).__name__}")
    missing = [c for c in ("run_id", "condition", "seed", "value") if c not in out.columns]
    if missing:
        raise CheckFailed(f"`run_level_values` returned no column(s) {missing}")
    if out["run_id"].duplicated().any():
        raise CheckFailed("`run_level_values` returned more than one row for a run (seeds are the unit)")
    return out.set_index("run_id")["value"].astype(float)


def _run_level_reference(history, metric: str, window: int):
    """Per run_id, the mean of ``metric`` over the episodes of the run's last ``window`` evaluations."""
    rank = history.groupby("run_id")["timesteps"].rank(method="dense", ascending=False)
    return history[rank <= window].groupby("run_id")[metric].mean()


@check("a3_seeds", "run_level_values: one value per run, the mean of its last `window` evaluations")
def _a3_run_values(ns: dict) -> None:
    history = _synthetic_history()
    for metric, window in (("distance", 1), ("energy_index", 4), ("distance", 30)):
        ref = _run_level_reference(history, metric, window)
        shuffled = history.sample(frac=1.0, random_state=window)  # rows in any order
        mine = _run_values(ns, shuffled, metric, window)
        if set(mine.index) != set(ref.index):
            raise CheckFailed(f"`run_level_values` gave runs {sorted(mine.index)}, expected {sorted(ref.index)}")
        for run_id, r in ref.items():
            _expect(
                float(mine[run_id]),
                float(r),
                f"`run_level_values` of {metric} (window {window}) for {run_id}",
                rtol=1e-9,
                hint="average every episode of the run's last `window` evaluations (by timesteps)",
            )


def _interval_table(ns: dict, run_values, level=0.95):
    import pandas as pd

    table = _call(ns, "interval_table", run_values.copy(), level=level)
    if not isinstance(table, pd.DataFrame):
        raise CheckFailed(f"`interval_table` should return a DataFrame, got {type(table).__name__}")
    missing = [c for c in ("n_seeds", "mean", "lo", "hi") if c not in table.columns]
    if missing:
        raise CheckFailed(f"`interval_table` has no column(s) {missing}; it has {list(table.columns)}")
    return table


def _expect_table(table, run_values, level, what) -> None:
    import numpy as np

    for condition, group in run_values.groupby("condition"):
        if condition not in table.index:
            raise CheckFailed(f"{what} has no row for condition {condition!r} (index: conditions)")
        values = group["value"].to_numpy(dtype=float)
        n = int(np.isfinite(values).sum())
        if int(table.loc[condition, "n_seeds"]) != n:
            raise CheckFailed(
                f"{what}: n_seeds of {condition} is {table.loc[condition, 'n_seeds']}, but it has {n} runs with a value"
            )
        ref = _t_reference(values, level) if n >= 2 else (float(np.nanmean(values)), math.nan, math.nan)
        for part, r in zip(("mean", "lo", "hi"), ref):
            _expect(_number(table.loc[condition, part], what), r, f"{what}: {part} of {condition}", rtol=1e-7)


@check("a3_seeds", "interval_table: per condition, the number of seeds with a value and their t interval")
def _a3_interval_table(ns: dict) -> None:
    import numpy as np
    import pandas as pd

    rng = np.random.default_rng(36)
    rows = [
        {"run_id": f"{c}-s{s}", "condition": c, "seed": s, "value": rng.normal(mu, 1.0)}
        for c, mu, n in (("gallop-v3-default", 3.0, 3), ("trot-v3-default", 5.0, 5), ("none-v3-default", 1.0, 1))
        for s in range(n)
    ]
    run_values = pd.DataFrame(rows)
    run_values.loc[run_values["run_id"] == "trot-v3-default-s4", "value"] = np.nan  # a run that gave no value
    for level in (0.95, 0.9):
        _expect_table(_interval_table(ns, run_values, level), run_values, level, f"`interval_table` (level {level:g})")


@check("a3_seeds", "the study: `summary` is interval_table's answer for the shipped SAC runs, 3 seeds each")
def _a3_study(ns: dict) -> None:
    import pandas as pd

    run_values = _defined(ns, "run_values")
    summary = _defined(ns, "summary")
    if not isinstance(run_values, pd.DataFrame) or not isinstance(summary, pd.DataFrame):
        raise CheckFailed("`run_values` and `summary` should both be DataFrames")
    if "run_id" not in run_values.columns or run_values["run_id"].duplicated().any():
        raise CheckFailed("`run_values` should have one row per run (a run_id column without repeats)")
    seeds = run_values.groupby("condition")["seed"].nunique()
    if len(seeds) < 2 or seeds.min() < 3:
        raise CheckFailed(f"`run_values` should hold the SAC runs, three seeds per condition; got {seeds.to_dict()}")
    ref = _sac_run_values()
    mine = run_values.set_index("run_id")
    if set(mine.index) != set(ref.index):
        raise CheckFailed(f"`run_values` has {len(mine)} runs; expected the {len(ref)} SAC runs of trot-gallop")
    for run_id, row in ref.iterrows():
        if mine.loc[run_id, "condition"] != row["condition"]:
            raise CheckFailed(f"`run_values` gives {run_id} the condition {mine.loc[run_id, 'condition']!r}")
        _expect(
            _number(mine.loc[run_id, "value"], "`run_values`"),
            row["value"],
            f"`run_values` of {run_id}",
            rtol=1e-9,
            hint="the run's energy index, averaged over the episodes of its last 10 evaluations",
        )
    _expect_table(summary, run_values, 0.95, "`summary`")


@cache
def _sac_run_values():
    """The grader's own run-level energy index of the shipped SAC runs (index run_id; condition, value)."""
    import pandas as pd

    from quadlab.analysis.shipped import load_experiment

    history = load_experiment("trot-gallop").history
    values = _run_level_reference(history, "energy_index", 10)
    conditions = history.groupby("run_id")["condition"].first()
    return pd.DataFrame({"condition": conditions[values.index], "value": values})


_STUDY = ("gallop-v3-default", "trot-v3-default")  # `difference` is the first minus the second


@check("a3_seeds", "`difference`: your welch_interval of the gallop's run values minus the trot's, at 3 m/s")
def _a3_difference(ns: dict) -> None:
    import pandas as pd

    difference = _triple(_defined(ns, "difference"), "`difference`")
    run_values = _defined(ns, "run_values")
    if not isinstance(run_values, pd.DataFrame) or not {"condition", "value"} <= set(run_values.columns):
        raise CheckFailed("`run_values` should be run_level_values' DataFrame (columns condition and value)")
    groups = [run_values.loc[run_values["condition"] == c, "value"].to_numpy(dtype=float) for c in _STUDY]
    if min(len(g) for g in groups) < 2:
        raise CheckFailed(f"`run_values` should hold two or more runs of each of {list(_STUDY)}")
    own = _welch(ns, *groups)
    ref_values = _sac_run_values()
    ref = _welch_reference(*(ref_values.loc[ref_values["condition"] == c, "value"] for c in _STUDY))
    flipped = all(_same(m, -r, rtol=1e-7) for m, r in zip(difference, (ref[0], ref[2], ref[1])))
    for part, m, o, r in zip(("estimate", "lo", "hi"), difference, own, ref):
        _expect(m, o, f"`difference` {part} is not that of your welch_interval(gallop values, trot values)", rtol=1e-9)
        hint = "that is the trot minus the gallop" if flipped else f"{_STUDY[0]} minus {_STUDY[1]}"
        _expect(m, r, f"`difference` {part}", rtol=1e-7, hint=hint)


@check("a3_seeds", "your own PPO runs: two or more conditions of two or more seeds, one value per run")
def _a3_own_runs(ns: dict) -> None:
    import pandas as pd

    from quadlab.runs.config import RunConfig

    configs = _defined(ns, "my_configs")
    if not isinstance(configs, (list, tuple)) or not all(isinstance(c, RunConfig) for c in configs):
        raise CheckFailed("`my_configs` should be a list of RunConfig")
    if any(c.algo != "ppo" for c in configs):
        raise CheckFailed("every run in `my_configs` should use the fast learner (algo='ppo')")
    seeds: dict[str, set] = {}
    for c in configs:
        seeds.setdefault(c.condition, set()).add(c.seed)
    if len(seeds) < 2 or min(len(s) for s in seeds.values()) < 2:
        raise CheckFailed(
            f"`my_configs` should cover 2+ conditions with 2+ seeds each; got "
            f"{ {k: sorted(v) for k, v in seeds.items()} }"
        )
    trained = _defined(ns, "trained")
    values = _defined(ns, "my_run_values")
    if not isinstance(values, pd.DataFrame) or "run_id" not in values.columns:
        raise CheckFailed("`my_run_values` should be run_level_values' DataFrame of your runs")
    if sorted(values["run_id"]) != sorted(c.run_id for c in trained):
        raise CheckFailed(f"`my_run_values` has {len(values)} rows for {len(trained)} trained runs (one per run)")


# A number as a reader writes it: an optional minus sign (not a dash between two numbers),
# thousands separated by commas or not, decimals, an exponent.
_NUMBER = re.compile(
    r"(?<![\w.,])(?P<sign>[-\u2212])?(?P<int>\d{1,3}(?:,\d{3})+(?!\d|,\d)|\d+)(?P<frac>\.\d+)?(?:[eE](?P<exp>[-+]?\d+))?"
)
_OVERCLAIM = re.compile(
    r"\b(?:prov(?:e|es|ed|en|ing)|proof|certain(?:ty)?|definitive(?:ly)?|conclusive(?:ly)?|guarantee[sd]?|"
    r"undeniabl[ye]|indisputabl[ye]|beyond (?:any |all |a |reasonable )*doubts?|without (?:any |a )?doubts?)\b",
    re.IGNORECASE,
)
_NEGATION = re.compile(r"\b(?:not|no|never|cannot|nor|hardly|without)\b|n't\b", re.IGNORECASE)
_SAYS_IN = re.compile(r"\b(?:contain|include|cover|straddle|span|cross)\w*\s+(?:the\s+value\s+)?(?:zero|0)\b", re.I)
_SAYS_OUT = re.compile(r"\b(?:exclud\w*|rul\w*\s+out)\s+(?:the\s+value\s+)?(?:zero|0|no\s+difference)\b", re.I)


def _quoted(text: str) -> list[tuple[float, int]]:
    """The numbers a text quotes, each with the decimal place of its last written digit."""
    out = []
    for m in _NUMBER.finditer(text):
        exp = int(m["exp"] or 0)
        value = float(m["int"].replace(",", "") + (m["frac"] or "")) * 10.0**exp
        out.append((-value if m["sign"] else value, len(m["frac"] or ".") - 1 - exp))
    return out


def _reads_as(quoted: float, decimals: int, value: float) -> bool:
    """Whether ``quoted`` is ``value`` as a reader rounds it: within 1 %, or to its last written digit."""
    return abs(quoted - value) <= max(0.01 * abs(value), 0.5 * 10.0**-decimals) * (1 + 1e-9)


def _negated(text: str, start: int) -> bool:
    return bool(_NEGATION.search(" ".join(text[:start].split()[-4:])))


@check("a3_seeds", "`interpretation` quotes the estimate and bounds of `difference`, reads zero right, claims no proof")
def _a3_interpretation(ns: dict) -> None:
    text = _defined(ns, "interpretation")
    if not isinstance(text, str):
        raise CheckFailed(f"`interpretation` should be a string, got {type(text).__name__}")
    words = text.split()
    if len(words) < 15 or "..." in text or "TODO" in text.upper():
        raise CheckFailed(f"`interpretation` has {len(words)} words; write one or two full sentences")
    if not re.search(r"\d", text):
        raise CheckFailed("`interpretation` quotes no number; say what the estimate and the interval are")
    if "difference" not in ns:
        raise CheckFailed("`interpretation` is read against `difference`, which is not defined")
    d, lo, hi = _triple(ns["difference"], "`difference`")
    quoted = _quoted(text)
    missing = []
    if not any(_reads_as(abs(q), k, abs(d)) for q, k in quoted):
        missing.append(f"the estimate {d:,.4g}")
    for part, x in (("lower bound", lo), ("upper bound", hi)):
        if math.isfinite(x) and not any(_reads_as(q, k, x) for q, k in quoted):
            missing.append(f"the {part} {x:,.4g}")
    if missing:
        shown = ", ".join(f"{q:g}" for q, _ in quoted[:8])
        raise CheckFailed(
            f"`interpretation` does not quote {' and '.join(missing)} of `difference` "
            f"(bounds with their sign); the numbers it quotes: {shown}"
        )
    for m in _OVERCLAIM.finditer(text):
        if not _negated(text, m.start()):
            raise CheckFailed(f"`interpretation` claims proof ({m.group(0)!r}); a few seeds prove nothing")
    says_in = [not _negated(text, m.start()) for m in _SAYS_IN.finditer(text)]  # True: "it contains zero"
    says_in += [_negated(text, m.start()) for m in _SAYS_OUT.finditer(text)]
    contains = lo <= 0 <= hi
    if any(said != contains for said in says_in):
        truth, claim = ("contains", "it does not") if contains else ("excludes", "it contains it")
        raise CheckFailed(f"the interval [{lo:,.4g}, {hi:,.4g}] {truth} zero, but `interpretation` says {claim}")


# ------------------------------------------------------------------ executing a notebook


def assignment_of(path: Path, nb: dict | None = None) -> str | None:
    """The assignment a notebook belongs to: its metadata, else the start of its file name."""
    if nb is not None:
        name = nb.get("metadata", {}).get("quadlab", {}).get("assignment")
        if name in CHECKS:
            return name
    stem = path.stem.lower()
    for name in ASSIGNMENTS:
        if stem.startswith(name.split("_")[0]):
            return name
    return None


def _kernel_env() -> dict[str, str]:
    env = dict(os.environ)
    env["QUADLAB_QUICK"] = "1"
    env["MUJOCO_GL"] = "egl"
    env["MPLBACKEND"] = "Agg"  # figures are drawn but never shown: the grade does not look at them
    env["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"  # quiets a debugger warning of ipykernel
    return env


def _cell_errors(cells) -> list[str]:
    errors = []
    for index, cell in enumerate(cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                # a missing shipped-results folder: show its message, which says how to get them
                why = f": {_one_line(out.get('evalue', ''))}" if out.get("ename") == "ShippedResultsMissing" else ""
                errors.append(f"cell {index} ({out.get('ename', 'error')}{why})")
    return errors


def grade_notebook(path: str | Path, timeout: int = CELL_TIMEOUT, executed: str | Path | None = None) -> Report:
    """Execute one notebook in a fresh kernel and run its assignment's checks there.

    With ``executed`` (a folder), the executed notebook, outputs and all, is written there.
    """
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    path = Path(path)
    start = time.perf_counter()
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as err:
        return Report(path, assignment_of(path), problem=f"cannot read the notebook ({_one_line(err)})")
    assignment = assignment_of(path, nb)
    report = Report(path, assignment)
    if assignment is None:
        report.problem = f"not an assignment notebook (no metadata.quadlab.assignment; names start {ASSIGNMENTS})"
        report.checks = [CheckResult("identify the assignment", False, report.problem)]
        return report
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        allow_errors=True,
        resources={"metadata": {"path": str(path.resolve().parent)}},
    )
    probe = (
        "import importlib.util as _gu, json as _gj, sys as _gs\n"
        f"_gspec = _gu.spec_from_file_location('_quadlab_grade', {str(Path(__file__).resolve())!r})\n"
        "_gmod = _gu.module_from_spec(_gspec)\n"
        "_gs.modules['_quadlab_grade'] = _gmod\n"
        "_gspec.loader.exec_module(_gmod)\n"
        f"print({_MARKER!r} + _gj.dumps(_gmod.run_checks({assignment!r}, globals())))\n"
    )
    results: list[dict] | None = None
    where = "the notebook"
    try:
        with client.setup_kernel(env=_kernel_env(), stderr=subprocess.DEVNULL):
            for index, cell in enumerate(nb.cells):
                if cell.cell_type == "code":
                    where = f"cell {index}"
                    client.execute_cell(cell, index)
            where = "the checks"
            nb.cells.append(nbformat.v4.new_code_cell(probe))
            client.execute_cell(nb.cells[-1], len(nb.cells) - 1)
            stdout = "".join(
                out.get("text", "")
                for out in nb.cells[-1].get("outputs", [])
                if out.get("output_type") == "stream" and out.get("name") == "stdout"
            )
            if _MARKER in stdout:
                results = json.loads(stdout.split(_MARKER, 1)[1].strip().splitlines()[0])
            else:
                errors = _cell_errors([nb.cells[-1]])
                report.problem = "the checks did not run" + (f": {errors[0]}" if errors else "")
    except CellTimeoutError:
        report.problem = f"{where} ran longer than {timeout} s, so the notebook was stopped there"
    except DeadKernelError:
        report.problem = f"the kernel died while running {where}"
    except Exception as err:
        report.problem = f"the notebook could not be run ({type(err).__name__}: {_one_line(err)})"
    if nb.cells and nb.cells[-1].get("source") == probe:
        nb.cells.pop()
    report.cell_errors = _cell_errors(nb.cells)
    if executed is not None:
        Path(executed).mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, Path(executed) / path.name)
    if results is None:
        results = [{"name": name, "passed": False, "reason": report.problem} for name, _ in CHECKS[assignment]]
    report.checks = [CheckResult(r["name"], bool(r["passed"]), r.get("reason", "")) for r in results]
    report.seconds = time.perf_counter() - start
    return report


def default_notebooks(solutions: bool = False) -> list[Path]:
    """The three templates (or, with ``solutions``, the three solutions), in order."""
    folder = SOLUTIONS if solutions else HERE
    return [folder / f"{name}.ipynb" for name in ASSIGNMENTS]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Grade assignment notebooks by running them and checking behaviour.")
    parser.add_argument("notebooks", nargs="*", type=Path, help="notebooks to grade (default: the templates)")
    parser.add_argument("--solutions", action="store_true", help="grade the instructor solutions in solutions/")
    parser.add_argument(
        "--timeout", type=int, default=CELL_TIMEOUT, help="seconds a cell may run (default: %(default)s)"
    )
    parser.add_argument("--executed", type=Path, metavar="DIR", help="also write the executed notebooks into DIR")
    args = parser.parse_args(argv)
    if args.solutions and args.notebooks:
        parser.error("give either --solutions or notebooks, not both")
    paths = args.notebooks or default_notebooks(args.solutions)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        parser.error(f"no such notebook: {', '.join(missing)}")
    reports = []
    for path in paths:
        report = grade_notebook(path, timeout=args.timeout, executed=args.executed)
        print("\n".join(report.lines()), flush=True)
        reports.append(report)
    passed = sum(r.n_passed for r in reports)
    total = sum(len(r.checks) for r in reports)
    print(f"total: {passed}/{total} checks pass in {len(reports)} notebook(s)")
    return 0 if all(r.passed for r in reports) else 1


if __name__ == "__main__":
    sys.exit(main())
