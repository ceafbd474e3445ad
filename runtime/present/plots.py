"""Figures of the analyses' results: Campbell diagram, mode shapes, Bode plot, orbits.

Plotting only reads results (:class:`~rotorgen.runtime.linear.campbell.Campbell`,
:class:`~rotorgen.runtime.linear.modal.Modes`, :class:`~rotorgen.runtime.linear.unbalance.UnbalanceResponse`);
it never runs an analysis.  Each function returns its :class:`matplotlib.figure.Figure` and, given
``path``, saves it (PNG, PDF or SVG, by the extension).  Figures are built on the non-interactive
Agg canvas, not through ``pyplot``: nothing is shown, no global figure list grows and no rcParams
change.  Speeds are shown in rpm and frequencies in Hz; the results stay in SI (rad/s).

Orbits are drawn with w along the horizontal axis and v along the vertical: the spin's sense w → v
(the model's convention, :mod:`rotorgen.runtime.model.rotor`) is then counter-clockwise, and a forward
orbit turns counter-clockwise.
"""

from pathlib import Path

import numpy as np
from matplotlib import transforms
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator, StrMethodFormatter
from matplotlib.transforms import Bbox

from rotorgen.runtime.errors import PlotError
from rotorgen.runtime.model.rotor import DOF_NAMES
from rotorgen.runtime.files import atomic_path
from rotorgen.runtime.units import RPM_PER_RAD_S

#: Line style of a mode by its whirl: forward solid, backward dashed, mixed dotted.
WHIRL_STYLES = {
    "forward": {"color": "#1f5fa8", "linestyle": "-"},
    "backward": {"color": "#d9711c", "linestyle": "--"},
    "mixed": {"color": "#6c4f9e", "linestyle": ":"},
}
UNSTABLE_COLOR = "#c62828"
# Curves of different nodes, in colours that the whirl styles do not use.
NODE_COLORS = ("#222222", "#2a9d8f", "#b5367e", "#8c6d1f", "#5b8c2a", "#4a6fd1", "#9c4f2f")
# Excitation lines order × Ω, one dash pattern per order.
_EXCITATION_DASHES = ((0, (7, 2, 1.5, 2)), (0, (7, 2, 1.5, 2, 1.5, 2)), (0, (12, 3)), (0, (3, 1.5)))
#: Text box of the figures' labels: white, borderless, slightly transparent (``bbox=`` of ``ax.annotate``).
LABEL_BOX = {"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.85}
FIGURE_SIZE = (8.0, 5.0)  # inches
DPI = 120
SAVE_FORMATS = ("png", "pdf", "svg")
#: Factor from metres to micrometres, the unit the figures show displacements in.
MICRO = 1e6


def rpm(speed):
    """Speed in rpm of ``speed`` in rad/s."""
    return np.asarray(speed) * RPM_PER_RAD_S


def rpm_text(speed):
    """``speed`` (rad/s) as people read it, e.g. "9,711 rpm" (the text the critical speeds are annotated with)."""
    return f"{float(speed) * RPM_PER_RAD_S:,.0f} rpm"


# -- figures, axes, saving ---------------------------------------------------------------------------------------


def new_figure(figsize=FIGURE_SIZE):
    """A new Figure of ``figsize`` (inches) at :data:`DPI`, with constrained layout, on the Agg canvas (no pyplot)."""
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def style_axes(ax, log=False, rpm_axis=False):
    """Style ``ax`` as every figure here: major grid behind the data, minor grid too if ``log``, and whole numbers
    with thousands separators on the x tick labels if ``rpm_axis``."""
    if rpm_axis:
        ax.xaxis.set_major_formatter(StrMethodFormatter("{x:,.0f}"))
    ax.grid(True, which="major", color="0.85", linewidth=0.8)
    if log:
        ax.grid(True, which="minor", color="0.93", linewidth=0.5)
    ax.set_axisbelow(True)


def save_figure(fig, path):
    """Save ``fig`` to ``path`` in the format of its extension (one of :data:`SAVE_FORMATS`), complete or not at
    all (:func:`rotorgen.runtime.files.atomic_path`); nothing if ``path`` is None.  Raises
    :class:`PlotError` for another extension."""
    if path is None:
        return
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in SAVE_FORMATS:
        raise PlotError(f"path: {str(path)!r} has the extension {path.suffix!r}; allowed: " + ", ".join("." + f for f in SAVE_FORMATS))
    with atomic_path(path) as partial:
        fig.savefig(partial, format=fmt, dpi=DPI)


def plain(text):
    """``text`` (a name the user wrote) shown as written: matplotlib reads text between two ``$`` as mathematics,
    and a name such as ``a$\\frac$b`` would break the figure."""
    return str(text).replace("$", r"\$")


def _rotor_name(result):
    return plain(result.assembly.rotor.name)


def node_name(rotor, node):
    """``node`` as the figures name it: "node 3", or "node 3 (disc)" when ``rotor`` labels it."""
    label = rotor.node_labels.get(node)
    return f"node {node} ({plain(label)})" if label else f"node {node}"


def check_nodes(rotor, nodes, argument):
    """``nodes`` as a list of ints after checking each is a node of ``rotor``; else :class:`PlotError` naming
    ``argument``."""
    for n in nodes:
        if not (isinstance(n, (int, np.integer)) and 0 <= n < rotor.n_nodes):
            raise PlotError(f"{argument}: {n!r} is not a node of rotor {rotor.name!r}; allowed: 0 to {rotor.n_nodes - 1}")
    return [int(n) for n in nodes]


# -- whirl styling and orbits ------------------------------------------------------------------------------------


def _whirl_kind(label):
    # A speed where the tracking could not name the whirl is drawn as mixed.
    return label if label in WHIRL_STYLES else "mixed"


def _whirl_style(label):
    return WHIRL_STYLES[_whirl_kind(label)]


def _whirl_legend(kinds, linewidth=1.6):
    return [Line2D([], [], linewidth=linewidth, label=f"{k} whirl", **WHIRL_STYLES[k]) for k in WHIRL_STYLES if k in kinds]


def _orbit_curve(V, W, n_points=181):
    """The orbit (w(θ), v(θ)) = (Re W e^{iθ}, Re V e^{iθ}) over one period, θ = ω t from 0 to 2π."""
    theta = np.linspace(0.0, 2 * np.pi, n_points)
    turn = np.exp(1j * theta)
    return (W * turn).real, (V * turn).real


def whirl_arrow(ax, w, v, color, transform=None, size=11):
    """An arrowhead on the orbit (w, v) in its sense of motion, a quarter period after θ = 0."""
    k = len(w) // 4
    ax.annotate(
        "", xy=(w[k + 3], v[k + 3]), xytext=(w[k], v[k]), xycoords=transform or "data", textcoords=transform or "data",
        arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2, "mutation_scale": size, "shrinkA": 0, "shrinkB": 0},
        annotation_clip=False,
    ).set_in_layout(False)


