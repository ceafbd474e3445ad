"""Checks of the Python API's arguments, made before any work: each refusal is an
:class:`~rotorgen.runtime.errors.OptionError` naming the argument, its value and what is allowed
(``step = -0.001: allowed a finite number > 0``).  The limits are the command line's (its options are checked
against the same numbers).  Every check takes the argument's name first, then its value.
"""

import math
import numbers

import numpy as np

from rotorgen.runtime.errors import OptionError
from rotorgen.runtime.model.rotor import DOF_NAMES, SUPPORT_DOF_NAMES
from rotorgen.runtime.units import MAX_RPM

#: The most points of a grid an argument may ask for (speeds, draws, branch points): each costs at least an
#: eigenvalue solve or a run, so more is a typing slip, and the grid's arrays are allocated at once.
MAX_POINTS = 100_000
#: The highest excitation frequency (Hz) an argument may give: beyond any rotor's modes, so more is a typing slip.
MAX_FREQUENCY_HZ = 1e6


def _refuse(name, value, allowed):
    return OptionError(f"{name} = {value!r}: allowed {allowed}")


def flag(name, value, meaning):
    """``value``, a bool; OptionError naming ``name``, the value and ``meaning`` (what True and False do) otherwise.

    Parameters
    ----------
    name : str
    value : object
    meaning : str
        e.g. "True (compile the steps to C) and False (CasADi's virtual machine)".

    Returns
    -------
    bool
    """
    if not isinstance(value, bool):
        raise OptionError(f"{name} = {value!r}: allowed are {meaning}")
    return value


def number(name, value, low=None, high=None, low_open=False, high_open=False):
    """``value`` as a float, checked to be finite and within [low, high] (open ends where asked).

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : object
        what the caller gave.
    low, high : float, optional
        the bounds; None for none.
    low_open, high_open : bool, optional
        exclude the bound itself; default False.

    Returns
    -------
    float

    Raises
    ------
    OptionError
        for a value that is no real number, not finite or out of range.
    """
    parts = [(">" if low_open else ">=") + f" {low:g}"] if low is not None else []
    parts += [("<" if high_open else "<=") + f" {high:g}"] if high is not None else []
    allowed = "a finite number" + (" " + " and ".join(parts) if parts else "")
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise _refuse(name, value, allowed)
    x = float(value)
    if low is not None and (x <= low if low_open else x < low) or high is not None and (x >= high if high_open else x > high):
        raise _refuse(name, value, allowed)
    return x


def whole(name, value, low, high=None):
    """``value`` as an int, a whole number from ``low`` to ``high`` (no upper limit if None).

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : object
        what the caller gave.
    low : int
    high : int, optional

    Returns
    -------
    int

    Raises
    ------
    OptionError
        for a value that is no integer or out of range.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low or (high is not None and value > high):
        raise _refuse(name, value, f"a whole number >= {low}" + ("" if high is None else f" and <= {high}"))
    return int(value)


def choice(name, value, allowed):
    """``value``, one of ``allowed``.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : object
    allowed : sequence of str

    Returns
    -------
    str

    Raises
    ------
    OptionError
        for a value not in ``allowed``.
    """
    if value not in allowed:
        raise _refuse(name, value, "one of " + ", ".join(repr(a) for a in allowed))
    return value


def speed_rpm(name, value, positive=False):
    """A rotor speed (rpm) from 0 (above 0 with ``positive``) to :data:`~rotorgen.runtime.units.MAX_RPM`.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : object
    positive : bool, optional
        refuse 0; default False.

    Returns
    -------
    float
        the speed (rpm).

    Raises
    ------
    OptionError
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or not (0 < value if positive else 0 <= value) or value > MAX_RPM:
        raise _refuse(name, value, f"a speed > 0 and <= {MAX_RPM:g} rpm" if positive else f"a speed from 0 to {MAX_RPM:g} rpm")
    return float(value)


