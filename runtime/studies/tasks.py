"""The task types of :func:`rotorgen.runtime.studies.sweep.sweep` (its ``run_one``) and the task lists they run.

:class:`TransientPoint` is the runner of ``rotorgen sweep``: the transient
(:func:`rotorgen.runtime.transient.integrate.run`) of a model at ``params["speed_rpm"]``, the unbalance scaled by
``params["me_scale"]`` and the ball bearings' clearance by ``params["clearance_scale"]`` (both 1 if
absent), summarised by the peak-to-peak motion at the reported nodes.  :func:`speed_tasks` and
:func:`monte_carlo_tasks` make its task lists.  :class:`CampbellPoint` is a Campbell diagram of the
model with parameters set by path (``{"bearing.0.kvv": 2e7, "disc.1.mass": 8.0}``, see
:func:`apply_changes`), over a full factorial grid from :func:`grid_tasks`
(:class:`~rotorgen.runtime.studies.poincare_point.PoincarePoint`, one independent point of a brute-force bifurcation
diagram, has its own module).  Any other study is a ``run_one`` of its own.

The task types are frozen dataclasses of plain values, pickled to the Dask workers, which import them from
this module.
"""

import hashlib
import itertools
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rotorgen.runtime.errors import SweepError
from rotorgen.runtime.interrupts import raise_pending
from rotorgen.runtime.linear.campbell import campbell
from rotorgen.runtime.model.reader import Reader
from rotorgen.runtime.model.toml_io import loads, to_toml
from rotorgen.runtime.present.files_transient import transient_summary
from rotorgen.runtime.studies.shared_step import SharedStep, sweep_compiles
from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.post import spectrum
from rotorgen.runtime.units import RPM_PER_RAD_S

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib


# -- tasks and the transient runner of ``rotorgen sweep`` ----------------------------------------------


def speed_tasks(speeds_rpm):
    """One task per speed.

    Parameters
    ----------
    speeds_rpm : iterable of float
        rotor speeds (rpm).

    Returns
    -------
    list of dict
        ``[{"speed_rpm": s}, ...]``.
    """
    return [{"speed_rpm": float(s)} for s in speeds_rpm]


def monte_carlo_tasks(speeds_rpm, n, seed, unbalance_spread=0.1, clearance_spread=0.1):
    """``n`` draws at each speed: unbalance me × (1 + U(−u, u)) and ball-bearing clearance × (1 + U(−c, c)),
    u = ``unbalance_spread``, c = ``clearance_spread`` (fractions), from ``numpy.random.default_rng(seed)``.

    The same draws are used at every speed (common random numbers: speeds differ by speed alone).

    Parameters
    ----------
    speeds_rpm : iterable of float
        rotor speeds (rpm).
    n : int
        draws per speed, >= 1.
    seed : int
        the generator's seed.
    unbalance_spread, clearance_spread : float
        half-widths of the uniform factors, fractions from 0 to below 1 (0.1 is ±10 %).

    Returns
    -------
    list of dict
        per speed and draw ``{"speed_rpm", "draw", "seed", "me_scale", "clearance_scale"}``, speeds outermost.
    """
    if not (isinstance(n, int) and n >= 1):
        raise SweepError(f"monte carlo: n = {n!r}; need a whole number of draws >= 1")
    for name, x in (("unbalance_spread", unbalance_spread), ("clearance_spread", clearance_spread)):
        if not 0 <= x < 1:
            raise SweepError(f"monte carlo: {name} = {x!r}; allowed 0 <= spread < 1 (a fraction: 0.1 is ±10 %)")
    rng = np.random.default_rng(seed)
    me = 1 + rng.uniform(-unbalance_spread, unbalance_spread, n)
    clearance = 1 + rng.uniform(-clearance_spread, clearance_spread, n)
    return [{"speed_rpm": float(s), "draw": k, "seed": seed, "me_scale": float(me[k]), "clearance_scale": float(clearance[k])}
            for s in speeds_rpm for k in range(n)]