def orbit_sense(minor):
    """The whirl of an orbit from the sign of its signed minor semi-axis (or area): "forward" (> 0), "backward"
    (< 0) or "mixed" (0)."""
    return "forward" if minor > 0 else "backward" if minor < 0 else "mixed"


# -- Campbell diagram --------------------------------------------------------------------------------------------


def _runs(labels):
    """(start, stop) index ranges over which ``labels`` is constant, each extended by one point to join the next."""
    edges = [0] + [k for k in range(1, len(labels)) if labels[k] != labels[k - 1]] + [len(labels)]
    return [(a, min(b + 1, len(labels))) for a, b in zip(edges[:-1], edges[1:])]


def _plot_branches(ax, x_rpm, values, whirl):
    for j in range(values.shape[1]):
        labels = [_whirl_kind(w) for w in whirl[:, j]]
        for a, b in _runs(labels):
            ax.plot(x_rpm[a:b], values[a:b, j], linewidth=1.6, label=f"branch {j + 1}, {labels[a]}", **_whirl_style(labels[a]))


def _unstable_intervals(c):
    """Speed intervals (rad/s) where some branch has a negative damping ratio, from the thresholds, merged."""
    lo, hi = c.speeds[0], c.speeds[-1]
    intervals = []
    for j in range(c.damping_ratio.shape[1]):
        events = sorted((t for t in c.thresholds if t.branch == j), key=lambda t: t.speed)
        start = lo if events and not events[0].unstable_above else None
        for t in events:
            if t.unstable_above:
                start = t.speed
            elif start is not None:
                intervals.append((start, t.speed))
                start = None
        if start is not None:
            intervals.append((start, hi))
    merged = []
    for a, b in sorted(intervals):
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(b, merged[-1][1]))
        else:
            merged.append((a, b))
    return merged


