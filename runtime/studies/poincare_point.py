"""One independent point of a brute-force bifurcation diagram as a task of :func:`rotorgen.runtime.studies.sweep.sweep`:
:class:`PoincarePoint` (a transient from the start state, sampled once per revolution or ball pass by
:mod:`rotorgen.runtime.studies.strobe`), so that a diagram over many speeds runs on a Dask cluster and resumes.

A frozen dataclass of plain values, pickled to the Dask workers, which import it from this module.
"""

import hashlib
from dataclasses import dataclass, field

import numpy as np

from rotorgen.runtime.errors import SweepError
from rotorgen.runtime.studies.shared_step import SharedStep
from rotorgen.runtime.studies.strobe import SAMPLINGS, Options, run_point
from rotorgen.runtime.studies.tasks import _merged, _model_cached, check_paths
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.units import RPM_PER_RAD_S


@dataclass(frozen=True)
class PoincarePoint(SharedStep):
    """One independent point of a brute-force bifurcation diagram: a transient at one speed from the start
    state, sampled once per revolution or per ball pass (the sampling, the run and the start state are those
    of :mod:`rotorgen.runtime.studies.bifurcation_diagram` with ``continuation=False``: :mod:`rotorgen.runtime.studies.strobe`).

    ``model_toml``; ``node``, ``dof`` the sampled coordinate; ``t_end`` (s, rounded up to whole sampling
    periods), ``h`` (s), ``skip``, ``sampling`` ("revolution" or "ball_pass"), ``scheme``, ``alpha``,
    ``start`` ("equilibrium" or "rest"), ``compile`` as ``bifurcation_diagram.sweep`` ("auto": compiled where the
    sweep's steps in all exceed :data:`~rotorgen.runtime.studies.strobe.COMPILE_MIN_STEPS`, the step compiled
    once before any point: :mod:`rotorgen.runtime.studies.shared_step`); ``changes``
    parameter paths set at every point.  Each task holds the speed, ``"speed_rpm"`` or ``"speed_rad_s"``,
    and optionally parameter paths (a diagram against a model parameter: ``grid_tasks`` over a path at
    one speed).  A diagram over many speeds: ``sweep(speed_tasks(rpm), PoincarePoint(...), folder,
    scheduler=...)``, or ``bifurcation_diagram.speed_sweep(..., continuation=False, results_path=folder)``.

    Returns per point: values ``status`` ("completed" or "stopped"; a failed run is a failed point),
    ``message``, ``period_s``, ``speed_rad_s``, ``n_samples``, ``transient_wall_time_s``; arrays ``samples``
    and, for a completed run, ``q_end``, ``qd_end``.
    """

    model_toml: str
    node: int
    dof: str = "v"
    t_end: float = 1.0
    h: float = 1e-4
    skip: float = 0.5
    sampling: str = "revolution"
    scheme: str = "newmark"
    alpha: float = 0.0
    start: str = "equilibrium"
    compile: object = "auto"
    changes: dict = field(default_factory=dict)
    allow_python_elements: bool = False

    SPEEDS = ("speed_rpm", "speed_rad_s")

    def describe(self):
        config = {k: getattr(self, k) for k in ("node", "dof", "t_end", "h", "skip", "sampling", "scheme", "alpha",
                                                "start", "compile")}
        return {"runner": "poincare", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(),
                **config, "changes": dict(self.changes)}

    def check(self, tasks):
        """Refuse bad tasks before any runs: the sampling, each task's speed and the parameter paths.

        Parameters
        ----------
        tasks : sequence of dict
            the points' parameters: one of ``"speed_rpm"`` or ``"speed_rad_s"`` and optionally parameter paths.

        Raises
        ------
        SweepError
            for a sampling not in SAMPLINGS, a task without exactly one speed, a path that is both in ``changes``
            and swept, or a path that names no value of the model.
        """
        if self.sampling not in SAMPLINGS:
            raise SweepError(f"PoincarePoint: sampling = {self.sampling!r}; allowed: {', '.join(map(repr, SAMPLINGS))}")
        for k, t in enumerate(tasks):
            if sum(s in t for s in self.SPEEDS) != 1:
                raise SweepError(f"tasks[{k}] = {t!r}: a Poincaré point needs one of 'speed_rpm' or 'speed_rad_s'")
            _merged(self.changes, t, self.SPEEDS)
        check_paths(self.model_toml, set(self.changes) | {p for t in tasks for p in t if p not in self.SPEEDS},
                    self.allow_python_elements)

    def _base(self, cache):
        return _model_cached(cache, self.model_toml, dict(self.changes), self.allow_python_elements)

    def __call__(self, params, cache):
        rotor = _model_cached(cache, self.model_toml, _merged(self.changes, params, self.SPEEDS), self.allow_python_elements)
        system = cache.system(rotor)
        speed = params["speed_rad_s"] if "speed_rad_s" in params else params["speed_rpm"] / RPM_PER_RAD_S
        opts = Options(self.node, self.dof, float(self.t_end), float(self.h), float(self.skip), self.sampling,
                       integrate.Scheme(self.scheme, self.alpha), self.start, self.compile)
        samples, period, status, message, q_end, qd_end, wall = run_point(system, speed, None, opts)
        if status == "interrupted":
            raise KeyboardInterrupt  # Ctrl-C in a serial sweep: the point is not finished, it is not recorded
        if status == "failed":
            raise SweepError(message)
        out = {"status": status, "message": message, "period_s": period, "speed_rad_s": speed,
               "n_samples": len(samples), "transient_wall_time_s": wall, "samples": np.asarray(samples, float)}
        if q_end is not None:
            out.update(q_end=np.asarray(q_end, float), qd_end=np.asarray(qd_end, float))
        return out
