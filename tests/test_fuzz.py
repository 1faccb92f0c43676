"""Bad-input fuzzing of the public API with hypothesis.

Every case must end in either a finite, in-limit result or a clear exception
(:class:`CompliantHandError` or ``ValueError``) whose message names the problem; nothing may
crash the interpreter or hang (hypothesis runs with ``deadline=None`` but each case is tiny).
"""

from __future__ import annotations

import functools
import json
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from compliant_hand.controllers import TargetFilter
from compliant_hand.controllers.registry import make_controller
from compliant_hand.exceptions import CompliantHandError, InvalidStateError
from compliant_hand.hand_model import HandModel

CLEAR = (CompliantHandError, ValueError)
FUZZ = settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
PENDULUM_URDF = Path(__file__).resolve().parent / "models" / "pendulum2.urdf"
TASKS_DIR = Path(__file__).resolve().parents[1] / "tasks"


@functools.lru_cache(maxsize=1)
def pendulum() -> HandModel:
    return HandModel.from_urdf(PENDULUM_URDF, armature=0.01)


@functools.lru_cache(maxsize=1)
def shadow() -> HandModel:
    return HandModel.shadow_hand()


# values that break things: NaN, ±inf, huge, tiny, negative zero
nasty_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 1e-320, 3.0, -3.0]),
)
DTYPES = [np.float64, np.float32, np.float16, np.int64, np.int8, np.bool_, np.complex128]


def arrays(size_choices):
    """Arrays of a random dtype and shape (right size or not, empty, 2-D) with nasty values."""

    @st.composite
    def build(draw):
        dtype = draw(st.sampled_from(DTYPES))
        shape = draw(
            st.one_of(
                st.sampled_from(size_choices).map(lambda n: (n,)), st.sampled_from([(0,), (2, 1), (1, 2), ()])
            )
        )
        if np.issubdtype(dtype, np.floating) or np.issubdtype(dtype, np.complexfloating):
            elems = nasty_floats
        elif dtype is np.bool_:
            elems = st.booleans()
        else:
            elems = st.integers(-100, 100)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = (
                draw(hnp.arrays(dtype, shape, elements=elems))
                if dtype is not np.float16
                else np.asarray(draw(hnp.arrays(np.float64, shape, elements=nasty_floats)), dtype=np.float16)
            )
        return arr

    return build()


def odd_inputs(size_choices):
    return st.one_of(
        arrays(size_choices),
        st.sampled_from([None, "abc", [1.0, "x"], [[1.0, 2.0]], {"q": 1}, [], object()]),
        st.lists(nasty_floats, min_size=0, max_size=4),
    )


def _names_problem(exc: BaseException, *words: str) -> None:
    msg = str(exc)
    assert msg, f"{type(exc).__name__} without a message"
    assert any(w in msg for w in words), f"message {msg!r} names none of {words}"


# ---------------------------------------------------------------------- HandModel.update
@FUZZ
@given(q=odd_inputs([2, 3]), v=st.one_of(st.none(), odd_inputs([2, 3])))
def test_hand_model_update(q, v):
    hand = pendulum()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ComplexWarning for complex input is acceptable
            hand.update(q, v)
    except CLEAR as exc:
        assert isinstance(exc, InvalidStateError)
        _names_problem(exc, "q", "v")
        return
    assert np.isfinite(hand.q).all() and np.isfinite(hand.v).all()
    assert np.isfinite(hand.mass_matrix()).all() and np.isfinite(hand.gravity()).all()


# ---------------------------------------------------------------------- controllers' compute
CONTROLLERS = [("adaptive", {}), ("adaptive", {"preset": "seed_exact"}), ("fixed", {}), ("position", {})]


@functools.cache
def controller(index: int):
    name, params = CONTROLLERS[index]
    return make_controller(name, pendulum(), **params)


dts = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.001, 1e-12, 0.001, 1.0, 1e6, np.float32(0.001), 1]),
)


