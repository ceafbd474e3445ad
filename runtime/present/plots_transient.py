"""Figures of a transient run: time histories, orbits, phase planes, spectra, Poincaré sections, waterfall, run-up.

The figures of the paper's nonlinear analysis (Bala Murugan, Behera & Parida): time histories of
the discs (Fig. 2), the frequency spectrum (Fig. 3) and the phase planes of the bearings (Fig. 4).
Plotting only reads results — a :class:`~rotorgen.runtime.transient.integrate.Transient`, or the
:class:`~rotorgen.runtime.transient.post.Spectrum` and
:class:`~rotorgen.runtime.transient.post.Poincare` that :mod:`~rotorgen.runtime.transient.post`
computes from one — and draws in the style of :mod:`~rotorgen.runtime.present.plots`, whose helpers it
uses: each function returns its Figure (Agg canvas, no ``pyplot``, no rcParams change) and, given
``path``, saves it as PNG, PDF or SVG.  Displacements are shown in µm, velocities in mm/s, speeds
in rpm, frequencies in Hz.

The paper's y is the model's v and its z is w.  Orbits are drawn with w across and v up, so that
forward whirl (the spin's sense w → v) turns counter-clockwise, as in :func:`plots.orbit_plot`.
"""

import textwrap

import numpy as np
from matplotlib.lines import Line2D

from rotorgen.runtime.forces.ball_bearing import BallBearing
from rotorgen.runtime.model.rotor import DOF_NAMES
from rotorgen.runtime.present.plots import LABEL_BOX, MICRO, NODE_COLORS, UNSTABLE_COLOR, WHIRL_STYLES, PlotError, check_nodes, dof_unit, micron_text, new_figure, node_name, orbit_sense, place_labels, plain, rpm_text, save_figure, style_axes, whirl_arrow
from rotorgen.runtime.transient.post import poincare, run_up

_MILLI = 1e3
# Rotor lines of a spectrum by kind (the name before a bearing's " (node n)" tag): colour and dashes.
_LINE_STYLES = {
    "1×": {"color": "0.15", "linestyle": (0, (6, 2))},
    "cage": {"color": NODE_COLORS[1], "linestyle": (0, (2, 1.5))},
    "N_b·cage": {"color": NODE_COLORS[2], "linestyle": (0, (6, 2, 1.5, 2))},
}
_OTHER_LINE = {"color": NODE_COLORS[3], "linestyle": ":"}
_DYNAMIC_RANGE = 1e-5  # a spectrum's log amplitude axis spans 5 decades below the largest peak: 100 dB
_WATERFALL_DECADES = 3  # a waterfall's rows, 3 (60 dB): more would bury the peaks in the floor


# -- what a run was: titles, defaults, the steady window -----------------------------------------------------------


def _scheme_text(tr):
    s = tr.scheme
    name = {"newmark": "Newmark (average acceleration)", "hht": f"HHT-α (α = {s.alpha:g})", "houbolt": "Houbolt",
            "sdirk": "SDIRK4 (5 stages, order 4)"}[s.name]
    return f"{name}, h = {tr.h:.3g} s"


def _speed_text(tr):
    if tr.p[1] == 0:
        return rpm_text(tr.p[0])
    return f"{rpm_text(tr.speed[0])} → {rpm_text(tr.speed[-1])}"


def _run_title(what, tr):
    return f"{what} — {plain(tr.system.rotor.name)} at {_speed_text(tr)}, {_scheme_text(tr)}"


def _default_nodes(rotor, *groups):
    """The nodes of the first of ``groups`` ("discs", "bearings", "seals", any union) that has any; else all nodes."""
    for group in groups:
        nodes = sorted({e.node for kind in group for e in getattr(rotor, kind)})
        if nodes:
            return nodes
    return list(range(rotor.n_nodes))


def _nodes(tr, nodes, *defaults):
    rotor = tr.system.rotor
    if nodes is None:
        return _default_nodes(rotor, *defaults)
    nodes = check_nodes(rotor, np.atleast_1d(nodes).tolist(), "nodes")
    if not nodes:
        raise PlotError("nodes: the list is empty; give at least one node")
    return nodes