def _label_offsets(first_up_left):
    """Candidate offsets (points) of a label from its point, nearest first; the preferred side first."""
    sides = [(-1, 1), (1, -1), (1, 1), (-1, -1), (0, 1), (0, -1), (-1, 0), (1, 0)]
    if not first_up_left:
        sides[0], sides[1] = sides[1], sides[0]
    return [(sx * d, sy * d) for d in (9, 16, 26, 38) for sx, sy in sides]


def place_labels(ax, items, markers=(), fontsize=8):
    """Annotate each (xy, text, color) of ``items`` near its point, inside the axes and clear of the other
    points and ``markers`` (data xy), of the texts already in the axes and of the legend; labels
    alternate above-left and below-right of their points first (either side of a rising excitation line)."""
    fig = ax.figure
    fig.draw_without_rendering()  # lay the figure out; the extents below use its own renderer, on any canvas
    frame = ax.get_window_extent()
    radius = 5 * fig.dpi / 72
    points = [ax.transData.transform(xy) for xy in [xy for xy, _, _ in items] + list(markers)]
    taken = [Bbox.from_extents(px - radius, py - radius, px + radius, py + radius) for px, py in points]
    taken += [t.get_window_extent() for t in ax.texts if t.get_visible() and t.get_text()]
    if ax.get_legend() is not None:
        taken.append(ax.get_legend().get_window_extent())

    def clash(box, dx, dy):
        # Area outside the axes (a cut label is worse than a covered one), area over the others, and
        # distance: a far label with a long leader is hard to pair with its point.
        outside = box.width * box.height - _overlap(box, frame)
        return 4 * outside + sum(_overlap(box, t) for t in taken) + 10 * np.hypot(dx, dy) * fig.dpi / 72

    for i, (xy, text, color) in enumerate(items):
        # Measure the label once, centred on its point; each candidate offset then moves that box.
        trial = _annotate(ax, text, xy, 0, 0, color, fontsize)
        box = trial.get_window_extent()
        trial.remove()
        best = None
        for dx, dy in _label_offsets(i % 2 == 0):
            shift = (dx * fig.dpi / 72 + np.sign(dx) * box.width / 2, dy * fig.dpi / 72 + np.sign(dy) * box.height / 2)
            score = clash(box.translated(*shift), dx, dy)
            if best is None or score < best[0]:
                best = (score, dx, dy)
        label = _annotate(ax, text, xy, best[1], best[2], color, fontsize, leader=True)
        taken.append(label.get_window_extent())


def _overlap(a, b):
    """Area (px²) common to two Bboxes."""
    return max(0.0, min(a.x1, b.x1) - max(a.x0, b.x0)) * max(0.0, min(a.y1, b.y1) - max(a.y0, b.y0))


def _annotate(ax, text, xy, dx, dy, color, fontsize, leader=False):
    ha = "right" if dx < 0 else "left" if dx > 0 else "center"
    va = "bottom" if dy > 0 else "top" if dy < 0 else "center"
    arrow = {"arrowstyle": "-", "color": color, "lw": 0.6, "shrinkA": 0, "shrinkB": 4} if leader else None
    label = ax.annotate(text, xy, xytext=(dx, dy), textcoords="offset points", ha=ha, va=va, fontsize=fontsize,
                        color=color, bbox=LABEL_BOX, arrowprops=arrow, zorder=6)
    label.set_in_layout(False)
    return label


def _label_excitation(ax, x, excitation, f_max, text):
    """Name the excitation line where it leaves the plotted area: at the top or at the right edge."""
    if excitation[-1] <= f_max:
        xy, offset, va = (x[-1], excitation[-1]), (-4, 5), "bottom"
    else:
        xy, offset, va = (np.interp(f_max, excitation, x), f_max), (-5, -3), "top"
    ax.annotate(text, xy, xytext=offset, textcoords="offset points", ha="right", va=va, fontsize=9,
                color="0.2", fontweight="bold").set_in_layout(False)