@FUZZ
@given(
    index=st.integers(0, len(CONTROLLERS) - 1),
    steps=st.lists(st.tuples(odd_inputs([2]), odd_inputs([2]), odd_inputs([2]), dts), min_size=1, max_size=4),
    reset=st.booleans(),
)
def test_controller_compute(index, steps, reset):
    ctrl = controller(index)
    if reset:
        ctrl.reset()
    limit = ctrl.effort_limit
    for q, v, q_des, dt in steps:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = ctrl.compute(q, v, q_des, dt)
        except CLEAR as exc:
            _names_problem(exc, "q", "v", "q_des", "dt", "torque")
            ctrl.reset()  # a refused step may leave adaptation mid-way; start clean
            continue
        assert np.isfinite(out.tau).all(), out.tau
        assert (np.abs(out.tau) <= limit + 1e-12).all()
        assert np.isfinite(out.q_des).all()


# ---------------------------------------------------------------------- TargetFilter
LOWER, UPPER, VMAX = np.array([-1.0, 0.0, -2.0]), np.array([1.0, 0.5, 2.0]), np.array([1.0, 10.0, np.inf])


@FUZZ
@given(
    seq=st.lists(st.tuples(odd_inputs([3]), st.floats(1e-6, 1.0)), min_size=1, max_size=6),
    start=st.booleans(),
)
def test_target_filter_valid_dt(seq, start):
    flt = TargetFilter(3, LOWER, UPPER, VMAX, stale_after=0.05)
    if start:
        flt.reset(np.zeros(3))
    prev = flt.target
    for q_des, dt in seq:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = flt.filter(q_des, dt)
        except CLEAR as exc:
            assert isinstance(exc, InvalidStateError)
            _names_problem(exc, "q_des")
            continue
        assert np.isfinite(out).all()
        assert (out >= LOWER).all() and (out <= UPPER).all()
        if prev is not None:
            step = np.abs(out - prev)
            assert (step <= VMAX * dt + 1e-9).all()
        prev = out


@FUZZ
@given(dt=st.one_of(st.floats(max_value=-1e-9), st.just(math.nan), st.just(-math.inf)))
def test_target_filter_bad_dt_is_refused_or_harmless(dt):
    flt = TargetFilter(3, LOWER, UPPER, VMAX)
    flt.reset(np.zeros(3))
    try:
        out = flt.filter(np.zeros(3), dt)
    except CLEAR as exc:
        _names_problem(exc, "dt")
        return
    np.testing.assert_array_equal(out, np.zeros(3))  # target already reached: must not move


# ---------------------------------------------------------------------- scenario loading
_SCEN_DIR = Path(tempfile.mkdtemp(prefix="fuzz_scenario_"))
(_SCEN_DIR / "scenes").mkdir()
(_SCEN_DIR / "scenes" / "touch_mouse.xml").write_text((TASKS_DIR / "scenes" / "touch_mouse.xml").read_text())
BASE = yaml.safe_load((TASKS_DIR / "touch_mouse.yaml").read_text())

yaml_values = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(10**20), 10**20),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=8),
    ),
    lambda children: st.one_of(
        st.lists(children, max_size=3), st.dictionaries(st.text(max_size=5), children, max_size=3)
    ),
    max_leaves=6,
)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


ALL_PATHS = [p for p in _paths(BASE) if p]


def _mutate(doc, path, value, delete):
    import copy

    doc = copy.deepcopy(doc)
    node = doc
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


def _load_text(text: str):
    from compliant_hand.scenarios import load_scenario_file

    path = _SCEN_DIR / "fuzz.yaml"
    path.write_text(text)
    try:
        load_scenario_file(path)
    except CLEAR as exc:
        _names_problem(exc, str(path))  # names the file (and, for ScenarioError, the key)
        return False
    return True


