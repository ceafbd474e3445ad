"""What a transient says: amplitude spectra with the rotor's lines, Poincaré samples, phase planes.

Plotting never computes; these functions do, from a :class:`~rotorgen.runtime.transient.integrate.Transient`.
"""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.system.system import System


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum of a coordinate over the steady part of a transient.

    ``frequency_hz`` (n_f,); ``amplitude`` (n_f,) in the coordinate's unit (peak amplitude of a
    sinusoid, Hann window corrected); ``lines`` {name: Hz}: the 1× line, and for each ball bearing
    its cage and varying-compliance (N_b ω_cage) lines; ``t_start``, ``t_end`` the analysed window
    (s); ``resolution_hz`` the bin width; ``label`` what was analysed.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    lines: dict
    t_start: float
    t_end: float
    resolution_hz: float
    label: str


def rotor_lines(rotor, speed):
    """{name: frequency in Hz}: 1× and the lines of each force at ``speed``.

    The lines of each force are :meth:`Force.frequency_lines`: a ball bearing's cage and N_b ω_cage lines; each is
    tagged with the node where more than one force has lines.

    Parameters
    ----------
    rotor : Rotor
        the model.
    speed : float
        rotor speed Ω (rad/s).

    Returns
    -------
    dict of str to float
        the lines' frequencies (Hz).
    """
    lines = {"1×": speed / (2 * np.pi)}
    own = [(f.node, f.frequency_lines(speed)) for f in rotor.forces]
    own = [(node, found) for node, found in own if found]
    for node, found in own:
        tag = f" (node {node})" if len(own) > 1 else ""
        lines.update({f"{name}{tag}": hz for name, hz in found.items()})
    return lines


def spectrum(tr, node, dof="v", skip=0.5):
    """Amplitude spectrum of coordinate ``dof`` at ``node``, discarding the first ``skip`` fraction (the start-up).

    Parameters
    ----------
    tr : Transient
        the run.
    node : int
        the node.
    dof : str, optional
        the coordinate ("v", "w", "theta_y", "theta_z"); default "v".
    skip : float, optional
        fraction of the run discarded, 0 <= skip < 1; default 0.5.

    Returns
    -------
    Spectrum
        with the rotor lines at the last speed.

    Raises
    ------
    ValueError
        where ``skip`` is not in [0, 1).
    """
    if not 0 <= skip < 1:
        raise ValueError(f"skip = {skip}: allowed 0 <= skip < 1 (the fraction of the run to discard)")
    t = tr.t
    return _window_spectrum(tr, node, dof, t >= t[0] + skip * (t[-1] - t[0]), float(tr.speed[-1]))


def _window_spectrum(tr, node, dof, keep, speed):
    """The Hann-windowed amplitude spectrum of ``dof`` at ``node`` over the samples ``keep``, with the rotor
    lines at ``speed`` (rad/s)."""
    t, x = tr.t[keep], tr.dof(node, dof)[keep]
    if len(t) < 16:
        raise ValueError(f"spectrum: only {len(t)} samples in the analysed window; run longer or record more often")
    dt = t[1] - t[0]
    window = np.hanning(len(x))
    X = np.fft.rfft((x - x.mean()) * window)
    amplitude = 2 * np.abs(X) / window.sum()
    f = np.fft.rfftfreq(len(x), dt)
    label = f"{dof} at node {node}"
    return Spectrum(f, amplitude, rotor_lines(tr.system.rotor, speed), float(t[0]), float(t[-1]), float(f[1]), label)


