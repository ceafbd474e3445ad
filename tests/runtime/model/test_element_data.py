"""Elements as data: the runtime reads an element data file (written by `rotorgen derive --out`) without running it,
evaluates it as the generated module evaluates, and refuses a model that names a Python element.

The second method each data file is checked against is the Python module derive writes beside it (executed, as the
runtime imported it before) and the derivation itself (the data file evaluated on SymPy symbols, compared exactly).
"""

import ast
import builtins
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from rotorgen.derive import emit
from rotorgen.derive.emit import TIME_ARGS
from rotorgen.generated import timoshenko_shaft
from rotorgen.runtime.model import element_data
from rotorgen.runtime.model import element_text, element_trees
from rotorgen.runtime.model import toml_io as model_io
from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.cli.main import main
from rotorgen.runtime.model.element_data import parse_element
from rotorgen.runtime.model.element_text import MatrixFileError
from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.linear.modal import modes

RPM = np.pi / 30  # rad/s per rpm


@pytest.fixture(scope="module")
def elements(builtin_elements, example_element, example_element_files):
    """{name: (ElementMatrices, its data file's ElementData, its Python module)} for the built-in Timoshenko element
    and both example energies."""
    out = {}
    timoshenko = next(el for el in builtin_elements if el.model.name == "timoshenko_shaft")
    out["timoshenko_shaft"] = (timoshenko, parse_element(emit.element_data_source(timoshenko, "test")), timoshenko_shaft)
    for stem in ("rayleigh", "preloaded_timoshenko"):
        el = example_element(stem)
        folder = example_element_files(stem)
        out[stem] = (el, element_data.read_element(folder / f"{el.model.name}.element"), emit._load(folder / f"{el.model.name}.py"))
    return out


NAMES = ("timoshenko_shaft", "rayleigh", "preloaded_timoshenko")


def random_arguments(module, rng, shape):
    """Positive parameter values (several elements at once when ``shape`` is not ()) and time arguments."""
    params = [rng.uniform(0.5, 2.0, size=shape) for _ in module.PARAMETERS]
    return params, [rng.uniform(-3.0, 3.0, size=shape) for _ in module.TIME]


@pytest.mark.parametrize("name", NAMES)
def test_data_form_evaluates_as_the_module_on_numpy(elements, name):
    _, data, module = elements[name]
    assert (data.NAME, data.PARAMETERS, data.TIME, data.DOFS, data.MATRICES) == (
        module.NAME, module.PARAMETERS, module.TIME, module.DOFS, module.MATRICES)
    params, time = random_arguments(module, np.random.default_rng(1), (5,))  # five elements at once
    for matrix in module.MATRICES:
        got, expected = getattr(data, matrix)(*params), getattr(module, matrix)(*params)
        assert got.shape == expected.shape == (5, 8, 8)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=0, err_msg=matrix)
    np.testing.assert_allclose(data.F(*params, *time), module.F(*params, *time), rtol=1e-13, atol=0)


@pytest.mark.parametrize("kind", (ca.SX, ca.MX))
@pytest.mark.parametrize("name", NAMES)
def test_data_form_evaluates_as_the_module_on_casadi(elements, name, kind):
    _, data, module = elements[name]
    symbols = [kind.sym(p) for p in module.PARAMETERS + module.TIME]
    params, time = symbols[: len(module.PARAMETERS)], symbols[len(module.PARAMETERS):]
    outputs = [(getattr(data, m)(*params), getattr(module, m)(*params)) for m in module.MATRICES]
    outputs.append((data.F(*params, *time), module.F(*params, *time)))
    assert all(isinstance(d, kind) for d, _ in outputs)
    f = ca.Function("both", symbols, [x for pair in outputs for x in pair])
    p, t = random_arguments(module, np.random.default_rng(2), ())
    values = f(*p, *t)
    for k in range(0, len(values), 2):
        np.testing.assert_allclose(np.array(values[k]), np.array(values[k + 1]), rtol=1e-13, atol=0)