@settings(deadline=None, max_examples=60, suppress_health_check=list(HealthCheck))
@given(path=st.sampled_from(ALL_PATHS), value=yaml_values, delete=st.booleans())
def test_scenario_structural_mutations(path, value, delete):
    doc = _mutate(BASE, path, value, delete)
    _load_text(yaml.safe_dump(doc, allow_unicode=True))


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("fingers",), 5),
        (("fingers",), None),
        (("events",), 3),
        (("events",), True),
        (("success", "kind"), [1, 2]),
    ],
)
def test_scenario_wrong_type_for_a_key(path, value):
    _load_text(yaml.safe_dump(_mutate(BASE, path, value, False)))


@FUZZ
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=100).map(lambda b: b.decode("latin-1"))))
def test_scenario_random_text(text):
    _load_text(text)


@FUZZ
@given(cut=st.floats(0.0, 0.999))
def test_scenario_truncated_file(cut):
    text = (TASKS_DIR / "touch_mouse.yaml").read_text()
    _load_text(text[: int(len(text) * cut)])


def test_scenario_mutations_that_are_handled():
    """Every single-key deletion and a set of bad values on every key: ScenarioError or success."""
    bad_values = [None, "x", -1, 1e400, [1, 2], {"a": 1}]
    failures = []
    for path in ALL_PATHS:
        for delete, value in [(True, None)] + [(False, v) for v in bad_values]:
            try:
                _load_text(yaml.safe_dump(_mutate(BASE, path, value, delete)))
            except Exception as exc:  # noqa: BLE001 - collect, then report all at once
                failures.append(f"{path} {'deleted' if delete else value!r}: {type(exc).__name__}: {exc}")
    assert not failures, "\n".join(failures[:20])


# ---------------------------------------------------------------------- checkpoint loading
@functools.lru_cache(maxsize=1)
def _checkpoint_dir() -> Path:
    pytest.importorskip("torch")
    pytest.importorskip("safetensors")
    from compliant_hand.vision.render import PREPROCESS_VERSION
    from compliant_hand.vision.teachnet import TeachNet, save_checkpoint

    lo, hi = np.full(22, -1.0), np.full(22, 1.0)
    net = TeachNet(lo, hi, widths=(4, 4, 4, 4, 4), model="human_only")
    root = Path(tempfile.mkdtemp(prefix="fuzz_ckpt_"))
    save_checkpoint(
        net, root / "good.safetensors", {"preprocess": PREPROCESS_VERSION, "data_version": "fuzz"}
    )
    return root


def _try_load(path: Path):
    from compliant_hand.vision.teachnet import load_checkpoint

    try:
        net, meta = load_checkpoint(path)
    except CLEAR as exc:
        _names_problem(exc, path.name, path.with_suffix(".json").name)
        return None
    return net


def test_checkpoint_round_trip():
    root = _checkpoint_dir()
    assert _try_load(root / "good.safetensors") is not None


@FUZZ
@given(cut=st.floats(0.0, 0.999), which=st.sampled_from(["weights", "sidecar"]))
def test_checkpoint_truncated(cut, which):
    root = _checkpoint_dir()
    case = Path(tempfile.mkdtemp(dir=root))
    good_w, good_j = (root / "good.safetensors").read_bytes(), (root / "good.json").read_bytes()
    w = good_w[: int(len(good_w) * cut)] if which == "weights" else good_w
    j = good_j[: int(len(good_j) * cut)] if which == "sidecar" else good_j
    (case / "ck.safetensors").write_bytes(w)
    (case / "ck.json").write_bytes(j)
    assert _try_load(case / "ck.safetensors") is None  # a truncated file never loads


@FUZZ
@given(meta=yaml_values)
def test_checkpoint_sidecar_malformed(meta):
    root = _checkpoint_dir()
    case = Path(tempfile.mkdtemp(dir=root))
    (case / "ck.safetensors").write_bytes((root / "good.safetensors").read_bytes())
    (case / "ck.json").write_text(json.dumps(meta, allow_nan=True))
    _try_load(case / "ck.safetensors")