def _steady(tr, skip):
    """Mask of the output times after the first ``skip`` fraction of the run (the start-up), as
    :func:`~rotorgen.runtime.transient.post.spectrum` takes it."""
    if not 0 <= skip < 1:
        raise PlotError(f"skip: {skip!r} is not a fraction of the run to discard; allowed: 0 <= skip < 1")
    return tr.t >= tr.t[0] + skip * (tr.t[-1] - tr.t[0])


def _window_text(t):
    return f"t = {t[0]:.3g} to {t[-1]:.3g} s"


_NOTE_FONTSIZE = 8.5


def _stop_note(fig, tr):
    """"Run stopped: <message>", wrapped to the figure's width, for a run that did not complete; else None.
    Wrapped here, not by matplotlib's wrap=True, so that the constrained layout measures its real height."""
    if tr.status == "completed":
        return None
    width = int(fig.get_figwidth() * 72 / (0.55 * _NOTE_FONTSIZE))  # characters a line, at about 0.55 em each
    return textwrap.fill(f"Run {tr.status}: {tr.message}", width)


def _mark_stop(fig, axes, tr):
    """A run that did not complete: its last kept time marked on the time axes, and why it stopped written
    in red under the panels."""
    note = _stop_note(fig, tr)
    if note is None:
        return
    span = tr.t[-1] - tr.t[0]
    for ax in axes:
        ax.axvline(tr.t[-1], color=UNSTABLE_COLOR, linewidth=1.2, linestyle=(0, (4, 2)),
                   label=f"run {tr.status} after t = {tr.t[-1]:.6g} s")
        ax.annotate(tr.status, (tr.t[-1], 0.97), xycoords=("data", "axes fraction"), xytext=(3, 0),
                    textcoords="offset points", rotation=90, ha="left", va="top", fontsize=7.5,
                    color=UNSTABLE_COLOR).set_in_layout(False)
        ax.set_xlim(tr.t[0], tr.t[-1] + 0.05 * span)  # room to see the mark at the end
    fig.supxlabel(note, color=UNSTABLE_COLOR, fontsize=_NOTE_FONTSIZE)


def _legend_below(fig, handles, labels, tr, ncols):
    """The figure's legend under its panels, headed in red by why the run stopped (one laid-out block:
    a separate text there would overlap the legend)."""
    legend = fig.legend(handles, labels, loc="outside lower center", ncols=ncols, fontsize=8, frameon=False,
                        title=_stop_note(fig, tr), title_fontsize=_NOTE_FONTSIZE)
    legend.get_title().set_color(UNSTABLE_COLOR)


def _panel_grid(n, ncols, panel_in):
    ncols = min(n, ncols)
    nrows = -(-n // ncols)
    fig = new_figure((panel_in[0] * ncols + 0.6, panel_in[1] * nrows + 1.2))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


# -- time histories (paper Fig. 2) ---------------------------------------------------------------------------------


def time_histories(tr, nodes=None, dofs=("w", "v"), path=None):
    """Time histories of ``tr``: one row per node, one column per coordinate (paper Fig. 2: z = w, y = v).

    ``nodes``: default the disc nodes (the bearings' if there are no discs).  ``dofs``: the
    coordinates, in µm (translations) or µrad (rotations), against time (s).  The title gives the
    rotor, speed and scheme; a run that stopped or was interrupted has its last kept time marked
    (red dashed) and its message written in red under the panels.  Returns the Figure.
    """
    rotor = tr.system.rotor
    nodes = _nodes(tr, nodes, ("discs",), ("bearings",))
    dofs = list(dofs)
    for d in dofs:
        if d not in DOF_NAMES:
            raise PlotError(f"dofs: {d!r} is not a coordinate; allowed: " + ", ".join(repr(x) for x in DOF_NAMES))
    if not dofs:
        raise PlotError("dofs: the list is empty; give at least one coordinate")
    fig = new_figure((4.2 * len(dofs) + 0.6, 2.1 * len(nodes) + 1.3))
    axes = fig.subplots(len(nodes), len(dofs), sharex=True, squeeze=False)
    for i, n in enumerate(nodes):
        for j, d in enumerate(dofs):
            ax = axes[i, j]
            unit, factor = dof_unit(d)
            ax.plot(tr.t, tr.dof(n, d) * factor, color=NODE_COLORS[i % len(NODE_COLORS)], linewidth=0.7,
                    label=f"{node_name(rotor, n)}, {d}")
            ax.set_title(f"{node_name(rotor, n)}: {d}", fontsize=9.5)
            ax.set_ylabel(f"{d} ({unit})")
            style_axes(ax)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].set_xlim(tr.t[0], tr.t[-1])
    _mark_stop(fig, axes.ravel(), tr)
    fig.suptitle(_run_title("Time histories", tr))
    save_figure(fig, path)
    return fig


