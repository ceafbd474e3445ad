"""The transient of the Python API: :func:`transient` integrates the rotor's nonlinear equations of motion at a
constant speed or over a run-up and returns a :class:`TransientResult` (histories by node and direction, their
plots, the results file).  ``rotorgen transient`` is this function, its files, plots and summary."""

from rotorgen.runtime.api import arguments
from rotorgen.runtime.api.result import Result
from rotorgen.runtime.errors import IntegrationError, OptionError
from rotorgen.runtime.present import files_transient
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.contacts import contact_lines
from rotorgen.runtime.transient.history import BLOCK_SIZE, check_memory
from rotorgen.runtime.transient.post import poincare, run_up, run_up_spectra, spectrum
from rotorgen.runtime.transient.schemes import SCHEMES
from rotorgen.runtime.units import MAX_RPM, RPM_PER_RAD_S

#: HHT-α's α where none is given (numerical damping of the highest modes, second order kept).
HHT_ALPHA = -0.05
#: The initial states: the static equilibrium under gravity at the start speed, or q = 0.
STARTS = ("equilibrium", "rest")


def transient(rotor, t_end, speed_rpm=1000.0, acceleration_rpm_s=0.0, step=1e-4, scheme="newmark", alpha=None,
              start="equilibrium", output_every=1, newton_rtol=1e-8, progress=None, compile=True):
    """Integrate the rotor's equations of motion (seals, ball bearings exactly) from t = 0 to ``t_end``.

    The speed is Ω(t) = ``speed_rpm`` + ``acceleration_rpm_s`` t: a run-up (> 0) or coast-down (< 0) adds the Ω̇ terms
    of the derivation (docs/transient.md).  The command line's default scheme is Houbolt's, the paper's; the API's is
    Newmark's average acceleration (unconditionally stable, no numerical damping, exact for the energy of a linear
    rotor).

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
        the model; its CasADi system is built once and kept (``rotor.runtime_system``).
    t_end : float
        simulated time (s), > 0, a whole number of steps.
    speed_rpm : float, optional
        speed at t = 0 (rpm), 0 to MAX_RPM; default 1000 (the paper's).
    acceleration_rpm_s : float, optional
        Ω̇ (rpm/s); default 0 (constant speed).  Not 0 needs ``speed_rpm`` > 0.
    step : float, optional
        time step h (s), 0 < h <= t_end; default 1e-4.
    scheme : str, optional
        "newmark" (default), "hht", "houbolt" or "sdirk" (5-stage SDIRK of order 4).
    alpha : float, optional
        HHT-α's α, -1/3..0 (default -0.05); for ``scheme="hht"`` only.
    start : str, optional
        "equilibrium" (the static equilibrium under gravity, default) or "rest" (q = 0).
    output_every : int, optional
        keep every N-th step, 1..the run's steps; default 1.
    newton_rtol : float, optional
        Newton tolerance of each step relative to the force scale, in (0, 1); default 1e-8.
    progress : callable, optional
        ``progress(t, t_end)``, called after each block of steps.
    compile : bool, optional
        compile the steps to C (default; cached by the model's structure, docs/transient.md) or not (CasADi's VM).

    Returns
    -------
    TransientResult
        the run, completed or not: an event (a seal closing, a ball past its limit) or Ctrl-C stops it with what was
        computed kept, its ``status`` and ``message`` saying so.

    Raises
    ------
    OptionError
        for an argument out of its range, a step that does not divide the run, or a history that would not fit in
        memory (before any work).
    """
    t_end = arguments.number("t_end", t_end, 0.0, low_open=True)
    step = arguments.number("step", step, 0.0, t_end, low_open=True)
    steps = _whole_steps(t_end, step)
    speed_rpm = arguments.speed_rpm("speed_rpm", speed_rpm)
    acceleration_rpm_s = arguments.number("acceleration_rpm_s", acceleration_rpm_s)
    if acceleration_rpm_s != 0 and not speed_rpm > 0:
        raise OptionError(f"acceleration_rpm_s = {acceleration_rpm_s:g} from speed_rpm = {speed_rpm:g}: the start speed must "
                          "be > 0 (the order tracking follows the spin angle; the paper's seal closure is undefined at rest)")
    end_rpm = speed_rpm + acceleration_rpm_s * t_end
    if acceleration_rpm_s != 0 and not 0 < end_rpm <= MAX_RPM:
        raise OptionError(f"acceleration_rpm_s = {acceleration_rpm_s:g} from speed_rpm = {speed_rpm:g} over t_end = "
                          f"{t_end:g} s ends at {end_rpm:g} rpm; allowed: an end speed > 0 and <= {MAX_RPM:g} rpm")
    output_every = arguments.whole("output_every", output_every, 1, steps)
    arguments.flag("compile", compile, "True (compile the steps to C) and False (CasADi's virtual machine)")
    newton_rtol = arguments.number("newton_rtol", newton_rtol, 0.0, 1.0, low_open=True, high_open=True)
    schema = integration_scheme(scheme, alpha)
    arguments.choice("start", start, STARTS)
    fits_in_memory(rotor.model.n_dofs, t_end, step, steps, output_every)
    system = rotor.runtime_system
    speed = speed_rpm / RPM_PER_RAD_S
    q0 = system.static_equilibrium(speed) if start == "equilibrium" else None
    tr = integrate.run(system, schema, h=step, t_end=t_end, speed=speed, q0=q0, rtol=newton_rtol,
                       output_every=output_every, progress=progress, acceleration=acceleration_rpm_s / RPM_PER_RAD_S,
                       compile=compile)
    return TransientResult(rotor, tr, t_end)