def run_up_spectra(tr, node, dof="v", windows=None):
    """Short-time spectra of a run-up or coast-down for a waterfall.

    The run is cut into ``windows`` equal, non-overlapping time windows, each spectrum with the rotor lines at its
    window's mean speed.

    Parameters
    ----------
    tr : Transient
        the run.
    node : int
        the node.
    dof : str, optional
        the coordinate ("v", "w", "theta_y", "theta_z"); default "v".
    windows : int, optional
        number of windows; default one per 8 revolutions, 4 to 30.

    Returns
    -------
    (list of Spectrum, ndarray of shape (windows,))
        the spectra and the windows' mean speeds in rpm, as plots_spectra.waterfall takes.

    Raises
    ------
    ValueError
        where ``windows`` is below 1.
    """
    t = tr.t
    revolutions = (System.angle(t[-1], tr.p) - System.angle(t[0], tr.p)) / (2 * np.pi)
    n = int(np.clip(revolutions // 8, 4, 30)) if windows is None else int(windows)
    if n < 1:
        raise ValueError(f"windows = {windows}: allowed an integer >= 1")
    edges = np.linspace(t[0], t[-1], n + 1)
    spectra, speeds = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        keep = (t >= a) & (t < b) if b < t[-1] else (t >= a)
        speed = tr.p[0] + tr.p[1] * (a + b) / 2
        spectra.append(_window_spectrum(tr, node, dof, keep, speed))
        speeds.append(speed * 30 / np.pi)
    return spectra, np.array(speeds)


@dataclass(frozen=True)
class Poincare:
    """Samples once per revolution (at φ = 2πk): times (s) and v, w, v̇, ẇ of ``node``, each (n_rev,)."""

    node: int
    t: np.ndarray
    v: np.ndarray
    w: np.ndarray
    vd: np.ndarray
    wd: np.ndarray


def poincare(tr, node, skip=0.5):
    """Once-per-revolution samples at ``node`` (constant speed), linearly interpolated between steps.

    Parameters
    ----------
    tr : Transient
        the run, at a constant, positive speed.
    node : int
        the node.
    skip : float, optional
        fraction of the run discarded before the first sample; default 0.5.

    Returns
    -------
    Poincare
        the samples' times (s) and v, w, v̇, ẇ.

    Raises
    ------
    ValueError
        where the speed is not constant and positive.
    """
    speed = float(tr.p[0])
    if speed <= 0 or tr.p[1] != 0:
        raise ValueError("Poincaré samples need a constant, positive speed")
    period = 2 * np.pi / speed
    start = tr.t[0] + skip * (tr.t[-1] - tr.t[0])
    times = np.arange(np.ceil(start / period), np.floor(tr.t[-1] / period) + 1) * period
    sample = {name: np.interp(times, tr.t, tr.dof(node, name) if name in ("v", "w") else tr.qd[:, tr.system.rotor.dof(node, name[0])])
              for name in ("v", "w", "vd", "wd")}
    return Poincare(node, times, sample["v"], sample["w"], sample["vd"], sample["wd"])


@dataclass(frozen=True)
class RunUp:
    """Order tracking of a run-up or coast-down at one node, revolution by revolution.

    ``speed_rpm`` (n_rev,): the speed at each revolution's middle (φ = 2π(k + ½)); ``t`` (n_rev,) that time
    (s); ``amplitude_v``, ``amplitude_w`` (n_rev,): the 1× (once-per-revolution) amplitude of v and w over the
    revolution (m; the Fourier coefficient at the spin angle, A of A cos(φ + β)); ``phase_v``, ``phase_w``
    (n_rev,): β (rad); ``peak_to_peak_v``, ``peak_to_peak_w`` (n_rev,): max − min over the revolution (m).
    """

    node: int
    t: np.ndarray
    speed_rpm: np.ndarray
    amplitude_v: np.ndarray
    amplitude_w: np.ndarray
    phase_v: np.ndarray
    phase_w: np.ndarray
    peak_to_peak_v: np.ndarray
    peak_to_peak_w: np.ndarray


def run_up(tr, node):
    """The 1× amplitude, phase and peak-to-peak of v and w at ``node``, revolution by revolution, against the speed.

    The order tracking of a run-up or coast-down (also of a constant-speed run).  Over each complete
    revolution φ ∈ [2πk, 2π(k + 1)] of the spin angle φ(t) = Ω₀ t + ½ Ω̇ t² the 1× coefficient
    (1/π) ∫ x e^{−iφ} dφ = A e^{iβ} (for x = a₀ + A cos(φ + β) + other orders) is integrated by the
    trapezoidal rule in φ over every recorded sample (the revolution's ends interpolated), so that content far
    above 1× (contact impacts, ball passes) is not aliased onto it.  For an amplitude varying along the revolution
    the coefficient is that of its mean, within ½ |dA/dφ|.

    Parameters
    ----------
    tr : Transient
        the run.
    node : int
        the node.

    Returns
    -------
    RunUp
        per revolution: speed (rpm), time (s), amplitudes and peak-to-peak (m), phases (rad).

    Raises
    ------
    ValueError
        where the speed is not positive throughout, the run covers no whole revolution, or it has fewer than 8
        recorded samples a revolution.
    """
    t = tr.t
    speed = tr.p[0] + tr.p[1] * t
    if len(t) < 2 or np.any(speed <= 0):
        raise ValueError("run_up: the order tracking needs a positive speed throughout the run "
                         f"(it runs from {speed[0] * 30 / np.pi:.6g} to {speed[-1] * 30 / np.pi:.6g} rpm)")
    phi = System.angle(t, tr.p)
    first, last = int(np.ceil(phi[0] / (2 * np.pi) - 1e-12)), int(np.floor(phi[-1] / (2 * np.pi) + 1e-12))
    if last - first < 1:
        raise ValueError(f"run_up: the run covers {(phi[-1] - phi[0]) / (2 * np.pi):.3g} revolutions; at least one whole is needed")
    per_revolution = len(t) / ((phi[-1] - phi[0]) / (2 * np.pi))
    if per_revolution < 8:
        raise ValueError(f"run_up: {per_revolution:.3g} recorded samples a revolution; at least 8 are needed "
                         "(a smaller step or output_every)")
    k = np.arange(first, last)
    middle = np.interp(2 * np.pi * (k + 0.5), phi, t)
    bounds = 2 * np.pi * np.append(k, last)
    inner = np.searchsorted(phi, bounds, side="right")  # samples strictly after each revolution's start
    out = {}
    for name in ("v", "w"):
        x = tr.dof(node, name)
        x_ends = np.interp(bounds, phi, x)
        c, ptp = np.empty(len(k), complex), np.empty(len(k))
        for i in range(len(k)):
            a, b = inner[i], np.searchsorted(phi, bounds[i + 1], side="left")
            f = np.concatenate([bounds[i : i + 1], phi[a:b], bounds[i + 1 : i + 2]])
            y = np.concatenate([x_ends[i : i + 1], x[a:b], x_ends[i + 1 : i + 2]])
            g = y * np.exp(-1j * f)
            c[i] = np.sum((g[1:] + g[:-1]) * np.diff(f)) / (2 * np.pi)
            ptp[i] = np.ptp(y)
        out[f"amplitude_{name}"], out[f"phase_{name}"], out[f"peak_to_peak_{name}"] = np.abs(c), np.angle(c), ptp
    return RunUp(node, middle, (tr.p[0] + tr.p[1] * middle) * 30 / np.pi, **out)