def run_up_plot(tr, nodes=None, path=None):
    """Order tracking of a run-up or coast-down: the 1× amplitude (top) and the peak-to-peak (bottom) of v (solid)
    and w (dashed) at each node, revolution by revolution, against the speed (rpm), from
    :func:`~rotorgen.runtime.transient.post.run_up`.  ``nodes``: default the discs' and bearings'.
    Returns the Figure."""
    rotor = tr.system.rotor
    nodes = _nodes(tr, nodes, ("discs", "bearings"))
    tracks = [run_up(tr, n) for n in nodes]
    fig = new_figure((8.0, 7.0))
    top, bottom = fig.subplots(2, 1, sharex=True)
    marker = "o" if max(len(r.t) for r in tracks) <= 60 else None  # few revolutions: each one marked
    for i, r in enumerate(tracks):
        color = NODE_COLORS[i % len(NODE_COLORS)]
        for ax, (v, w) in ((top, (r.amplitude_v, r.amplitude_w)), (bottom, (r.peak_to_peak_v, r.peak_to_peak_w))):
            ax.plot(r.speed_rpm, v * MICRO, color=color, linewidth=1.0, marker=marker, markersize=3,
                    label=f"{node_name(rotor, r.node)}: v")
            ax.plot(r.speed_rpm, w * MICRO, color=color, linewidth=1.0, linestyle=(0, (5, 2)), marker=marker, markersize=3,
                    markerfacecolor="white", label=f"{node_name(rotor, r.node)}: w")
    top.set_ylabel("1× amplitude (µm)")
    bottom.set_ylabel("peak-to-peak (µm)")
    bottom.set_xlabel("speed (rpm)")
    for ax in (top, bottom):
        ax.set_yscale("log")  # bearings and overhung discs differ by decades
        style_axes(ax)
    handles, labels = top.get_legend_handles_labels()
    _legend_below(fig, handles, labels, tr, ncols=2)
    title = _run_title("Run-up order tracking", tr)
    fig.suptitle("\n".join(textwrap.wrap(title, 90)) + "\n1× amplitude and peak-to-peak, revolution by revolution",
                 fontsize=11)
    save_figure(fig, path)
    return fig


# -- orbits --------------------------------------------------------------------------------------------------------


def _signed_area(w, v):
    """Area swept about the centroid, > 0 when the orbit turns counter-clockwise (forward, w → v) on the whole."""
    w, v = w - w.mean(), v - v.mean()
    return 0.5 * np.sum(w[:-1] * v[1:] - w[1:] * v[:-1])


def _arrow_at(w, v, sense, chord):
    """An index k of the orbit, at its largest radius away from its start (where the start marker is),
    where the chord from k to k + ``chord`` samples turns in the orbit's overall ``sense`` (a chord,
    not one step: contact ripple must not turn the arrow)."""
    wc, vc = w - w.mean(), v - v.mean()
    a, b = slice(0, len(w) - chord), slice(chord, None)
    turning = wc[a] * vc[b] - vc[a] * wc[b]  # > 0: counter-clockwise there
    radius = np.hypot(wc, vc)[a]
    ok = (turning > 0) if sense == "forward" else (turning < 0)
    ok &= np.hypot(wc[a] - wc[0], vc[a] - vc[0]) > 0.5 * radius.max()
    ok[:chord] = False  # room for the arrow's window before k
    return int(np.argmax(np.where(ok, radius, -1.0))) if ok.any() else None