def _whole_steps(t_end, step):
    """The run's number of steps; OptionError unless ``t_end`` is a whole number of them (to round-off): the integrator
    takes round(t_end / step) steps, so another length would end the run early or late, unsaid."""
    steps = round(t_end / step)
    if abs(t_end / step - steps) > 1e-6 * max(1, steps):
        raise OptionError(f"t_end = {t_end:g} s is {t_end / step:.6g} steps of step = {step:g} s; allowed: a whole "
                          f"number of steps (the run would end at {steps * step:g} s)")
    return steps


def integration_scheme(name, alpha):
    """The integrator's Scheme, checked: the API's ``scheme`` and ``alpha`` arguments.

    Parameters
    ----------
    name : str
        "newmark", "hht", "houbolt" or "sdirk".
    alpha : float or None
        HHT-α's α, -1/3..0, for "hht" only; None: :data:`HHT_ALPHA` for "hht".

    Returns
    -------
    rotorgen.runtime.transient.integrate.Scheme

    Raises
    ------
    OptionError
        for another name, an α out of range or an α given for another scheme.
    """
    arguments.choice("scheme", name, SCHEMES)
    if alpha is not None and name != "hht":
        raise OptionError(f"alpha = {alpha!r} for scheme = {name!r}: allowed for scheme 'hht' only")
    if name != "hht":
        return integrate.Scheme(name)
    return integrate.Scheme(name, arguments.number("alpha", HHT_ALPHA if alpha is None else alpha, -1 / 3, 0.0))


def fits_in_memory(n, t_end, step, steps, output_every=None):
    """Refuse a run whose kept history would not fit in memory (the integrator's own estimate), before the
    equilibrium and any compilation rather than at the run's start.

    Parameters
    ----------
    n : int
        the model's number of coordinates.
    t_end, step : float
        the run's length and time step (s), for the message.
    steps : int
        the run's number of steps.
    output_every : int, optional
        every how many steps one is kept, the caller's argument; default None: every step, an analysis that keeps
        them all (the message then names no ``output_every``).

    Raises
    ------
    OptionError
        naming ``t_end``, ``step`` (and ``output_every``), with the integrator's figures.
    """
    try:
        check_memory(n, steps, output_every or 1, BLOCK_SIZE, step)
    except IntegrationError as exc:
        every = "" if output_every is None else f" and output_every = {output_every}"
        raise OptionError(f"t_end = {t_end:g} s at step = {step:g} s{every}: not enough memory: {exc}") from None


