"""Property-based tests (hypothesis) of what reads untrusted input: scenarios and inbound messages.

Scenario mappings (the shipped scenarios, mutated: keys dropped, renamed, inserted at any depth,
values replaced by random YAML values such as NaN, inf, huge integers, strings, lists and None) and
`--set` assignments (random dotted keys and values) either resolve into a RunSpec or are refused
by a ScenarioError of one line that starts with the field it names; never another exception,
never a numpy warning (it would print more lines), never a hang (TIME_LIMIT_S). The message checks
of `sync_control.ros.convert` either give a valid value or raise ValueError.

The examples derive from a fixed seed (`derandomize`), so every run checks the same corpus:
EXAMPLES mutated scenarios, SET_EXAMPLES lists of --set assignments, MESSAGE_EXAMPLES of each
message check; nothing is stored between runs (`database=None`).
"""

import copy
import signal
import warnings
from contextlib import contextmanager

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from sync_msgs.msg import DesiredState, SyncError

from support import SCENARIOS
from sync_control.core.fields import field_path
from sync_control.core.laws import LAWS
from sync_control.core.plans import PLANS
from sync_control.core.plans.shapes import SHAPES
from sync_control.core.regressors import REGRESSORS
from sync_control.core.tasks import TASKS
from sync_control.ros.convert import desired_from_msg, effort_from_msg, signal_from_msg, state_from_msg
from sync_sim.plants import AXIS_PRESETS, MOBILE_PRESETS, PLANT_KINDS
from sync_tools.scenario import TOP_LEVEL, RunSpec, ScenarioError, ScenarioLoader, load, validate

EXAMPLES = 2500
SET_EXAMPLES = 1200
MESSAGE_EXAMPLES = 800
TIME_LIMIT_S = 20.0
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

FILES = sorted(SCENARIOS.glob("*.yaml"))
RAW = {path.name: yaml.load(path.read_text(), Loader=ScenarioLoader) for path in FILES}


def _keys(node, out: set) -> set:
    """Every mapping key in a scenario, for keys the mutations insert and rename to."""
    if isinstance(node, dict):
        for key, value in node.items():
            out.add(key)
            _keys(value, out)
    elif isinstance(node, list):
        for value in node:
            _keys(value, out)
    return out


# Names the readers look up, so that mutations reach past the first `is not one of`.
NAMES = sorted(
    {
        *PLANS,
        *SHAPES,
        *PLANT_KINDS,
        *TASKS,
        *REGRESSORS,
        *LAWS,
        *AXIS_PRESETS,
        *MOBILE_PRESETS,
        "setpoint",
        "rest_to_rest",
        "trapezoidal",
        "cubic",
        "exponential",
        "point_mass",
        "diff_drive",
        "planar_arm",
        "planar_2link",
        "crs_a460_3dof",
        "tool",
        "base_link",
        "auto",
        "none",
        "hold",
        "virtual",
        "rk4",
        "lockstep",
        "realtime",
        "Theorem 3.2",
        "1e9",
        "abc",
        "",
    }
)
KEYS = sorted({str(k) for raw in RAW.values() for k in _keys(raw, set())})
LEAVES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 30),
    st.integers(),
    st.sampled_from([10**400, -(10**400), 2**63, 1e308, -1e308, 5e-324, 1e9, -2e5]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(NAMES),
)
NEW_KEYS = st.one_of(st.sampled_from(KEYS), st.text(max_size=10), st.integers(-1, 3), st.none())
VALUES = st.recursive(
    LEAVES, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(NEW_KEYS, inner, max_size=4), max_leaves=10
)