def _orbit_arrow(ax, w, v, sense, per_revolution):
    """The whirl arrow on the orbit (w, v), after layout, sized to the orbit on screen; its chord must be
    longer than its head, or the head turns over: an orbit too small for that gets none."""
    quarter = max(2, int(per_revolution / 4))
    k = _arrow_at(w[:-quarter], v[:-quarter], sense, max(1, quarter // 9))
    if k is None:
        return
    pt = ax.figure.dpi / 72  # pixels per point
    screen = ax.transData.transform(np.column_stack([w, v]))
    size = float(np.clip(np.hypot(*(screen - screen.mean(axis=0)).T).max() / (3 * pt), 7, 14))  # points
    ahead = screen[k:k + quarter]
    far = np.nonzero(np.hypot(*(ahead - ahead[0]).T) >= 0.8 * size * pt)[0]
    if len(far):
        # whirl_arrow points from sample len//4 to len//4 + 3 of what it is given: every step-th
        # sample from k − step puts it on the chord from k to k + 3 step.
        step = -(-int(far[0]) // 3)
        window = slice(max(k - step, 0), k + 6 * step, step)
        whirl_arrow(ax, w[window], v[window], "black", size=size)


# Clearance circles: a ball bearing's radial clearance r₀ dashed grey, a seal's clearance c_g dotted brown.
_CLEARANCE_STYLES = {"bearing": {"color": "0.35", "linestyle": (0, (5, 3))}, "seal": {"color": "#8c6d1f", "linestyle": (0, (1.5, 2))}}


def _clearances(rotor, node):
    """[(kind, radius in m, label)] of the clearance circles at ``node``: ball bearings' r₀ and seals' c_g."""
    circles = [("bearing", b.clearance, f"bearing clearance r₀ = {micron_text(b.clearance)}") for b in rotor.bearings
               if b.node == node and isinstance(b, BallBearing)]
    circles += [("seal", s.clearance, f"seal clearance c_g = {micron_text(s.clearance)}") for s in rotor.seals if s.node == node]
    return circles


def orbits(tr, nodes=None, skip=0.5, path=None):
    """Orbits (w across, v up, µm, equal axes) of the steady part of ``tr``, one panel per node.

    ``nodes``: default the bearing and disc nodes.  ``skip``: the fraction of the run discarded as
    start-up.  Each orbit is coloured by its overall sense (:data:`plots.WHIRL_STYLES`: forward,
    counter-clockwise, blue; backward orange), from the sign of the area it sweeps about its centre;
    an arrow shows that sense and a dot the first steady point.  Around ball-bearing nodes the
    radial clearance r₀ is drawn dashed, around seal nodes the seal clearance c_g: displacements
    beyond r₀ are Hertzian contact deflections.  Returns the Figure.
    """
    rotor = tr.system.rotor
    nodes = _nodes(tr, nodes, ("bearings", "discs"))
    keep = _steady(tr, skip)
    fig, axes = _panel_grid(len(nodes), 2 if len(nodes) <= 4 else 3, (3.9, 3.6))
    per_revolution = 2 * np.pi / (max(float(np.mean(tr.speed)), 1e-12) * (tr.t[1] - tr.t[0]))  # samples
    kinds, circles, arrows = set(), {}, []
    for ax, n in zip(axes, nodes):
        w, v = tr.dof(n, "w")[keep] * MICRO, tr.dof(n, "v")[keep] * MICRO
        sense = orbit_sense(_signed_area(w, v))
        kinds.add(sense)
        color = WHIRL_STYLES[sense]["color"]
        ax.plot(w, v, color=color, linewidth=0.8, label=f"{node_name(rotor, n)}: {sense}")
        ax.plot(w[0], v[0], "o", color=color, markersize=5, markeredgecolor="white", zorder=5)
        arrows.append((ax, w, v, sense))
        theta = np.linspace(0.0, 2 * np.pi, 361)
        for kind, radius, label in _clearances(rotor, n):
            style = _CLEARANCE_STYLES[kind]
            ax.plot(radius * MICRO * np.cos(theta), radius * MICRO * np.sin(theta), linewidth=1.1, label=label, **style)
            circles.setdefault(label.split(" = ")[0], style)
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.axvline(0.0, color="0.6", linewidth=0.6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{node_name(rotor, n)}\n{sense} whirl, largest |r| = {micron_text(np.hypot(w, v).max() / MICRO)}",
                     fontsize=9)
        ax.set_xlabel("w (µm)")
        ax.set_ylabel("v (µm)")
        style_axes(ax)
    handles = [Line2D([], [], color=WHIRL_STYLES[k]["color"], linewidth=1.2, label=f"orbit, {k} whirl")
               for k in WHIRL_STYLES if k in kinds]
    handles.append(Line2D([], [], linestyle="none", marker="o", color="0.3", markersize=5, label="first steady point"))
    handles += [Line2D([], [], linewidth=1.1, label=name, **style) for name, style in circles.items()]
    _legend_below(fig, handles, [h.get_label() for h in handles], tr, ncols=min(len(handles), 4))
    fig.suptitle(_run_title("Orbits", tr) + f"\nsteady part {_window_text(tr.t[keep])}; spin w → v counter-clockwise",
                 fontsize=11)
    fig.draw_without_rendering()  # lay out, so that the arrows can be sized on screen
    for ax, w, v, sense in arrows:
        _orbit_arrow(ax, w, v, sense, per_revolution)
    save_figure(fig, path)
    return fig


# -- phase planes (paper Fig. 4) -------------------------------------------------------------------------------------


def phase_planes(tr, nodes=None, dof="v", skip=0.5, path=None):
    """Phase planes of ``tr``: displacement ``dof`` (µm) against its velocity (mm/s), one panel per node.

    ``nodes``: default the bearing nodes (paper Fig. 4).  ``dof``: "v" or "w".  ``skip``: the
    fraction of the run discarded as start-up.  At constant speed the Poincaré samples (once per
    revolution, :func:`~rotorgen.runtime.transient.post.poincare`) are overlaid as dots: one dot
    for a periodic 1× response, a few for a subharmonic, a closed curve for a quasi-periodic one.
    Returns the Figure.
    """
    rotor = tr.system.rotor
    if dof not in ("v", "w"):
        raise PlotError(f"dof: {dof!r}; allowed: 'v', 'w' (the phase plane of a translation)")
    nodes = _nodes(tr, nodes, ("bearings",))
    keep = _steady(tr, skip)
    at_constant_speed = tr.p[1] == 0 and tr.p[0] > 0
    fig, axes = _panel_grid(len(nodes), 3, (4.2, 3.6))
    for i, (ax, n) in enumerate(zip(axes, nodes)):
        x, xd = tr.dof(n, dof)[keep] * MICRO, tr.qd[keep, rotor.dof(n, dof)] * MICRO / _MILLI
        finite = np.isfinite(xd)  # Houbolt's first velocities are not defined
        ax.plot(x[finite], xd[finite], color=NODE_COLORS[i % len(NODE_COLORS)], linewidth=0.5, label="trajectory")
        if at_constant_speed:
            p = poincare(tr, n, skip)
            x_p, xd_p = (p.v, p.vd) if dof == "v" else (p.w, p.wd)
            ax.plot(x_p * MICRO, xd_p * MICRO / _MILLI, "o", color=UNSTABLE_COLOR, markersize=4.5,
                    markeredgecolor="white", markeredgewidth=0.6, zorder=5, label=f"Poincaré samples, once per revolution ({len(p.t)})")
        ax.set_title(node_name(rotor, n), fontsize=9.5)
        ax.set_xlabel(f"{dof} (µm)")
        ax.set_ylabel(f"d{dof}/dt (mm/s)")
        style_axes(ax)
    handles, labels = axes[0].get_legend_handles_labels()
    _legend_below(fig, handles, labels, tr, ncols=len(handles))
    fig.suptitle(_run_title(f"Phase planes of {dof}", tr) + f"\nsteady part {_window_text(tr.t[keep])}", fontsize=11)
    save_figure(fig, path)
    return fig


# -- spectra (paper Fig. 3) ------------------------------------------------------------------------------------------


def _line_style(name):
    return _LINE_STYLES.get(name.split(" (")[0], _OTHER_LINE)


def _line_groups(lines, tolerance_hz):
    """[(frequency Hz, [names])]: the rotor lines, those closer than ``tolerance_hz`` merged (both bearings' cage lines)."""
    groups = []
    for name, f in sorted(lines.items(), key=lambda item: item[1]):
        if groups and f - groups[-1][0] < tolerance_hz:
            groups[-1][1].append(name)
        else:
            groups.append((f, [name]))
    return groups


def _group_text(names):
    """One label for coinciding lines: "cage (node 1, node 3)" for one kind at several bearings."""
    kinds = {name.split(" (")[0] for name in names}
    if len(names) > 1 and len(kinds) == 1:
        (kind,) = kinds
        return f"{kind} ({', '.join(name[len(kind):].strip(' ()') for name in names)})"
    return ", ".join(names)


def _amplitude_unit(s):
    # A Spectrum's label starts with the coordinate it analysed ("v at node 2"), which fixes its unit.
    d = s.label.split(" ")[0]
    return dof_unit(d if d in DOF_NAMES else "v")


def _default_max_hz(s):
    """3 × the highest rotor line, or up to where the amplitude last reaches 1 % of its peak if that is higher."""
    peak = s.amplitude[1:].max()
    significant = s.frequency_hz[1:][s.amplitude[1:] >= 1e-2 * peak]
    top = max(3 * max(s.lines.values(), default=0.0), 1.05 * significant.max() if len(significant) else 0.0)
    return min(top, s.frequency_hz[-1]) or s.frequency_hz[-1]


def _check_max_hz(max_hz):
    if max_hz is not None and not max_hz > 0:
        raise PlotError(f"max_hz: {max_hz!r}; allowed: a positive frequency (Hz) or None")


def spectrum_plot(spectrum, path=None, max_hz=None, *, rotor_name=None):
    """Amplitude spectrum (paper Fig. 3): peak amplitude (µm, log scale) against frequency (Hz).

    Each of ``spectrum.lines`` (1×, each ball bearing's cage and N_b·cage lines) is a vertical line
    labelled with its name and frequency; lines that coincide within the resolution share one
    label.  The subtitle gives the analysed window and the resolution Δf.  ``max_hz``: the
    frequency axis' end (default: 3 × the highest line, or further to include every component
    above 1 % of the peak).  The amplitude axis spans five decades below the peak.
    ``rotor_name``: named in the title.  Returns the Figure.
    """
    _check_max_hz(max_hz)
    s = spectrum
    unit, factor = _amplitude_unit(s)
    f_max = max_hz or _default_max_hz(s)
    fig = new_figure()
    ax = fig.add_subplot()
    shown = (s.frequency_hz > 0) & (s.frequency_hz <= f_max)  # the mean is removed: no 0 Hz bin
    amplitude = s.amplitude * factor
    ax.semilogy(s.frequency_hz[shown], amplitude[shown], color=WHIRL_STYLES["forward"]["color"], linewidth=1.0,
                label=f"{s.label} ({unit})", zorder=4)
    peak = amplitude[shown].max()
    # Five decades below the peak at most, and a decade and a half above it for the lines' labels.
    ax.set_ylim(max(peak * _DYNAMIC_RANGE, 0.3 * amplitude[shown].min()), peak * 30)
    ax.set_xlim(0, f_max)
    labels = []
    for f, names in _line_groups(s.lines, s.resolution_hz):
        if f > f_max:
            continue
        style = _line_style(names[0])
        for name in names:
            ax.axvline(f, linewidth=1.0, zorder=3, label=name, **style)
        labels.append(((f, peak * 6), f"{_group_text(names)}: {f:.3g} Hz", style["color"]))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"amplitude ({unit})")
    title = f"Amplitude spectrum of {s.label}" + (f" — {plain(rotor_name)}" if rotor_name else "")
    ax.set_title(f"{title}\nwindow t = {s.t_start:.3g} to {s.t_end:.3g} s (Hann), resolution Δf = {s.resolution_hz:.3g} Hz",
                 fontsize=10.5)
    style_axes(ax, log=True)
    place_labels(ax, labels, fontsize=7.5)
    save_figure(fig, path)
    return fig


# -- Poincaré section ------------------------------------------------------------------------------------------------


def poincare_plot(p, path=None, *, rotor_name=None):
    """Poincaré section of ``p`` (:class:`~rotorgen.runtime.transient.post.Poincare`): v against w (µm), equal axes.

    One dot per revolution, coloured by its time (s): a periodic 1× response is one point, a
    subharmonic of order 1/k is k points, a quasi-periodic response fills a closed curve and a
    chaotic one a scattered set.  ``rotor_name``: named in the title.  Returns the Figure.
    """
    if len(p.t) == 0:
        raise PlotError(f"p: the Poincaré section of node {p.node} has no samples; run longer or skip less")
    fig = new_figure((6.4, 5.6))
    ax = fig.add_subplot()
    dots = ax.scatter(p.w * MICRO, p.v * MICRO, c=p.t, cmap="viridis", s=22, edgecolors="0.2", linewidths=0.4,
                      zorder=4, label=f"node {p.node}, once per revolution")
    fig.colorbar(dots, ax=ax, label="time (s)", shrink=0.85)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("w (µm)")
    ax.set_ylabel("v (µm)")
    title = f"Poincaré section of node {p.node}" + (f" — {plain(rotor_name)}" if rotor_name else "")
    speed = f" at {rpm_text(2 * np.pi / (p.t[1] - p.t[0]))}" if len(p.t) > 1 else ""  # one sample a revolution
    ax.set_title(f"{title}\n{len(p.t)} revolutions{speed}, {_window_text(p.t)}", fontsize=10.5)
    style_axes(ax)
    save_figure(fig, path)
    return fig


# -- waterfall -----------------------------------------------------------------------------------------------------


def waterfall(spectra, speeds_rpm, path=None, max_hz=None, *, rotor_name=None):
    """Waterfall (cascade) of amplitude spectra: frequency (Hz) across, speed (rpm) up, amplitude as height.

    ``spectra``: a list of Spectrum, one per speed of ``speeds_rpm``.  Each spectrum is drawn on the
    baseline of its speed, nearer (lower) speeds in front hiding those behind; its height is the
    amplitude on a log scale over three decades below the largest peak of all, one decade per tick
    of the ruler at the right.  The rotor lines of every spectrum (1×, cage, N_b·cage) are joined
    across speeds: the order lines.  ``max_hz``: the frequency axis' end (default: 15 % beyond the
    highest component shown, or the highest rotor line).  ``rotor_name``: named in the title.
    Returns the Figure.
    """
    _check_max_hz(max_hz)
    speeds = np.asarray(speeds_rpm, float).ravel()
    if len(spectra) == 0 or len(spectra) != len(speeds):
        raise PlotError(f"spectra, speeds_rpm: {len(spectra)} spectra and {len(speeds)} speeds; give one speed per spectrum")
    order = np.argsort(speeds)
    spectra, speeds = [spectra[i] for i in order], speeds[order]
    unit, factor = _amplitude_unit(spectra[0])
    decades = _WATERFALL_DECADES
    in_range = [(s.frequency_hz > 0) & (s.frequency_hz <= (max_hz or np.inf)) for s in spectra]
    peak = max(float(s.amplitude[k].max()) for s, k in zip(spectra, in_range)) * factor
    if max_hz is None:
        visible = [s.frequency_hz[k][s.amplitude[k] * factor >= peak * 10.0**-decades] for s, k in zip(spectra, in_range)]
        top = max([f.max() for f in visible if len(f)] + [max(s.lines.values(), default=0.0) for s in spectra])
        f_max = min(1.15 * top, max(s.frequency_hz[-1] for s in spectra))
    else:
        f_max = max_hz
    # A row's full height (the largest peak) is 1.6 speed steps: peaks rise into the rows behind and hide there.
    step = np.diff(speeds).min() if len(speeds) > 1 else max(speeds[0], 1.0) * 0.2
    height = 1.6 * step

    fig = new_figure((8.0, 6.5))
    ax = fig.add_subplot()
    for k, (s, base) in enumerate(zip(spectra, speeds)):
        shown = (s.frequency_hz > 0) & (s.frequency_hz <= f_max)
        f = s.frequency_hz[shown]
        level = np.clip(np.log10(np.maximum(s.amplitude[shown] * factor, 1e-300) / peak) / decades + 1, 0, 1)
        z = 10 + 2 * (len(spectra) - k)  # the lowest speed in front
        ax.fill_between(f, base, base + height * level, color="white", zorder=z, linewidth=0)
        ax.plot(f, base + height * level, color=WHIRL_STYLES["forward"]["color"], linewidth=0.8, zorder=z + 1,
                label=f"{base:,.0f} rpm")
    names = {name: None for s in spectra for name in s.lines}
    drawn = set()
    for name in names:
        points = [(s.lines[name], base) for s, base in zip(spectra, speeds) if name in s.lines]
        f, y = np.array(points).T
        kind = name.split(" (")[0]
        style = _line_style(name)
        ax.plot(f, y, linewidth=0.9, alpha=0.85, zorder=60, marker="o", markersize=2.5, label=name, **style)
        if (kind, round(f[-1], 6)) in drawn:
            continue
        drawn.add((kind, round(f[-1], 6)))
        if f[-1] <= f_max:
            ax.annotate(kind, (f[-1], y[-1]), xytext=(0, 4), textcoords="offset points", ha="center", va="bottom",
                        fontsize=8, color=style["color"], fontweight="bold", bbox=LABEL_BOX, zorder=61)
    # The amplitude ruler, beside the front row: one tick a decade.
    ruler_f = 1.01 * f_max
    ticks = speeds[0] + height * np.arange(decades + 1) / decades
    ax.plot([ruler_f, ruler_f], [ticks[0], ticks[-1]], color="0.2", linewidth=1.0, clip_on=False)
    for j, y in enumerate(ticks):
        ax.plot([ruler_f, 1.02 * f_max], [y, y], color="0.2", linewidth=1.0, clip_on=False)
        value = peak * 10.0 ** (j - decades)
        ax.annotate(f"{value:,.0f}" if value >= 100 else f"{value:.2g}", (1.02 * f_max, y), xytext=(2, 0), textcoords="offset points",
                    ha="left", va="center", fontsize=7, annotation_clip=False)
    ax.annotate(f"amplitude\n({unit}, log)", (ruler_f, ticks[-1]), xytext=(0, 6), textcoords="offset points",
                ha="left", va="bottom", fontsize=7.5, annotation_clip=False)
    ax.set_xlim(0, f_max)
    ax.set_ylim(speeds[0] - 0.3 * step, speeds[-1] + 1.2 * height)
    ax.set_yticks(speeds)
    ax.yaxis.set_major_formatter("{x:,.0f}")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("speed (rpm)")
    title = f"Waterfall of the spectra of {spectra[0].label}" + (f" — {plain(rotor_name)}" if rotor_name else "")
    ax.set_title(f"{title}\nresolution Δf = {spectra[-1].resolution_hz:.3g} Hz; order lines joined across speeds",
                 fontsize=10.5)
    ax.grid(True, axis="x", color="0.88", linewidth=0.7)
    ax.set_axisbelow(True)
    save_figure(fig, path)
    return fig