@pytest.mark.parametrize("name", NAMES)
def test_data_form_on_sympy_symbols_is_the_derivation(elements, name):
    """The data file read by the runtime, evaluated on SymPy symbols, equals the derived matrices exactly."""
    el, data, _ = elements[name]
    params = el.model.parameters
    for matrix, exact in el.matrices.items():
        got = getattr(data, matrix)(*params)
        assert all(sp.cancel(a - b) == 0 for a, b in zip(got, exact)), matrix
    got = data.F(*params, *TIME_ARGS)
    assert all(sp.cancel(a - b) == 0 for a, b in zip(got, el.F))


def test_the_timoshenko_data_file_is_well_inside_the_limits(builtin_elements, monkeypatch):
    """The derived Timoshenko element reads with every size limit a tenth of its value."""
    text = emit.element_data_source(builtin_elements[0], "test")
    for name in ("MAX_TEXT_LENGTH", "MAX_TEXT_TOKENS", "MAX_LINE_LENGTH", "MAX_LINE_TOKENS", "MAX_NUMBER_LENGTH",
                 "MAX_NESTING", "MAX_CONSTANT_DIGITS", "MAX_MATRIX_SIZE"):
        monkeypatch.setattr(element_text, name, getattr(element_text, name) // 10)
    assert parse_element(text).MATRICES == ("M", "G", "K", "K_Omega_dot")


MODEL = """\
[materials.steel]
E = 2.1e11
rho = 7800
nu = 0.3

[[shaft]]
length = 0.6
outer_diameter = 0.03
elements = 4
element = "{element}"
element_parameters = {{P = 2e4}}

[[disc]]
node = 2
mass = 3.0
J_d = 0.01
J_p = 0.02

[[bearing]]
node = 0
type = "linear"
kvv = 2e7
kww = 3e7

[[bearing]]
node = 4
type = "linear"
kvv = 2e7
kww = 3e7
"""


def model_file(folder, element):
    path = folder / "rotor.toml"
    path.write_text(MODEL.format(element=element), encoding="utf-8")
    return path


def test_a_model_with_the_data_file_has_the_modes_of_the_module(example_element_files, tmp_path):
    folder = example_element_files("preloaded_timoshenko")
    with_data = model_io.load(model_file(folder, "preloaded_timoshenko_shaft.element"))
    (tmp_path / "py").mkdir()
    with_module = model_io.load(model_file(tmp_path / "py", str(folder / "preloaded_timoshenko_shaft.py")), allow_python_elements=True)
    assert with_data.sections[0].element.endswith(".element")
    for speed in (0.0, 3000 * RPM):
        a, b = (modes(assemble(r), speed, 6).frequency_hz for r in (with_data, with_module))
        np.testing.assert_allclose(a, b, rtol=1e-12)
    # The preload is there: without it the frequencies differ.
    plain = model_io.loads(MODEL.replace('element = "{element}"\nelement_parameters = {{P = 2e4}}\n', ""))
    assert abs(modes(assemble(plain), 0.0, 2).frequency_hz[0] / modes(assemble(with_data), 0.0, 2).frequency_hz[0] - 1) > 1e-4


EVIL = """\
from pathlib import Path
Path({marker!r}).write_text("this element ran")
from rotorgen.generated.timoshenko_shaft import *
"""


def test_a_python_element_is_refused_without_running_it(tmp_path, capsys):
    marker = tmp_path / "ran.txt"
    (tmp_path / "evil.py").write_text(EVIL.format(marker=str(marker)), encoding="utf-8")
    model = model_file(tmp_path, "evil.py")
    model.write_text(model.read_text().replace("element_parameters = {P = 2e4}\n", ""), encoding="utf-8")
    with pytest.raises(ModelError) as info:
        model_io.load(model)
    message = str(info.value)
    for part in ("key 'element'", "[[shaft]] #1", "'evil.py'", str(tmp_path / "evil.py"),
                 "a Python element file is executed: it can run any code", "'evil.element'",
                 "--allow-python-elements", "allow_python_elements=True"):
        assert part in message, part
    out = str(tmp_path / "out")
    assert main(["modal", str(model), "--no-plots", "--modes", "2", "--out", out]) == 2
    assert "a Python element file is executed" in capsys.readouterr().err
    assert not marker.exists()

    # With the opt-in it loads (and runs); the model's TOML, as a results file carries it, is data again.
    rotor = model_io.load(model, allow_python_elements=True)
    assert marker.exists()
    marker.unlink()
    with pytest.raises(ModelError, match="a Python element file is executed"):
        model_io.loads(model_io.to_toml(rotor))
    assert main(["modal", str(model), "--no-plots", "--modes", "2", "--out", out, "--allow-python-elements"]) == 0
    assert marker.exists()  # run again: no process-wide cache keeps an element (an edited file is read anew)
    capsys.readouterr()


@pytest.mark.parametrize("line", [
    "M[1,1] = __import__('os').system('touch x')",
    "M[1,1] = L.__class__",
    "M[1,1] = __builtins__",
    "M[1,1] = open(L)",
    "let M_x0 = L; import os",
])
def test_code_in_a_data_file_is_a_parse_error(line, tmp_path, monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("the reader evaluated text")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    text = timoshenko_data_header() + line + "\n"
    with pytest.raises(MatrixFileError) as info:
        parse_element(text, "evil.element")
    assert info.value.line == 6 and "evil.element" in str(info.value)
    # Through a model file: the key, the file and the line are named.
    (tmp_path / "evil.element").write_text(text, encoding="utf-8")
    with pytest.raises(ModelError, match=r"key 'element' in \[\[shaft\]\] #1 of .*rotor.toml: element .*evil.element: .* at line 6"):
        model_io.load(model_file(tmp_path, "evil.element"))


def timoshenko_data_header():
    return (f"element {timoshenko_shaft.NAME}\nparameters {' '.join(timoshenko_shaft.PARAMETERS)}\n"
            f"time phi Omega Omega_dot\ndofs {' '.join(timoshenko_shaft.DOFS)}\nmatrices M K\n")


@pytest.mark.parametrize("text, expected", [
    ("element e\nparameters L\ntime phi Omega\ndofs a b\nmatrices M K\n", "allowed is 'time phi Omega Omega_dot'"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M X\n", "allowed are M, C, G, K"),
    ("parameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\n", "no 'element' line"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\nlet x = sin(phi)\nK[1,1] = x*L\n",
     "K depends on phi (line 6)"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\nK[1,3] = L\n", "1 <= i, j <= 2"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\nsymmetric K\n", "gives every entry"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\nG[1,1] = L\n", "not among the matrices"),
    ("element e\nparameters L\ntime phi Omega Omega_dot\ndofs a b\nmatrices M K\nparameters E\n", "a second 'parameters' line"),
])
def test_malformed_element_data_names_what_is_wrong(text, expected):
    with pytest.raises(MatrixFileError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        parse_element(text, "e.element")


def test_a_nesting_bomb_in_a_data_file_is_refused_by_the_shared_limit():
    text = timoshenko_data_header() + "M[1,1] = " + "(" * 10_000 + "L" + ")" * 10_000 + "\n"
    with pytest.raises(MatrixFileError, match="MAX_NESTING = 100") as info:
        parse_element(text, "deep.element")
    assert info.value.line == 6


def test_the_reader_imports_no_sympy_and_runs_nothing(example_element_files):
    """Reading and evaluating a data file in a fresh process leaves SymPy unimported; the reader's source has no
    eval, exec or import machinery."""
    path = example_element_files("rayleigh") / "rayleigh_shaft.element"
    code = (f"import sys\nfrom rotorgen.runtime.model.element_code import element_module\nm = element_module({str(path)!r})\n"
            "m.K(*[1.0] * len(m.PARAMETERS))\nprint('sympy' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
    for module in (element_text, element_trees, element_data):
        tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
        called = {node.func.id for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
        assert not called & {"eval", "exec", "compile", "__import__"}, module.__name__
        imported = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
        imported |= {(node.module or "").split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level == 0}
        assert not imported & {"sympy", "importlib", "runpy", "pickle"}, module.__name__