def _reported_nodes(model):
    """The nodes a run's summary reports: the discs' and the bearings'."""
    return sorted({d.node for d in model.discs} | {b.node for b in model.bearings})


def _spectrum_node(model, node):
    """``node`` checked, or by default the last disc's (the first reported node without discs, else 0)."""
    if node is None:
        return model.discs[-1].node if model.discs else (_reported_nodes(model) or [0])[0]
    return arguments.node(model, "node", node)


class TransientSpectra:
    """The frequency views every :class:`TransientResult` has (of its ``data``, the run, on its ``rotor``): the
    spectrum, the order tracking and short-time spectra, the waterfall and the Poincaré section."""

    def spectrum(self, node=None, direction="v", skip=0.5, max_hz=None, ax=None, path=None):
        """The amplitude spectrum (µm against Hz, Hann window) of the steady part of one coordinate, with the rotor's
        lines (1×, each ball bearing's cage and ball-pass lines; the paper's Fig. 3).

        Parameters
        ----------
        node : int, optional
            default the last disc's.
        direction : str, optional
            "v" (default), "w", "theta_y" or "theta_z".
        skip : float, optional
            the fraction of the run discarded as start-up; default 0.5.
        max_hz : float, optional
            the frequency axis' end (Hz); default 3 × the highest rotor line or further to every component above 1 %
            of the peak.
        ax : matplotlib.axes.Axes, optional
            default a new figure.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_spectra import spectrum_plot

        node, direction = _spectrum_node(self.rotor.model, node), arguments.direction("direction", direction)
        return spectrum_plot(spectrum(self.data, node, direction, skip), path, max_hz, rotor_name=self.rotor.name, ax=ax)

    def order_tracks(self, nodes=None):
        """The order tracking of a run-up (or of any run at a positive speed): per node the 1× amplitude, phase and
        peak-to-peak of v and w, revolution by revolution, against the speed.

        Parameters
        ----------
        nodes : list of int, optional
            default the disc and bearing nodes.

        Returns
        -------
        list of rotorgen.runtime.transient.post.RunUp

        Raises
        ------
        ValueError
            where the run covers no whole revolution or has fewer than 8 samples a revolution.
        """
        nodes = _reported_nodes(self.rotor.model) if nodes is None else [arguments.node(self.rotor.model, "nodes", n) for n in nodes]
        return [run_up(self.data, n) for n in nodes]

    def run_up_plot(self, tracks=None, path=None):
        """The order tracking drawn: 1× amplitude and peak-to-peak against speed (rpm), one colour per node.

        Parameters
        ----------
        tracks : list of RunUp, optional
            default :meth:`order_tracks` of the reported nodes.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_transient import run_up_plot

        return run_up_plot(self.data, self.order_tracks() if tracks is None else tracks, path=path)

    def run_up_spectra(self, node=None, direction="v"):
        """Short-time spectra of one coordinate over equal windows of the run (a run-up or at constant speed), for
        :meth:`waterfall`.

        Parameters
        ----------
        node : int, optional
            default the last disc's.
        direction : str, optional
            default "v".

        Returns
        -------
        (list of rotorgen.runtime.transient.post.Spectrum, ndarray)
            the spectra and their windows' mean speeds (rpm).

        Raises
        ------
        ValueError
            where a window holds fewer than 16 samples.
        """
        return run_up_spectra(self.data, _spectrum_node(self.rotor.model, node), arguments.direction("direction", direction))

    def waterfall(self, spectra=None, max_hz=None, path=None):
        """The short-time spectra against the speed (rpm) of a run-up, its order lines; at constant speed against
        time (s), how the spectrum settles or a subharmonic grows.

        Parameters
        ----------
        spectra : (list of Spectrum, ndarray), optional
            :meth:`run_up_spectra` of the last disc's v by default.
        max_hz : float, optional
            the frequency axis' end (Hz).
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_spectra import waterfall

        spectra, speeds = self.run_up_spectra() if spectra is None else spectra
        rows = speeds if self.data.p[1] != 0 else None  # constant speed: rows in time
        return waterfall(spectra, rows, path, max_hz, rotor_name=self.rotor.name)

    def poincare(self, node=None, skip=0.5, path=None):
        """The Poincaré section of a constant-speed run: v against w (µm) once per revolution after the start-up,
        one dot per revolution (one point: periodic 1×; k points: a 1/k subharmonic; a closed curve:
        quasi-periodic).

        Parameters
        ----------
        node : int, optional
            default the last disc's.
        skip : float, optional
            the fraction of the run discarded as start-up, 0 <= skip < 1; default 0.5.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        OptionError
            for a run-up or a run at rest (no once-per-revolution section), a node the model does not have or a
            ``skip`` out of range.
        """
        from rotorgen.runtime.present.plots_spectra import poincare_plot

        if self.data.p[1] != 0 or not self.data.p[0] > 0:
            raise OptionError("poincare: the section samples once per revolution and needs a run at a constant speed "
                              "> 0; allowed: a run with acceleration_rpm_s = 0 and speed_rpm > 0")
        skip = arguments.number("skip", skip, 0.0, 1.0, high_open=True)
        node = _spectrum_node(self.rotor.model, node)
        return poincare_plot(poincare(self.data, node, skip), path, rotor_name=self.rotor.name)


class TransientResult(TransientSpectra, Result):
    """A transient run of a rotor: the coordinates and velocities against time, by node and direction, and the
    frequency views of :class:`TransientSpectra`.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
        the model it ran on.
    data : rotorgen.runtime.transient.integrate.Transient
        the run (``data.t``, ``data.q``, ``data.qd``, ``data.status``, ...).
    t_end : float
        the run's planned end (s); it stopped earlier where ``status`` says so.
    """

    def __init__(self, rotor, data, t_end):
        super().__init__(rotor, data)
        self.t_end = t_end

    time = property(lambda self: self.data.t, doc="The output times (s), shape (n_out,).")
    q = property(lambda self: self.data.q, doc="The coordinates at the output times (m, rad), shape (n_out, n_dofs), "
                                               "four per node (v, w, theta_y, theta_z).")
    qd = property(lambda self: self.data.qd, doc="The velocities at the output times (m/s, rad/s), as :attr:`q`.")
    speed_rpm = property(lambda self: self.data.speed * RPM_PER_RAD_S, doc="The speed at the output times (rpm).")
    status = property(lambda self: self.data.status,
                      doc='"completed", "stopped" (an event: see :attr:`message`) or "interrupted" (Ctrl-C or SIGTERM).')
    message = property(lambda self: self.data.message, doc='What stopped the run ("" when completed).')

    def displacement(self, node, direction="v"):
        """The history of one coordinate.

        Parameters
        ----------
        node : int
            the node, as in the model file.
        direction : str, optional
            "v", "w" (m), "theta_y" or "theta_z" (rad); default "v".

        Returns
        -------
        ndarray of shape (n_out,)

        Raises
        ------
        OptionError
            for a node or direction the model does not have.
        """
        return self.data.q[:, arguments.column(self.rotor.model, node, direction)]

    def velocity(self, node, direction="v"):
        """The history of one velocity (m/s or rad/s), as :meth:`displacement` takes its arguments.

        Parameters
        ----------
        node : int
        direction : str, optional

        Returns
        -------
        ndarray of shape (n_out,)
        """
        return self.data.qd[:, arguments.column(self.rotor.model, node, direction)]

    def to_xarray(self):
        """The run as a dataset (:func:`~rotorgen.runtime.present.files_transient.transient_dataset`), with the
        attribute ``t_end_s``, the run's planned end (:attr:`t_end`).

        Returns
        -------
        xarray.Dataset
        """
        ds = files_transient.transient_dataset(self.data)
        ds.attrs["t_end_s"] = float(self.t_end)
        return ds

    def to_dict(self):
        """The run as plain data, as summary.json holds it: status, cost, and at the disc and bearing nodes the mean
        and peak-to-peak of v and w over the second half.

        Returns
        -------
        dict
        """
        return files_transient.transient_summary(self.data, _reported_nodes(self.rotor.model))

    def summary(self):
        """The run in a few lines: speed, scheme, step, status, cost; the peak-to-peak at the reported nodes.

        Returns
        -------
        list of str
        """
        tr = self.data
        start, end = tr.p[0] * RPM_PER_RAD_S, (tr.p[0] + tr.p[1] * self.t_end) * RPM_PER_RAD_S
        what = f"{start:g} rpm" if tr.p[1] == 0 else f"{start:g} → {end:g} rpm ({tr.p[1]:.4g} rad/s²)"
        lines = [f"transient at {what}, {tr.scheme.name}, h = {tr.h:g} s: {tr.status} after {tr.steps} steps "
                 f"({tr.wall_time:.1f} s); worst Newton residual {tr.worst_residual:.2e} N"]
        lines += (["  " + tr.message] if tr.message else []) + contact_lines(tr.system, tr.contacts)
        return lines + [f"  node {n['node']} {n['label']}: peak-to-peak v {n['peak_to_peak_v_m'] * 1e6:.3f} um, "
                        f"w {n['peak_to_peak_w_m'] * 1e6:.3f} um" for n in self.to_dict()["nodes"]]

    def plot(self, ax=None, nodes=None, directions=("w", "v"), path=None):
        """Time histories: one row per node, one column per direction (µm, µrad against s; the paper's Fig. 2).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            draw one node's one direction into these axes; default a new figure.
        nodes : list of int, optional
            default the disc nodes (the bearings' without discs).
        directions : sequence of str, optional
            default ("w", "v").
        path : str or Path, optional
            also save the figure there (.png, .pdf, .svg).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_transient import time_histories

        return time_histories(self.data, nodes, directions, path=path, ax=ax)

    def orbit(self, node=None, skip=0.5, ax=None, path=None):
        """The orbit (w across, v up, µm) of the steady part at ``node``, with the clearance circles there.

        Parameters
        ----------
        node : int, optional
            default one panel for each bearing and disc node.
        skip : float, optional
            the fraction of the run discarded as start-up, 0 <= skip < 1; default 0.5.
        ax : matplotlib.axes.Axes, optional
            draw the one node's orbit into these axes; default a new figure.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_transient import orbits

        nodes = None if node is None else [arguments.node(self.rotor.model, "node", node)]
        return orbits(self.data, nodes, skip, path=path, ax=ax)

    def phase_plane(self, node=None, direction="v", skip=0.5, ax=None, path=None):
        """The phase plane (µm against mm/s) of the steady part at ``node``, with the once-per-revolution Poincaré
        samples of a constant-speed run (paper Fig. 4).

        Parameters
        ----------
        node : int, optional
            default one panel for each bearing node (each node without bearings).
        direction : str, optional
            "v" (default) or "w".
        skip : float, optional
            the fraction of the run discarded as start-up; default 0.5.
        ax : matplotlib.axes.Axes, optional
            draw the one node's phase plane into these axes; default a new figure.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_transient import phase_planes

        tr, model = self.data, self.rotor.model
        if node is None:
            nodes = sorted({b.node for b in model.bearings}) or list(range(model.n_nodes))
        else:
            nodes = [arguments.node(model, "node", node)]
        sections = [poincare(tr, n, skip) for n in nodes] if tr.p[1] == 0 and tr.p[0] > 0 else []
        return phase_planes(tr, nodes, direction, skip, sections, path=path, ax=ax)