def campbell_diagram(c, orders=None, ax=None, path=None, show_damping=False, damping="ratio"):
    """Campbell diagram: frequency (Hz) of each tracked branch against speed (rpm).

    Branches are coloured and styled by their whirl at each speed (:data:`WHIRL_STYLES`: forward
    solid, backward dashed, mixed dotted); the excitation lines ``order × Ω`` are drawn for
    ``orders`` (default: the orders the Campbell was computed for; 1× always), the critical
    speeds of ``c`` of those orders are marked and annotated with their rpm (:func:`rpm_text`),
    and the stability thresholds are red vertical lines ("onset of instability at N rpm").

    ``show_damping`` adds a lower panel with the damping (``damping="ratio"``: ζ, or
    ``"log_decrement"``: δ) of each branch; the speed ranges where a branch is unstable are
    shaded.  ``ax``: an Axes to draw the diagram in (with ``show_damping``, a pair of Axes:
    diagram, damping).  ``path``: save the figure there.  Returns the Figure.
    """
    if damping not in ("ratio", "log_decrement"):
        raise PlotError(f"damping: {damping!r} is not a damping measure; allowed: 'ratio', 'log_decrement'")
    orders = sorted({float(o) for o in (c.orders if orders is None else orders)} | {1.0})
    if not all(o > 0 for o in orders):
        raise PlotError(f"orders: {orders!r}; allowed: positive multiples of the running speed")
    if ax is None:
        fig = new_figure((8.0, 7.0) if show_damping else FIGURE_SIZE)
        if show_damping:
            ax_f, ax_d = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1))
        else:
            ax_f, ax_d = fig.add_subplot(), None
    elif show_damping:
        if np.ndim(ax) != 1 or len(ax) != 2:
            raise PlotError(f"ax: with show_damping=True, pass two Axes (diagram, damping); got {ax!r}")
        ax_f, ax_d = ax
        fig = ax_f.figure
    else:
        ax_f, ax_d, fig = ax, None, ax.figure

    x = rpm(c.speeds)
    f_max = 1.08 * np.nanmax(c.frequency_hz)
    _plot_branches(ax_f, x, c.frequency_hz, c.whirl)
    kinds = {_whirl_kind(w) for w in np.ravel(c.whirl)}
    handles = _whirl_legend(kinds)

    for i, order in enumerate(orders):
        excitation = order * c.speeds / (2 * np.pi)
        (line,) = ax_f.plot(x, excitation, color="0.2", linewidth=1.0, linestyle=_EXCITATION_DASHES[i % len(_EXCITATION_DASHES)],
                            label=f"{order:g}×")
        _label_excitation(ax_f, x, excitation, f_max, f"{order:g}×")
        handles.append(line)

    crit = [cs for cs in c.critical_speeds if cs.order in orders]
    for cs in crit:
        ax_f.plot(rpm(cs.speed), cs.frequency_hz, "o", markersize=6.5, markerfacecolor="white",
                  markeredgecolor=_whirl_style(cs.whirl)["color"], markeredgewidth=1.6, zorder=5,
                  label=f"critical speed {rpm_text(cs.speed)}")
    if crit:
        handles.append(Line2D([], [], linestyle="none", marker="o", markerfacecolor="white", markeredgecolor="0.3",
                              markeredgewidth=1.6, label="critical speed"))

    panels = [a for a in (ax_f, ax_d) if a is not None]
    unstable = _unstable_intervals(c)
    for a, b in unstable:
        for p in panels:
            p.axvspan(rpm(a), rpm(b), color=UNSTABLE_COLOR, alpha=0.07, linewidth=0, zorder=0)
    for t in c.thresholds:
        text = ("onset of instability at " if t.unstable_above else "return to stability at ") + rpm_text(t.speed)
        for p in panels:
            p.axvline(rpm(t.speed), color=UNSTABLE_COLOR, linewidth=1.3, linestyle="-" if t.unstable_above else (0, (4, 2)),
                      label=text, zorder=3)
        ax_f.plot(rpm(t.speed), t.frequency_hz, "X", color=UNSTABLE_COLOR, markersize=8, zorder=6, label=f"threshold, {text}")
        ax_f.annotate(text, (rpm(t.speed), 0.985), xycoords=("data", "axes fraction"), xytext=(-3, 0),
                      textcoords="offset points", rotation=90, ha="right", va="top", fontsize=8, color=UNSTABLE_COLOR,
                      bbox=LABEL_BOX).set_in_layout(False)
    if c.thresholds:
        handles.append(Line2D([], [], color=UNSTABLE_COLOR, linewidth=1.3, marker="X", label="stability threshold"))
    if unstable:
        handles.append(Patch(color=UNSTABLE_COLOR, alpha=0.15, label="unstable"))

    ax_f.set_xlim(x[0], x[-1])
    ax_f.set_ylim(0, f_max)
    ax_f.set_ylabel("frequency (Hz)")
    ax_f.set_title(f"Campbell diagram — {_rotor_name(c)}")
    ax_f.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.92)
    style_axes(ax_f, rpm_axis=True)
    if ax_d is None:
        ax_f.set_xlabel("speed (rpm)")
    else:
        values = c.damping_ratio if damping == "ratio" else c.log_decrement
        _plot_branches(ax_d, x, values, c.whirl)
        ax_d.axhline(0.0, color="0.2", linewidth=0.9, label="zero damping")
        if np.nanmin(values) < 0:
            ax_d.axhspan(1.1 * np.nanmin(values), 0, color=UNSTABLE_COLOR, alpha=0.06, linewidth=0, zorder=0)
        ax_d.set_xlabel("speed (rpm)")
        ax_d.set_ylabel("damping ratio ζ (–)" if damping == "ratio" else "log decrement δ (–)")
        ax_d.set_xlim(x[0], x[-1])
        style_axes(ax_d, rpm_axis=True)
        ax_f.tick_params(labelbottom=False)
    place_labels(ax_f, [((rpm(cs.speed), cs.frequency_hz), rpm_text(cs.speed), _whirl_style(cs.whirl)["color"]) for cs in crit],
                  markers=[(rpm(t.speed), t.frequency_hz) for t in c.thresholds])
    save_figure(fig, path)
    return fig


