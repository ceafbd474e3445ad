"""Loading element code and computing the arguments it takes, per shaft element."""

import importlib
import importlib.util
from pathlib import Path

from rotorgen.generated import section

from rotorgen.runtime.model.element_data import DATA_SUFFIX, read_element
from rotorgen.runtime.model.element_text import MatrixFileError
from rotorgen.runtime.errors import ModelError

BUILTIN_SHAFT_ELEMENTS = ("timoshenko_shaft",)


def element_module(name):
    """The element ``name``, with the interface of a generated module (NAME, PARAMETERS, DOFS, MATRICES, M, K, F, ...).

    ``name`` is a built-in ("timoshenko_shaft"), the path of an element data file (``.element``, written by
    ``rotorgen derive --energies FILE --out DIR``; parsed, never run) or the path of a Python module written
    beside it (``.py``: executed; model files name one only with ``allow_python_elements``, see
    :func:`rotorgen.runtime.model.toml_io.load`).  Each call reads the file again (a data file: about 10 ms), so
    that an edited file is never served stale; a caller that needs an element many times keeps what it got (the
    assembly, one per element name).

    Parameters
    ----------
    name : str
        a built-in element's name or the path of a ``.element`` or ``.py`` file.

    Returns
    -------
    module or ElementData
        the generated or user module, or the :class:`~rotorgen.runtime.model.element_data.ElementData` of a data file.

    Raises
    ------
    ModelError
        for a data file that does not parse, a ``.py`` file that does not exist, a name that is none of these, or
        a module without PARAMETERS, DOFS, MATRICES, M or K.
    """
    if name.endswith(DATA_SUFFIX):
        try:
            module = read_element(name)
        except MatrixFileError as exc:
            raise ModelError(f"element {exc}") from None
    elif name.endswith(".py"):
        path = Path(name)
        if not path.is_file():
            raise ModelError(f"element {name!r}: no such file; give a built-in element or a file written by `rotorgen derive --out`")
        spec = importlib.util.spec_from_file_location(f"rotorgen_user_element_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    elif name in BUILTIN_SHAFT_ELEMENTS:
        module = importlib.import_module(f"rotorgen.generated.{name}")
    else:
        raise ModelError(
            f"element {name!r}: allowed are a built-in element ({', '.join(BUILTIN_SHAFT_ELEMENTS)}) "
            f"or a {DATA_SUFFIX} file written by `rotorgen derive --out`")
    for attr in ("PARAMETERS", "DOFS", "MATRICES", "M", "K"):
        if not hasattr(module, attr):
            raise ModelError(f"element {name!r}: {attr} missing; is it a module written by `rotorgen derive`?")
    return module


def shear_coefficient(sec):
    """κ of a section: its number, or its formula evaluated for its diameters and ν.

    Parameters
    ----------
    sec : ShaftSection

    Returns
    -------
    float
        κ (dimensionless).

    Raises
    ------
    ModelError
        where ``sec.kappa`` is a string other than "hutchinson" or "cowper".
    """
    if isinstance(sec.kappa, str):
        formula = {"hutchinson": section.kappa_hutchinson, "cowper": section.kappa_cowper}.get(sec.kappa)
        if formula is None:
            raise ModelError(f"kappa = {sec.kappa!r}: allowed are a number, 'hutchinson' or 'cowper'")
        return formula(sec.outer_diameter, sec.inner_diameter, sec.material.poisson)
    return sec.kappa


def shaft_arguments(sec, gravity):
    """Values of the standard shaft-element parameters for one element of section ``sec``.

    Parameters
    ----------
    sec : ShaftSection
    gravity : sequence of 2 floats
        (g_v, g_w), the gravity acceleration along v and w (m/s²).

    Returns
    -------
    dict
        {parameter: value}: L (m), rho (kg/m³), A (m²), I_d, I_p (m⁴), E (Pa), Phi (1; 0 without shear), g_v,
        g_w (m/s²), then the section's ``element_parameters``.
    """
    L = sec.length / sec.n_elements
    D_o, D_i = sec.outer_diameter, sec.inner_diameter
    mat = sec.material
    phi = section.shear_parameter(L, mat.E, mat.shear_modulus, shear_coefficient(sec), D_o, D_i) if sec.shear else 0.0
    values = {
        "L": L,
        "rho": mat.rho,
        "A": section.area(D_o, D_i),
        "I_d": section.second_moment(D_o, D_i),
        "I_p": section.polar_moment(D_o, D_i),
        "E": mat.E,
        "Phi": phi,
        "g_v": gravity[0],
        "g_w": gravity[1],
    }
    values.update(sec.element_parameters)
    return values


def ordered(module, values, where):
    """The arguments of ``module``'s functions, in its PARAMETERS order.

    Parameters
    ----------
    module : module or ElementData
        the element (:func:`element_module`).
    values : dict
        {parameter: value} (:func:`shaft_arguments`).
    where : str
        names the place in messages.

    Returns
    -------
    list

    Raises
    ------
    ModelError
        naming the parameters ``values`` lacks.
    """
    missing = [p for p in module.PARAMETERS if p not in values]
    if missing:
        raise ModelError(f"{where}: element {module.NAME!r} needs {', '.join(missing)}; give them in element_parameters")
    return [values[p] for p in module.PARAMETERS]