def perturbed(rotor, me_scale=1.0, clearance_scale=1.0):
    """``rotor`` with every unbalance's me times ``me_scale`` and every ball bearing's clearance times
    ``clearance_scale`` (its TOML source dropped: it no longer describes the model).

    Parameters
    ----------
    rotor : Rotor
        the model.
    me_scale, clearance_scale : float
        factors on the unbalances' me and the ball bearings' clearance; a clearance factor other than 1 needs a
        ball bearing (else SweepError).

    Returns
    -------
    Rotor
        the changed model.
    """
    changed = [b.perturbed(clearance_scale) if clearance_scale != 1.0 else None for b in rotor.bearings]
    if clearance_scale != 1.0 and not any(changed):
        raise SweepError(f"clearance_scale = {clearance_scale}: rotor {rotor.name!r} has no ball bearing whose clearance "
                         "could vary; set the clearance spread to 0")
    return replace(
        rotor, source="",
        unbalances=tuple(replace(u, me=u.me * me_scale) for u in rotor.unbalances),
        bearings=tuple(c or b for c, b in zip(changed, rotor.bearings)),
    )


@dataclass(frozen=True)
class TransientPoint(SharedStep):
    """The transient of a model at one speed, summarised: the runner of ``rotorgen sweep``.

    ``model_toml`` the model's TOML text; ``t_end`` (s), ``h`` (s), ``scheme`` and ``alpha`` as
    :func:`rotorgen.runtime.transient.integrate.run`; ``start`` "equilibrium" (static, under gravity) or "rest";
    ``compile`` True, False or "auto" (C for sweeps of more than
    :data:`rotorgen.runtime.studies.strobe.COMPILE_MIN_STEPS` steps in all, compiled once: :mod:`.shared_step`);
    ``nodes`` the reported nodes
    (default: the discs'); ``skip`` the fraction of the run left out of the peak-to-peak;
    ``allow_python_elements`` as :func:`rotorgen.runtime.model.toml_io.loads` (element paths in ``model_toml`` are
    read from the current folder: give them absolute, as :func:`rotorgen.runtime.model.toml_io.to_toml` writes them).

    Returns per point: ``status`` and ``message`` of the transient, ``steps``, ``retries``, ``worst_residual_N``,
    ``nodes``, ``peak_to_peak_v_m`` and ``peak_to_peak_w_m`` (lists, one per node), ``transient_wall_time_s``;
    arrays ``q_end`` and ``qd_end`` (the last state, m or rad and per s) and, for a completed run, the amplitude
    spectrum of v over the kept part at each node (:func:`rotorgen.runtime.transient.post.spectrum`):
    ``spectrum_hz`` (n_f,) and ``spectrum_v_m`` (n_nodes, n_f), the rows of a waterfall.
    """

    model_toml: str
    t_end: float
    h: float = 1e-4
    scheme: str = "newmark"
    alpha: float = 0.0
    start: str = "equilibrium"
    compile: object = "auto"
    nodes: tuple = ()
    skip: float = 0.5
    allow_python_elements: bool = False

    def describe(self):
        config = {k: getattr(self, k) for k in ("t_end", "h", "scheme", "alpha", "start", "compile", "nodes", "skip")}
        return {"runner": "transient", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(), **config}

    def cost(self, params):
        """A point's relative cost, so that the dearest run first: its unbalance force me Ω², as the Newton iterations
        a step needs grow with it (the turbocharger: 2.0 a step at 1000 rpm, 3.7 at 8000; benchmarks/RESULTS_sweep.md).

        Parameters
        ----------
        params : dict
            the point's.

        Returns
        -------
        float
        """
        return params.get("me_scale", 1.0) * params["speed_rpm"] ** 2

    def _base(self, cache):
        return cache.get(("rotor", hashlib.sha256(self.model_toml.encode()).hexdigest()),
                         lambda: loads(self.model_toml, allow_python_elements=self.allow_python_elements))

    def __call__(self, params, cache):
        base = self._base(cache)
        me, clearance = params.get("me_scale", 1.0), params.get("clearance_scale", 1.0)
        rotor = base if me == 1.0 and clearance == 1.0 else perturbed(base, me, clearance)
        system = cache.system(rotor)
        speed = params["speed_rpm"] / RPM_PER_RAD_S
        q0 = system.static_equilibrium(speed) if self.start == "equilibrium" else None
        compile = sweep_compiles(self.compile, int(round(self.t_end / self.h)), 1)
        tr = integrate.run(system, integrate.Scheme(self.scheme, self.alpha), h=self.h, t_end=self.t_end, speed=speed,
                           q0=q0, compile=compile)
        if tr.status == "interrupted":  # Ctrl-C or SIGTERM in a serial sweep: the point is not finished, not recorded
            raise_pending()
            raise KeyboardInterrupt
        nodes = list(self.nodes) or sorted(d.node for d in rotor.discs) or [0]
        summary = transient_summary(tr, nodes, self.skip)
        spectra = {}
        if tr.status == "completed" and len(tr.t) * (1 - self.skip) >= 16:  # the waterfall's rows: v at each node
            rows = [spectrum(tr, node, "v", self.skip) for node in nodes]
            spectra = {"spectrum_hz": rows[0].frequency_hz, "spectrum_v_m": np.array([r.amplitude for r in rows])}
        return {
            "status": tr.status, "message": tr.message, "steps": tr.steps, "worst_residual_N": tr.worst_residual,
            "transient_wall_time_s": tr.wall_time, "retries": tr.retries, "nodes": nodes,
            "peak_to_peak_v_m": [n["peak_to_peak_v_m"] for n in summary["nodes"]],
            "peak_to_peak_w_m": [n["peak_to_peak_w_m"] for n in summary["nodes"]],
            "q_end": tr.q[-1], "qd_end": tr.qd[-1], **spectra,
        }