# -- mode shapes -------------------------------------------------------------------------------------------------


def _zeta_text(zeta, noise=1e-9):
    # An undamped rotor's ζ is round-off (the Campbell's thresholds ignore |ζ| below the same 1e-9).
    return "ζ = 0" if abs(zeta) < noise else f"ζ = {zeta:.3g}"


def mode_shapes(m, modes=None, path=None, ncols=None):
    """Mode shapes of ``m`` (:class:`~rotorgen.runtime.linear.modal.Modes`), one panel per mode.

    Each panel shows, along the shaft (node positions, m), the major semi-axis of every node's
    orbit (normalised to the mode's largest), the band ± that envelope, and at each node the orbit
    itself, drawn end-on (w →, v ↑, to scale within the mode) with an arrow in its sense of whirl
    (coloured forward or backward, node by node).  Bearings (triangles) and discs (bars) are marked on the shaft line.
    The panel's title gives the frequency (Hz), damping ratio and whirl.  ``modes``: indices of
    the modes to draw (default all).  ``ncols``: panels per row (default 2, 3 from five modes).
    """
    rotor = m.assembly.rotor
    indices = list(range(len(m.frequency_hz))) if modes is None else list(modes)
    for k in indices:
        if not (isinstance(k, (int, np.integer)) and 0 <= k < len(m.frequency_hz)):
            raise PlotError(f"modes: {k!r} is not a mode of this result; allowed: 0 to {len(m.frequency_hz) - 1}")
    if not indices:
        raise PlotError("modes: the list is empty; give at least one mode index")
    ncols = ncols or (1 if len(indices) == 1 else 2 if len(indices) <= 4 else 3)
    nrows = -(-len(indices) // ncols)
    fig = new_figure((max(8.0, 3.6 * ncols), 2.5 * nrows + 1.0))
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False).ravel()
    x = rotor.node_positions
    nodes = m.shapes.reshape(len(m.shapes), rotor.n_nodes, -1)
    bearing_nodes = sorted({b.node for b in rotor.bearings})
    disc_nodes = sorted({d.node for d in rotor.discs})
    for ax in axes[len(indices):]:
        ax.set_visible(False)
    for ax, k in zip(axes, indices):
        major = m.orbit.major[k]
        scale = major.max() or 1.0
        style = _whirl_style(m.whirl[k])
        ax.axhline(0.0, color="0.35", linewidth=0.8, linestyle=(0, (8, 3, 2, 3)), zorder=1)
        ax.fill_between(x, -major / scale, major / scale, color=style["color"], alpha=0.10, linewidth=0)
        ax.plot(x, major / scale, marker="o", markersize=3.5, linewidth=1.8, color=style["color"], label="major semi-axis")
        ax.plot(x, -major / scale, linewidth=0.8, color=style["color"], alpha=0.6)
        if disc_nodes:
            ax.plot(x[disc_nodes], np.zeros(len(disc_nodes)), linestyle="none", marker="|", markersize=26,
                    markeredgewidth=5, color="0.55", alpha=0.7, zorder=2, label="disc")
        if bearing_nodes:
            ax.plot(x[bearing_nodes], np.zeros(len(bearing_nodes)), linestyle="none", marker=6, markersize=11,
                    color="0.15", zorder=4, label="bearing")
        ax.set_title(f"mode {k + 1}: {m.frequency_hz[k]:.1f} Hz, {_zeta_text(m.damping_ratio[k])}, {m.whirl[k]}",
                     fontsize=9.5)
        style_axes(ax)
    axes[0].set_ylim(-1.25, 1.25)
    for i, ax in enumerate(axes[:len(indices)]):
        if i + ncols >= len(indices):  # the lowest panel of its column
            ax.set_xlabel("axial position (m)")
            ax.tick_params(labelbottom=True)
        if i % ncols == 0:
            ax.set_ylabel("deflection (–)")

    # The orbits are drawn in inches around each node so that they keep their shape on any axes: the
    # largest fills about 40 % of the smallest node spacing, at most 0.28 in; the shaft's ends leave
    # room for the end nodes' orbits.
    fig.draw_without_rendering()
    width_in = axes[0].get_window_extent().width / fig.dpi
    span = x[-1] - x[0]
    radius_in = min(0.28, 0.42 * np.diff(x).min() / span * width_in)
    room = 1.15 * radius_in / width_in
    margin = max(0.04 * span, room * span / (1 - 2 * room))
    axes[0].set_xlim(x[0] - margin, x[-1] + margin)
    radius_in *= span / (span + 2 * margin)
    for ax, k in zip(axes, indices):
        scale = m.orbit.major[k].max() or 1.0
        for n in range(rotor.n_nodes):
            if m.orbit.major[k, n] < 1e-3 * scale:
                continue
            w, v = _orbit_curve(nodes[k, n, 0], nodes[k, n, 1])
            w, v = w / scale * radius_in, v / scale * radius_in
            at = fig.dpi_scale_trans + transforms.ScaledTranslation(x[n], 0.0, ax.transData)
            color = _whirl_style(orbit_sense(m.orbit.minor[k, n]))["color"]
            (line,) = ax.plot(w, v, color=color, linewidth=1.2, transform=at, zorder=5, clip_on=False)
            line.set_in_layout(False)
            if m.orbit.major[k, n] > 0.15 * scale:
                whirl_arrow(ax, w, v, color, transform=at, size=10)
    handles = [
        Line2D([], [], color="0.3", linewidth=1.8, marker="o", markersize=3.5, label="major semi-axis (normalised)"),
        Line2D([], [], color=WHIRL_STYLES["forward"]["color"], linewidth=1.2, label="orbit, forward (w →, v ↑)"),
        Line2D([], [], color=WHIRL_STYLES["backward"]["color"], linewidth=1.2, label="orbit, backward"),
    ]
    if bearing_nodes:
        handles.append(Line2D([], [], linestyle="none", marker=6, markersize=9, color="0.15", label="bearing"))
    if disc_nodes:
        handles.append(Line2D([], [], linestyle="none", marker="|", markersize=14, markeredgewidth=4, color="0.55", label="disc"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"Mode shapes — {plain(rotor.name)} at {rpm_text(m.speed)}")
    save_figure(fig, path)
    return fig


# -- unbalance response: Bode plot and orbits --------------------------------------------------------------------


def micron_text(length):
    """``length`` (m) in µm, three significant figures and no exponent: "57.8 µm", "1,910 µm"."""
    um = float(length) * MICRO
    return f"{um:,.0f} µm" if um >= 100 else f"{um:.3g} µm"


def dof_unit(dof):
    """(unit, factor from SI) of coordinate ``dof`` in the figures: µm for v and w, µrad for the rotations."""
    return ("µm", MICRO) if dof in ("v", "w") else ("µrad", MICRO)


def bode(u, node, dof="v", campbell=None, path=None, ax=None):
    """Bode plot of the unbalance response ``u``: amplitude (log scale) and phase (deg) against speed (rpm).

    ``node``: a node or a list of nodes; ``dof``: the coordinate ("v", "w", "theta_y", "theta_z"),
    shown in µm (or µrad for rotations).  The phase is arg Q of that coordinate relative to the
    unbalance reference, unwrapped over speed.  ``campbell``: a Campbell result whose synchronous
    (1×) critical speeds in the plotted range are marked (forward solid, backward dashed).  ``ax``:
    a pair of Axes (amplitude, phase) to draw in.  Returns the Figure.
    """
    rotor = u.assembly.rotor
    nodes = check_nodes(rotor, np.atleast_1d(node).tolist(), "node")
    if dof not in DOF_NAMES:
        raise PlotError(f"dof: {dof!r} is not a coordinate; allowed: " + ", ".join(repr(d) for d in DOF_NAMES))
    if ax is None:
        fig = new_figure((8.0, 6.0))
        ax_a, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(1.6, 1))
    else:
        if np.ndim(ax) != 1 or len(ax) != 2:
            raise PlotError(f"ax: pass two Axes (amplitude, phase); got {ax!r}")
        ax_a, ax_p = ax
        fig = ax_a.figure
    x = rpm(u.speeds)
    unit, factor = dof_unit(dof)
    for i, n in enumerate(nodes):
        color = NODE_COLORS[i % len(NODE_COLORS)]
        label = f"{node_name(rotor, n)}, {dof}"
        ax_a.semilogy(x, u.amplitude(n, dof) * factor, color=color, linewidth=1.6, label=label)
        ax_p.plot(x, np.degrees(np.unwrap(u.phase(n, dof))), color=color, linewidth=1.6, label=label)
    if campbell is not None:
        crit = [cs for cs in campbell.critical_speeds if cs.order == 1 and u.speeds[0] <= cs.speed <= u.speeds[-1]]
        for cs in crit:
            style = _whirl_style(cs.whirl)
            for p in (ax_a, ax_p):
                p.axvline(rpm(cs.speed), color=style["color"], linestyle=style["linestyle"], linewidth=0.9, alpha=0.8,
                          label=f"critical speed {rpm_text(cs.speed)} ({_whirl_kind(cs.whirl)})" if p is ax_a else None)
            ax_a.annotate(rpm_text(cs.speed), (rpm(cs.speed), 0.98), xycoords=("data", "axes fraction"),
                          xytext=(2, 0), textcoords="offset points", rotation=90, ha="left", va="top", fontsize=7.5,
                          color=style["color"], zorder=1.5).set_in_layout(False)  # under the curves, not over
    ax_a.set_ylabel(f"amplitude |{dof}| ({unit})")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("speed (rpm)")
    ax_a.set_xlim(x[0], x[-1])
    ax_a.set_title(f"Unbalance response — {plain(rotor.name)}")
    style_axes(ax_a, log=True)
    style_axes(ax_p, rpm_axis=True)
    ax_p.yaxis.set_major_locator(MaxNLocator(nbins=7, steps=[1, 1.5, 3, 4.5, 9, 10]))  # multiples of 15°, 45°, 90°
    handles, labels = ax_a.get_legend_handles_labels()
    entries = [(h, lab) for h, lab in zip(handles, labels) if not lab.startswith("critical")]
    entries += [(Line2D([], [], linewidth=0.9, **WHIRL_STYLES[k]), f"critical speed, {k}")
                for k in WHIRL_STYLES if any(lab.startswith("critical") and lab.endswith(f"({k})") for lab in labels)]
    ax_a.legend(*zip(*entries), loc="lower right", fontsize=8, framealpha=0.92)
    save_figure(fig, path)
    return fig