@contextmanager
def _time_limit(seconds: float):
    """A TimeoutError instead of a hang (SIGALRM; the tests run in their process's main thread)."""

    def expire(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _resolve_or_refuse(call):
    """The RunSpec `call` returns, or the one-line message it is refused with; any other exception,
    or a RuntimeWarning (numpy's overflow, division by zero), fails the test."""
    with warnings.catch_warnings(), _time_limit(TIME_LIMIT_S):
        warnings.simplefilter("error", RuntimeWarning)
        try:
            spec = call()
        except ScenarioError as err:
            message = str(err)
            assert "\n" not in message and message, repr(message)
            return message
    assert isinstance(spec, RunSpec)
    return None


def _slots(node, out: list) -> list:
    """Every (container, key or index) of a scenario, at any depth."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in list(items):
        out.append((node, key))
        _slots(value, out)
    return out


def _mutate(data, rnd, raw: dict) -> None:
    """One change anywhere: drop, rename or insert a key (or list item), replace a value, or scale a
    number (which keeps the scenario's shape, so more of it gets read). Where and which by `rnd`
    (uniform over the scenario's slots, where hypothesis would favour the first)."""
    node, key = rnd.choice(_slots(raw, []))
    change = rnd.choice(["drop", "rename", "insert", "replace", "replace", "scale", "scale"])
    # Only numbers a double holds: scaling a huge integer by a float would raise here, in the test.
    number = isinstance(node[key], (int, float)) and not isinstance(node[key], bool) and abs(node[key]) <= 1e300
    if change == "scale" and number:
        node[key] = node[key] * rnd.choice([0, -1, 0.5, 2, 1e-9, 1e9, 1e300]) + rnd.choice([0, 0, 1])
    elif change == "drop":
        del node[key]
    elif change == "rename" and isinstance(node, dict):
        node[data.draw(NEW_KEYS, label="new name")] = node.pop(key)
    elif change == "insert" and isinstance(node, dict):
        node[data.draw(NEW_KEYS, label="new key")] = data.draw(VALUES, label="value")
    elif change == "insert":
        node.insert(rnd.randint(0, len(node)), data.draw(VALUES, label="value"))
    else:
        node[key] = data.draw(VALUES, label="value")


def _names_a_field(message: str, top_keys) -> bool:
    """The message starts with what it is about: a top-level field (and the path under it), a key
    the scenario has (as `field_path` shows it), or the scenario itself."""
    return message.startswith(("the scenario", *TOP_LEVEL, *(field_path("", k) for k in top_keys)))


@FUZZ
@given(st.data(), st.randoms(use_true_random=True))
def test_mutated_scenarios_resolve_or_are_refused_naming_the_field(data, rnd):
    raw = copy.deepcopy(RAW[rnd.choice(sorted(RAW))])
    for _ in range(rnd.choice([1, 1, 2, 3])):
        _mutate(data, rnd, raw)
    message = _resolve_or_refuse(lambda: validate(raw))
    assert message is None or _names_a_field(message, raw), message


SET_KEYS = st.lists(
    st.one_of(st.sampled_from(KEYS), st.sampled_from(["0", "1", "2", "19", "-1", "²", "01"]), st.text(max_size=6)),
    min_size=1,
    max_size=5,
).map(".".join)
SET_VALUES = st.one_of(
    VALUES.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip()),
    st.sampled_from(
        [
            "1e9",
            "1E-3",
            "-2e5",
            "abc",
            "[",
            "{a: 1",
            "&a [*a]",
            "2024-13-01",
            "1" * 5000,
            ".nan",
            "!!binary aGk=",
            "!!set {a}",
            "!!pairs [a: 1]",
            "[" * 500 + "]" * 500,
            "'x\ny'",
            "\x07",
        ]
    ),
    st.text(max_size=20),
)


@settings(FUZZ, max_examples=SET_EXAMPLES)
@given(
    st.sampled_from([path.name for path in FILES]),
    st.lists(st.tuples(SET_KEYS, st.sampled_from(["=", "=", ""]), SET_VALUES).map("".join), min_size=1, max_size=3),
)
def test_set_assignments_resolve_or_are_refused_naming_the_field(name, assignments):
    path = SCENARIOS / name
    message = _resolve_or_refuse(lambda: load(path, assignments))
    if message is not None:
        assert message.startswith(f"{path}: "), message
        rest = message[len(f"{path}: ") :]
        assert rest.startswith("--set") or _names_a_field(
            rest, [a.partition("=")[0].split(".")[0] for a in assignments]
        ), message


FLOATS = st.floats(allow_nan=True, allow_infinity=True)
MESSAGES = settings(max_examples=MESSAGE_EXAMPLES, deadline=None, derandomize=True, database=None)


@st.composite
def _arrays(draw, n_dof: int, count: int) -> list[list[float]]:
    """`count` float arrays, each n_dof long or of a random length, with NaN and inf among their values."""
    return [
        draw(st.lists(FLOATS, min_size=length, max_size=length))
        for length in draw(st.lists(st.one_of(st.just(n_dof), st.integers(0, 8)), min_size=count, max_size=count))
    ]


def _valid_or_value_error(call, arrays_of) -> None:
    """`call` gives a value whose arrays (`arrays_of(value)`, each with its expected length) are finite
    and of that length, or raises ValueError."""
    try:
        value = call()
    except ValueError:
        return
    for array, length in arrays_of(value):
        assert isinstance(array, np.ndarray) and array.shape == (length,) and np.all(np.isfinite(array))


@MESSAGES
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), _arrays(n, 1))))
def test_effort_messages_are_valid_or_refused(case):
    n_dof, (effort,) = case
    msg = JointState(effort=effort)
    _valid_or_value_error(lambda: effort_from_msg(msg, n_dof), lambda tau: [(tau, n_dof)])


@MESSAGES
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), _arrays(n, 2))))
def test_state_messages_are_valid_or_refused(case):
    n_dof, (position, velocity) = case
    msg = JointState(position=position, velocity=velocity)
    _valid_or_value_error(lambda: state_from_msg(msg, n_dof), lambda s: [(s.q, n_dof), (s.v, n_dof)])


@MESSAGES
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), _arrays(n, 4))))
def test_signal_messages_are_valid_or_refused(case):
    n_dof, (e, w, w_dot, z) = case
    msg = SyncError(e=e, w=w, w_dot=w_dot, z=z)
    _valid_or_value_error(
        lambda: signal_from_msg(msg, n_dof),
        lambda s: [
            (s.e, n_dof),
            (s.w, n_dof),
            (s.w_dot, n_dof),
            # z: empty, or one, two or three values per DOF (the master-slave q, q', a_r)
            (s.z, s.z.size if s.z.size in (0, n_dof, 2 * n_dof, 3 * n_dof) else -1),
        ],
    )


@MESSAGES
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), _arrays(n, 6))))
def test_desired_messages_are_valid_or_refused(case):
    n_dof, arrays = case
    fields = ("x", "x_dot", "x_ddot", "c", "c_dot", "c_ddot")
    msg = DesiredState(**dict(zip(fields, arrays)))
    _valid_or_value_error(
        lambda: desired_from_msg(msg, n_dof),
        lambda samples: [(getattr(d, name), n_dof) for d in samples for name in fields],
    )