# -- model parameters by path, Campbell grids and Poincaré points --------------------------------------
#
# A parameter path names one value of the model's canonical TOML document (the document
# :func:`rotorgen.runtime.model.toml_io.to_toml` writes, whatever spelling the model file used), as
# dot-separated parts: a top-level table and its key ("damping.beta", "gravity.g_v"), an array of
# tables, the entry's index from 0 and its key ("bearing.0.kvv", "disc.1.mass", "shaft.2.outer_diameter"),
# or nested tables ("materials.steel.E", "shaft.0.element_parameters.P").  The path must name a value
# the document already holds (e.g. a linear bearing's kvv, kww, kvw, kwv, cvv, ...; a ball bearing's
# clearance, contact_stiffness, ...), and the new value must be of the same kind (a number for a number,
# a list for a tabulated list).  The changed document is read by the model loader, so a value it does
# not allow (a negative mass) is refused with the loader's message.  Indices count from 0: "bearing.0"
# is the loader's "[[bearing]] #1".


def _canonical_document(model_toml, allow_python_elements=False):
    return tomllib.loads(to_toml(loads(model_toml, allow_python_elements=allow_python_elements)))


def _locate_path(doc, path):
    """(container, key) of the value ``path`` names in ``doc``, or SweepError naming the path and what is allowed."""
    if not isinstance(path, str) or not path or any(not p for p in path.split(".")):
        raise SweepError(f"parameter path {path!r}: need dot-separated parts such as 'bearing.0.kvv' or 'disc.1.mass'")
    parts = path.split(".")
    node, where = doc, ""
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list) and node and all(isinstance(e, dict) for e in node):
            if not part.isdigit() or int(part) >= len(node):
                raise SweepError(f"parameter path {path!r}: '{where}' has {len(node)} entries, not {part!r}; allowed: an index "
                                 f"0..{len(node) - 1} (counted from 0)")
            key = int(part)
        elif isinstance(node, dict):
            if part not in node:
                allowed = ", ".join(sorted(map(str, node))) or "nothing"
                head = f"'{where}'" if where else "the model"
                raise SweepError(f"parameter path {path!r}: {head} has no {part!r}; allowed: {allowed}")
            key = part
        else:
            raise SweepError(f"parameter path {path!r}: '{where}' is a value ({node!r}), not a table; the path must end there")
        if last:
            if isinstance(node[key], dict) or (isinstance(node[key], list) and node[key] and isinstance(node[key][0], dict)):
                inner = node[key]
                allowed = ", ".join(sorted(map(str, inner))) if isinstance(inner, dict) else f"an index 0..{len(inner) - 1}"
                raise SweepError(f"parameter path {path!r} names a table, not a value; continue it with one of: {allowed}")
            return node, key
        node, where = node[key], f"{where}.{part}" if where else part
    raise AssertionError("unreachable")