def _speed_index(u, speed, speed_index):
    if (speed is None) == (speed_index is None):
        raise PlotError("orbit_plot: give exactly one of speed (rad/s) and speed_index")
    if speed_index is not None:
        if not (isinstance(speed_index, (int, np.integer)) and -len(u.speeds) <= speed_index < len(u.speeds)):
            raise PlotError(f"speed_index: {speed_index!r} is out of range; allowed: 0 to {len(u.speeds) - 1}")
        return int(speed_index) % len(u.speeds)
    if not u.speeds[0] <= speed <= u.speeds[-1]:
        raise PlotError(f"speed: {speed!r} rad/s ({rpm_text(speed)}) is outside the response's range "
                        f"{u.speeds[0]:.6g} to {u.speeds[-1]:.6g} rad/s")
    return int(np.argmin(np.abs(u.speeds - speed)))


def orbit_plot(u, speed=None, nodes=None, *, speed_index=None, ax=None, path=None):
    """Orbits of the unbalance response ``u`` at one speed, at chosen nodes.

    The speed is the grid point of ``u`` nearest ``speed`` (rad/s), or ``speed_index``.  Each
    orbit is the ellipse (w(t), v(t)) in µm, w horizontal and v vertical, so that forward whirl
    (the spin's sense w → v) turns counter-clockwise; an arrow shows the sense of motion and a dot
    the position at Ω t = 0 (the unbalance reference along w).  ``nodes``: default the disc and
    bearing nodes (all nodes if there are none).  Returns the Figure.
    """
    rotor = u.assembly.rotor
    k = _speed_index(u, speed, speed_index)
    if nodes is None:
        nodes = sorted({d.node for d in rotor.discs} | {b.node for b in rotor.bearings}) or range(rotor.n_nodes)
    nodes = check_nodes(rotor, np.atleast_1d(nodes).tolist(), "nodes")
    own_figure = ax is None
    if own_figure:
        fig = new_figure((7.0, 7.0))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    for i, n in enumerate(nodes):
        V, W = u.Q[k, rotor.dof(n, "v")] * MICRO, u.Q[k, rotor.dof(n, "w")] * MICRO
        w, v = _orbit_curve(V, W)
        color = NODE_COLORS[i % len(NODE_COLORS)]
        sense = orbit_sense(u.orbit.minor[k, n])
        ax.plot(w, v, color=color, linewidth=1.8,
                label=f"{node_name(rotor, n)}: {sense}, major semi-axis {micron_text(u.orbit.major[k, n])}")
        ax.plot(w[0], v[0], "o", color=color, markersize=5)
        if u.orbit.major[k, n] > 0.05 * u.orbit.major[k, nodes].max():  # an arrow would hide a tiny orbit
            whirl_arrow(ax, w, v, color, size=14)
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    ax.axvline(0.0, color="0.4", linewidth=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("w (µm)")
    ax.set_ylabel("v (µm)")
    ax.set_title(f"Unbalance orbits — {plain(rotor.name)} at {rpm_text(u.speeds[k])}")
    ax.annotate("spin Ω: w → v, counter-clockwise", (0.01, 0.01), xycoords="axes fraction", ha="left", va="bottom",
                fontsize=8, color="0.35", bbox=LABEL_BOX)
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], linestyle="none", marker="o", color="0.3", markersize=5))
    labels.append("position at Ωt = 0 (unbalance reference along w)")
    if own_figure:
        fig.legend(handles, labels, loc="outside lower center", fontsize=8, frameon=False)
    else:
        ax.legend(handles, labels, fontsize=8, framealpha=0.92)
    style_axes(ax)
    save_figure(fig, path)
    return fig