def node(model, name, value):
    """A node of ``model``, numbered as in the model file (from 0).

    Parameters
    ----------
    model : rotorgen.runtime.model.rotor.Rotor
        the model's data.
    name : str
        the argument, for the message.
    value : object

    Returns
    -------
    int

    Raises
    ------
    OptionError
        for a value that is no node of the model.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= value < model.n_nodes:
        raise _refuse(name, value, f"a node of {model.name!r}, 0..{model.n_nodes - 1}")
    return int(value)


def direction(name, value, allowed=DOF_NAMES):
    """A coordinate of a node: "v", "w", "theta_y" or "theta_z" (or those of ``allowed``).

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : object
    allowed : sequence of str, optional
        default all four.

    Returns
    -------
    str

    Raises
    ------
    OptionError
    """
    return choice(name, value, tuple(allowed))


def support_column(model, k, d):
    """The index in q of direction ``d`` ("v" or "w") of support ``k`` (its number in the model's supports, from 0).

    Parameters
    ----------
    model : rotorgen.runtime.model.rotor.Rotor
    k, d : object
        the support and the direction.

    Returns
    -------
    int

    Raises
    ------
    OptionError
        naming "support" (the model's supports listed) or "direction".
    """
    count = len(model.supports)
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or not 0 <= k < count:
        allowed = f"a support of {model.name!r}, 0..{count - 1} (under nodes {[s.node for s in model.supports]})" if count \
            else f"none: {model.name!r} has no [[support]]"
        raise _refuse("support", k, allowed)
    return model.support_dof(int(k), direction("direction", d, SUPPORT_DOF_NAMES))


def column(model, n, d, allowed=DOF_NAMES):
    """The index in q of direction ``d`` of node ``n``, both checked (:func:`node`, :func:`direction`).

    Parameters
    ----------
    model : rotorgen.runtime.model.rotor.Rotor
        the model's data.
    n : object
        the node, as in the model file.
    d : object
        the direction, one of ``allowed``.
    allowed : sequence of str, optional
        default all four directions.

    Returns
    -------
    int

    Raises
    ------
    OptionError
        naming "node" or "direction".
    """
    return model.dof(node(model, "node", n), direction("direction", d, allowed))


def speeds_rpm(name, value, at_least=1):
    """A grid of speeds (rpm): ``(low, high, n)``, n evenly spaced from low to high, or the speeds themselves.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : tuple (low, high, n) or array_like of float
        a tuple of three with a whole third entry is a range; anything else is the list of speeds.
    at_least : int, optional
        the fewest speeds the analysis needs (a Campbell diagram: 2).

    Returns
    -------
    ndarray of shape (n,)
        the speeds (rpm), strictly increasing, each from 0 to MAX_RPM.

    Raises
    ------
    OptionError
        naming ``name`` and its value: a bad range, too few or too many speeds, speeds that do not increase.
    """
    return _grid(name, value, at_least, speed_rpm, (0.0, MAX_RPM), "speed", "rpm")


def frequencies_hz(name, value, at_least=1):
    """A grid of frequencies (Hz): ``(low, high, n)``, n evenly spaced from low to high, or the frequencies themselves.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : tuple (low, high, n) or array_like of float
        a tuple of three with a whole third entry is a range; anything else is the list of frequencies.
    at_least : int, optional
        the fewest frequencies the analysis needs.

    Returns
    -------
    ndarray of shape (n,)
        the frequencies (Hz), strictly increasing, each from 0 to :data:`MAX_FREQUENCY_HZ`.

    Raises
    ------
    OptionError
        naming ``name`` and its value, as :func:`speeds_rpm`.
    """
    return _grid(name, value, at_least, lambda n, x: number(n, x, 0.0, MAX_FREQUENCY_HZ), (0.0, MAX_FREQUENCY_HZ),
                 "frequency", "Hz")


def _grid(name, value, at_least, one, bounds, what, unit):
    """:func:`speeds_rpm` of any quantity: ``one(name, x)`` checks a range's end, ``bounds`` every listed value."""
    if isinstance(value, tuple) and len(value) == 3 and isinstance(value[2], numbers.Integral):
        low, high, n = value
        low, high = one(f"{name}[0] (low)", low), one(f"{name}[1] (high)", high)
        whole(f"{name}[2] (n)", n, at_least, MAX_POINTS)
        if not (low < high or (n == 1 and low == high)):
            raise OptionError(f"{name} = {value!r}: allowed is (low, high, n) with low < high ({unit})")
        return np.linspace(low, high, n)
    plural = "frequencies" if what == "frequency" else what + "s"
    try:
        values = np.array(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise OptionError(f"{name} = {value!r}: allowed is (low, high, n) or a list of {plural} ({unit})") from None
    if not at_least <= len(values) <= MAX_POINTS:
        raise OptionError(f"{name}: {len(values)} {plural}; allowed are {at_least} to {MAX_POINTS:,}")
    bad = [x for x in values if not (math.isfinite(x) and bounds[0] <= x <= bounds[1])]
    if bad:
        raise OptionError(f"{name}: {what} {float(bad[0])!r} {unit}; allowed are {plural} from {bounds[0]:g} to "
                          f"{bounds[1]:g} {unit}")
    if np.any(np.diff(values) <= 0):
        raise OptionError(f"{name} = {_shown(values)}: allowed are strictly increasing {plural} ({unit})")
    return values


def speed_range_rpm(name, value):
    """A range of speeds (rpm), ``(low, high)``, 0 < low <= high <= MAX_RPM: an operating speed range.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : tuple of two numbers

    Returns
    -------
    tuple of float
        (low, high) (rpm).

    Raises
    ------
    OptionError
    """
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        raise _refuse(name, value, "(low, high) in rpm, 0 < low <= high")
    low, high = speed_rpm(f"{name}[0] (low)", value[0], positive=True), speed_rpm(f"{name}[1] (high)", value[1], positive=True)
    if low > high:
        raise _refuse(name, value, "(low, high) in rpm, 0 < low <= high")
    return low, high


def _shown(speeds, most=6):
    text = ", ".join(f"{s:g}" for s in speeds[:most])
    return f"[{text}{', ...' if len(speeds) > most else ''}]"


def orders(name, value):
    """Excitation orders (multiples of the running speed), each finite and > 0.

    Parameters
    ----------
    name : str
        the argument, for the message.
    value : sequence of float

    Returns
    -------
    tuple of float

    Raises
    ------
    OptionError
        for an empty sequence or an order that is not a finite number > 0.
    """
    try:
        values = tuple(float(o) for o in value)
    except (TypeError, ValueError):
        values = ()
    if not values or not all(0 < o < math.inf for o in values):
        raise OptionError(f"{name} = {value!r}: allowed is a sequence of excitation orders > 0, e.g. (1, 2)")
    return values


def mode(n_modes, name, value):
    """A mode number, counted from 1 (as everywhere in rotorgen), of a result with ``n_modes`` modes.

    Parameters
    ----------
    n_modes : int
    name : str
        the argument, for the message.
    value : int

    Returns
    -------
    int
        the mode's index, counted from 0.

    Raises
    ------
    OptionError
        for a number outside 1..n_modes.
    """
    return whole(name, value, 1, n_modes) - 1