def _kind(value):
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


def check_paths(model_toml, paths, allow_python_elements=False):
    """Raise SweepError for the first of ``paths`` that names no value of the model (see ``apply_changes``).

    Parameters
    ----------
    model_toml : str
        the model's TOML text.
    paths : iterable of str
        parameter paths (the comment on parameter paths above :func:`_canonical_document`).
    allow_python_elements : bool
        as :func:`rotorgen.runtime.model.toml_io.loads`.
    """
    doc = _canonical_document(model_toml, allow_python_elements)
    for path in paths:
        _locate_path(doc, path)


def apply_changes(model_toml, changes, allow_python_elements=False):
    """The Rotor of ``model_toml`` with each value named by a parameter path set: ``{"bearing.0.kvv": 2e7}``.

    Paths are over the model's canonical TOML document (see the comment above :func:`check_paths`); a path
    that names no value, or a value of another kind, raises :class:`SweepError` naming the path and what is
    allowed; a value the model loader refuses raises its :class:`rotorgen.runtime.errors.ModelError`.

    Parameters
    ----------
    model_toml : str
        the model's TOML text.
    changes : dict
        {parameter path: new value}, each value of the kind the model holds there.
    allow_python_elements : bool
        as :func:`rotorgen.runtime.model.toml_io.loads` (a Python element module is run only then).

    Returns
    -------
    Rotor
        the changed model, without TOML source.
    """
    doc = _canonical_document(model_toml, allow_python_elements)
    for path, value in changes.items():
        container, key = _locate_path(doc, path)
        old = container[key]
        if _kind(value) != _kind(old) and not (_kind(old) == "a number" and _kind(value) == "a number"):
            raise SweepError(f"parameter path {path!r} = {value!r}: the model holds {_kind(old)} there ({old!r}); "
                             f"allowed: {_kind(old)}")
        container[key] = float(value) if isinstance(old, float) and _kind(value) == "a number" else value
    where = "the sweep's model with " + ", ".join(f"{p} = {v!r}" for p, v in changes.items()) if changes else "the sweep's model"
    return replace(Reader(where, Path.cwd(), allow_python_elements).rotor(doc), source="")


def grid_tasks(axes):
    """The full factorial grid of ``axes``: one task per combination, the last axis varying fastest, e.g.
    ``grid_tasks({"bearing.0.kvv": [1e7, 2e7], "disc.1.mass": [3.0, 8.0]})`` gives 4 tasks.

    Parameters
    ----------
    axes : dict
        {parameter path or name: non-empty list of values}.

    Returns
    -------
    list of dict
        one {name: value} per combination.
    """
    if not isinstance(axes, dict) or not axes:
        raise SweepError(f"grid_tasks: need a dict of parameter -> list of values, got {axes!r}")
    for name, values in axes.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) == 0:
            raise SweepError(f"grid_tasks: {name!r} = {values!r}; allowed: a non-empty list of values")
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*(list(axes[n]) for n in names))]


