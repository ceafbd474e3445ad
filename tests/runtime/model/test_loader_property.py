"""Property-based test of the model loader (Hypothesis): every generated model document either loads
and assembles to finite M, K, G, or raises the project's ModelError — never another exception,
never a floating-point overflow, never a hang.

The documents start from the bundled examples/turbocharger.toml, parsed as a dict, and take one to
four mutations each: a value replaced (numbers of every magnitude, 0, negative, nan, ±inf, huge
integers, strings, booleans, dates, arrays, tables), a number scaled by a power of ten, a key
deleted, a key added (misspelt, unknown, or a key of another table), a table emptied, duplicated
(two bearings, two discs) or turned into another kind; then the TOML text itself may be damaged (a
line deleted or repeated, the text cut short, a table header repeated).

In CI the run is bounded: ROTORGEN_FUZZ_EXAMPLES examples (default 400, about 6 s), each with
a deadline.  The long run, a few minutes:

    ROTORGEN_FUZZ_EXAMPLES=20000 .venv/bin/python -m pytest -q tests/runtime/model/test_loader_property.py
"""

import copy
import datetime
import json
import math
import os
import re
import string
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.forces import registry
from rotorgen.runtime.forces.ball_bearing import BallBearing
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.forces.seal import Seal
from rotorgen.runtime.model import reader
from rotorgen.runtime.model import toml_io as model_io
from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.model.rotor import path_component

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "turbocharger.toml"
BASE = tomllib.loads(EXAMPLE.read_text(encoding="utf-8"))
EXAMPLES = int(os.environ.get("ROTORGEN_FUZZ_EXAMPLES", "400"))
KNOWN_KEYS = sorted({k for table in (reader.ROTOR_KEYS, reader.GRAVITY_KEYS, reader.MATERIAL_KEYS, reader.SHAFT_KEYS,
                                     reader.DISC_KEYS, reader.UNBALANCE_KEYS, registry.head_keys("bearing"), LinearBearing.keys,
                                     BallBearing.keys, registry.head_keys("seal"), Seal.keys, reader.DAMPING_KEYS) for k in table})
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=5000,  # ms: the slowest document (1000 elements) assembles in about a second
    derandomize="ROTORGEN_FUZZ_EXAMPLES" not in os.environ,  # CI: the same documents every run
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)


# --- values --------------------------------------------------------------------------------

EXTREMES = [0, 0.0, -0.0, 1, -1, 2, 3, 100, 101, 1000, 1001, math.nan, math.inf, -math.inf, 1e-300, -1e-300, 5e-324, 1e300,
            -1e300, 1.7976931348623157e308, 2**63, -(2**63), 2**64, 10**30, 10**400]
EDGES = [0, -1, 1001, math.nan, math.inf, -math.inf, 1e-300, 1e300, 2**64, 10**400]  # one of each kind of trouble
numbers = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e-12, max_value=1e12),
    st.integers(min_value=-10, max_value=10**6),
    st.integers(),
)
texts = st.one_of(
    st.sampled_from(["", "ball", "linear", "hutchinson", "cowper", "paper", "childs", "steel", "-v", "+w", "timoshenko_shaft",
                     "1e7", "nan", "../../x", "/tmp/x", "..", "rötor", "a\nb", "\x00", "\u202e", "x" * 200]),
    st.text(max_size=20),
)
scalars = st.one_of(numbers, texts, st.booleans(), st.dates(), st.datetimes(), st.times())
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(KNOWN_KEYS) | st.text(max_size=8), inner, max_size=4)),
    max_leaves=8,
)
keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(string.ascii_letters + "_-. ", min_size=1, max_size=12), st.text(max_size=8))


# --- the document as TOML text -------------------------------------------------------------


