"""One compiled step for a whole sweep: compiled once, before any point runs, and loaded by every worker.

The transient's block function takes the speed, J_lin's factors and the model's numbers as inputs
(:class:`~rotorgen.runtime.transient.stepper.Stepper`), so one compiled library serves every speed of a sweep and
every Monte Carlo draw of the same model (they change numbers, not the structure).  Left to the points, each worker
compiled it on its first point (two workers: the same compile twice, side by side), and every point whose rest
would last more than :data:`~rotorgen.runtime.transient.integrate.OPTIMISE_AFTER` started the optimised build in
a background compiler (:class:`~rotorgen.runtime.compile.Upgradable`), on the cores the other workers compute on.
:func:`compile_shared_step` builds the optimised library once, in the process that starts the sweep, into the
on-disk cache (:mod:`rotorgen.runtime.compile`): a worker's Upgradable then finds it, loads it (about 0.1 s) and
has nothing left to build.  Compiled and virtual-machine steps compute the same operations in the same order, so a
point's results do not depend on which ran it.  (Workers on other machines, which do not share this cache, compile
it once each, as before.)

``compile="auto"`` is decided for the sweep, not the point: the one compile is shared by all the points, so the
sweep compiles when its steps in all exceed :data:`~rotorgen.runtime.studies.strobe.COMPILE_MIN_STEPS`.
"""

from dataclasses import replace

from rotorgen.runtime.compile import compiled
from rotorgen.runtime.studies.strobe import COMPILE_MIN_STEPS
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.history import BLOCK_SIZE
from rotorgen.runtime.transient.stepper import Stepper


def sweep_compiles(compile, steps, n_points):
    """Whether the points of a sweep run compiled.

    Parameters
    ----------
    compile : bool or "auto"
        the runner's setting; "auto": when the sweep's steps in all exceed ``COMPILE_MIN_STEPS``.
    steps : int
        time steps of one point.
    n_points : int
        points still to run.

    Returns
    -------
    bool
    """
    return steps * n_points > COMPILE_MIN_STEPS if compile == "auto" else bool(compile)


def compile_shared_step(system, scheme, h):
    """Compile, optimised and into the on-disk cache, the block function that
    ``integrate.run(system, scheme, h=h, compile=True)`` at constant speed (any speed) calls.

    Parameters
    ----------
    system : System
        the model's (any model of the same structure shares the library).
    scheme : Scheme
        the integrator.
    h : float
        the time step (s).

    Returns
    -------
    casadi.Function
        the compiled block (CasADi's virtual machine where no compiler works, as
        :func:`rotorgen.runtime.compile.compiled`).
    """
    # integrate.run's stepper: the default Newton iterations, its block size, constant speed (Ω̇ = 0)
    stepper = Stepper(system, scheme, h, (0.0, 0.0), integrate.default_newton_iterations(scheme), BLOCK_SIZE,
                      compile=False)
    return compiled(stepper.block)


class SharedStep:
    """The ``prepare`` of a sweep's runner whose points are constant-speed transients of one model: a frozen dataclass
    with ``t_end``, ``h`` (s), ``scheme``, ``alpha``, ``compile`` and ``_base(cache)``, the model's Rotor."""

    def prepare(self, tasks, cache):
        """The runner of ``tasks``, its step compiled once, here, for all of them (module docstring).

        Parameters
        ----------
        tasks : sequence of dict
            the points still to run.
        cache : WorkerCache
            this process's (it keeps the model's System).

        Returns
        -------
        object
            this runner with ``compile`` True or False, decided for the whole sweep.
        """
        compile = sweep_compiles(self.compile, int(round(self.t_end / self.h)), len(tasks))
        if compile:
            compile_shared_step(cache.system(self._base(cache)), integrate.Scheme(self.scheme, self.alpha), self.h)
        return replace(self, compile=compile)