def stability_map(eq, path=None, ax=None):
    """The equilibria's largest real part of the eigenvalues against speed, Hopf points marked.

    ``eq``: an :class:`~rotorgen.runtime.nonlinear.equilibria.Equilibria`.  Unstable speeds (max Re λ > 0) are
    shaded; the note says what the ball bearings were replaced by.
    """
    fig = ax.figure if ax is not None else new_figure()
    ax = ax or fig.add_subplot()
    x = rpm(eq.speeds)
    y = np.asarray(eq.spectral_abscissa, float)
    ax.plot(x, y, color="#1f5fa6", linewidth=1.6, label="max Re λ of the equilibrium")
    ax.axhline(0.0, color="0.3", linewidth=0.8)
    unstable = np.array([s == "unstable" for s in eq.stability])
    if unstable.any():
        ax.fill_between(x, 0, 1, where=unstable, transform=ax.get_xaxis_transform(), color="#d62728", alpha=0.08,
                        label="unstable")
    for h in eq.hopf:
        ax.plot(rpm(h.speed), 0.0, "o", color="#d62728", markersize=7, markerfacecolor="white", markeredgewidth=1.6)
        ax.annotate(f"Hopf {rpm_text(h.speed)}\n{h.frequency_hz:.1f} Hz, {h.whirl}", (rpm(h.speed), 0.0),
                    xytext=(8, 10), textcoords="offset points", fontsize=8, color="#d62728")
    ax.set_xlabel("speed (rpm)")
    ax.set_ylabel("max Re λ (1/s)")
    name = getattr(eq.rotor, "name", "rotor")
    import textwrap

    fig.suptitle(f"Stability of the equilibrium — {name}", fontsize=11)
    ax.set_title(textwrap.fill(eq.note, 140), fontsize=7, color="0.35")
    style_axes(ax, rpm_axis=True)
    ax.legend(loc="best", fontsize=8)
    save_figure(fig, path)
    return fig