def _model_cached(cache, model_toml, changes, allow_python_elements=False):
    """The changed Rotor, built once per worker for the same model and changes."""
    digest = hashlib.sha256(model_toml.encode()).hexdigest()
    key = ("changed-rotor", digest, json.dumps(changes, sort_keys=True))
    return cache.get(key, lambda: apply_changes(model_toml, changes, allow_python_elements))


def _merged(fixed, params, reserved=()):
    changes = dict(fixed)
    for path, value in params.items():
        if path in reserved:
            continue
        if path in changes:
            raise SweepError(f"parameter path {path!r} is both fixed by the runner ({changes[path]!r}) and swept ({value!r})")
        changes[path] = value
    return changes


@dataclass(frozen=True)
class CampbellPoint:
    """A Campbell diagram (:func:`rotorgen.runtime.linear.campbell.campbell`) of a model with parameters set by path.

    ``model_toml`` the model's TOML text; ``speeds_rpm`` the speed grid (rpm, increasing); ``n_modes``,
    ``orders`` as ``campbell``; ``changes`` parameter paths set at every point (``{}``: none).  Each task
    is a dict of parameter path -> value (module comment above :func:`check_paths`), e.g.
    ``{"bearing.0.kvv": 2e7, "disc.1.mass": 8.0}``; :func:`grid_tasks` makes a full factorial grid.
    ``sweep`` checks every task's paths before running any (``check``).

    Returns per point: arrays ``frequency_hz`` and ``damping_ratio`` (n_speeds × n_branches),
    ``speeds_rpm``; values ``critical_speeds_rpm``, ``critical_branches``, ``critical_orders``,
    ``critical_frequencies_hz``, ``critical_whirl`` (lists, in order of speed), ``branch_whirl`` and
    ``threshold_speeds_rpm`` (the stability thresholds).
    """

    model_toml: str
    speeds_rpm: tuple
    n_modes: int = 8
    orders: tuple = (1.0,)
    changes: dict = field(default_factory=dict)
    allow_python_elements: bool = False

    def describe(self):
        return {"runner": "campbell", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(),
                "speeds_rpm": [float(s) for s in self.speeds_rpm], "n_modes": self.n_modes,
                "orders": [float(o) for o in self.orders], "changes": dict(self.changes)}

    def check(self, tasks):
        """Refuse bad tasks before any runs: every parameter path must name a value of the model.

        Parameters
        ----------
        tasks : sequence of dict
            the points' parameter paths and values.

        Raises
        ------
        SweepError
            for a path that names no value of the model, or one that is both in ``changes`` and swept.
        """
        check_paths(self.model_toml, set(self.changes) | {p for t in tasks for p in t}, self.allow_python_elements)
        for t in tasks:
            _merged(self.changes, t)

    def __call__(self, params, cache):
        rotor = _model_cached(cache, self.model_toml, _merged(self.changes, params), self.allow_python_elements)
        c = campbell(assemble(rotor), np.asarray(self.speeds_rpm, float) / RPM_PER_RAD_S, self.n_modes, tuple(self.orders))
        return {
            "frequency_hz": c.frequency_hz, "damping_ratio": c.damping_ratio, "speeds_rpm": c.speeds * RPM_PER_RAD_S,
            "critical_speeds_rpm": [float(x.speed * RPM_PER_RAD_S) for x in c.critical_speeds],
            "critical_branches": [x.branch + 1 for x in c.critical_speeds],  # numbered from 1, as printed
            "critical_orders": [float(x.order) for x in c.critical_speeds],
            "critical_frequencies_hz": [x.frequency_hz for x in c.critical_speeds],
            "critical_whirl": [x.whirl for x in c.critical_speeds],
            "branch_whirl": list(c.branch_whirl),
            "threshold_speeds_rpm": [float(t.speed * RPM_PER_RAD_S) for t in c.thresholds],
        }