def toml_key(key):
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def toml_value(value):
    """TOML text of any value the strategies make (non-finite floats as TOML writes them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (datetime.date, datetime.time)):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(map(toml_value, value)) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(str(k))} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml_text(doc):
    """TOML text of ``doc`` with headers for the top level: [table], [[array]] for arrays of tables."""
    lines = []
    for name, value in doc.items():
        if isinstance(value, dict) and all(not isinstance(v, dict) for v in value.values()):
            lines += ["", f"[{toml_key(name)}]", *(f"{toml_key(str(k))} = {toml_value(v)}" for k, v in value.items())]
        elif isinstance(value, list) and value and all(isinstance(e, dict) for e in value):
            for entry in value:
                lines += ["", f"[[{toml_key(name)}]]", *(f"{toml_key(str(k))} = {toml_value(v)}" for k, v in entry.items())]
        else:
            lines.insert(0, f"{toml_key(name)} = {toml_value(value)}")  # before the first header
    return "\n".join(lines) + "\n"


# --- mutations -----------------------------------------------------------------------------


def paths(doc):
    """The path (keys and list indices) of every value of the document, at every depth."""
    found, stack = [], [()]
    while stack:
        path = stack.pop()
        node = get(doc, path)
        for key in (list(node) if isinstance(node, dict) else range(len(node))):
            found.append((*path, key))
            if isinstance(node[key], (dict, list)):
                stack.append((*path, key))
    return found


def get(doc, path):
    for key in path:
        doc = doc[key]
    return doc


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def misspelt(draw, key):
    if not key:
        return "x"
    i = draw(st.integers(0, len(key) - 1))
    return draw(st.sampled_from([key[:i] + key[i + 1:], key[:i] + key[i].upper() + key[i + 1:], key + "s", key[:i] + "_" + key[i:]]))


@st.composite
def documents(draw):
    doc = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        places = paths(doc)
        if not places:
            break
        *path, key = draw(st.sampled_from(places))
        node = get(doc, path)
        number = is_number(node[key])
        operation = draw(st.sampled_from(["number"] * 4 * number + ["replace", "scale", "scale", "delete", "add", "rename", "duplicate", "empty"]))
        if operation == "number":  # most keys hold numbers: extremes in their place reach the deepest checks
            node[key] = draw(numbers)
        elif operation == "replace":
            node[key] = draw(values)
        elif operation == "scale" and number:
            exponent = draw(st.sampled_from([-300, -30, -12, -6, -3, -1, 1, 3, 6, 12, 30, 300]))
            try:
                node[key] = node[key] * 10.0**exponent * draw(st.sampled_from([1, -1]))
            except OverflowError:  # a huge integer
                node[key] = math.inf
        elif operation == "delete":
            del node[key]
        elif operation == "add":
            target = node[key] if isinstance(node[key], dict) else node
            if isinstance(target, dict):
                target[draw(keys)] = draw(values)
        elif operation == "rename" and isinstance(node, dict):
            node[misspelt(draw, key)] = node.pop(key)
        elif operation == "duplicate":
            if isinstance(node[key], list) and node[key]:
                node[key].append(copy.deepcopy(draw(st.sampled_from(node[key]))))
            elif isinstance(node, list):
                node.append(copy.deepcopy(node[key]))
        elif operation == "empty" and isinstance(node[key], (dict, list)):
            node[key] = type(node[key])()
    return doc


@st.composite
def model_texts(draw):
    text = toml_text(draw(documents()))
    damage = draw(st.sampled_from([None] * 8 + ["delete line", "repeat line", "cut", "repeat header"]))
    lines = text.split("\n")
    if damage == "delete line":
        del lines[draw(st.integers(0, len(lines) - 1))]
    elif damage == "repeat line":
        i = draw(st.integers(0, len(lines) - 1))
        lines.insert(i, lines[i])
    elif damage == "cut":
        return text[: draw(st.integers(0, len(text)))]
    elif damage == "repeat header":
        headers = [line for line in lines if line.startswith("[") and not line.startswith("[[")]
        if headers:
            lines.append(draw(st.sampled_from(headers)))
    return "\n".join(lines)


# --- the properties ------------------------------------------------------------------------


def load_and_assemble(text):
    """"ModelError" or "loaded and assembled" (to finite matrices); anything else fails the property."""
    with warnings.catch_warnings(), np.errstate(over="raise", invalid="raise", divide="raise"):
        warnings.simplefilter("ignore", UserWarning)  # plausibility, and the seal left out of the linear matrices
        try:
            rotor = model_io.loads(text, "fuzz.toml")
            assembly = assemble(rotor)
        except ModelError as exc:
            assert "fuzz.toml" in str(exc) or "node" in str(exc), str(exc)  # named: the file, or (assembly) the node
            return "ModelError"
    for name in ("M", "G", "K", "C", "K_Omega_dot"):
        matrix = np.asarray(getattr(assembly, name), float)
        assert matrix.shape == (rotor.n_dofs, rotor.n_dofs) and np.all(np.isfinite(matrix)), name
    assert np.all(np.isfinite(assembly.F_gravity)) and np.all(np.isfinite(assembly.F_unbalance))
    return "loaded and assembled"


@FUZZ
@given(model_texts())
def test_every_document_loads_to_finite_matrices_or_gets_a_model_error(text):
    event(load_and_assemble(text))  # --hypothesis-show-statistics counts the outcomes


def test_every_extreme_in_every_place_of_a_number():
    """Exhaustive where Hypothesis samples: each number of the example, one at a time, replaced by each of EDGES."""
    places = [path for path in paths(BASE) if is_number(get(BASE, path))]
    assert len(places) > 40
    for path in places:
        for extreme in EDGES:
            doc = copy.deepcopy(BASE)
            get(doc, path[:-1])[path[-1]] = extreme
            text = toml_text(doc)
            try:
                load_and_assemble(text)
            except Exception as exc:
                raise AssertionError(f"{'.'.join(map(str, path))} = {toml_value(extreme)}: {exc!r}") from exc


def test_the_unmutated_example_passes_the_property():
    """The serialiser writes the example as it is: the property test starts from a model that loads."""
    assert model_io.loads(toml_text(BASE)) == model_io.load(EXAMPLE)


@FUZZ
@given(st.text(max_size=300))
def test_any_name_is_one_safe_path_component(name):
    component = path_component(name)
    assert component == path_component(component)  # stable
    assert component not in ("", ".", "..") and ".." not in component and not component.startswith(".")
    assert not any(c in component for c in "/\\\x00") and component.isprintable()
    assert 1 <= len(component.encode("utf-8")) <= 100
    assert Path("out", component).parent == Path("out") and Path("out", component).name == component
