"""The linear-analysis commands: ``modal``, ``campbell``, ``unbalance`` and ``run``.

Each loads the model (the bundled turbocharger when no file is given), runs its analysis, writes
a netCDF results file (with the model embedded) and a plot into the output folder, and prints a
summary (or JSON with ``--json``).
"""

import argparse
import os
import sys
from importlib import resources
from pathlib import Path

import numpy as np

from rotorgen.runtime.cli import options
from rotorgen.runtime.present import reports
from rotorgen.runtime.system.assembly import assemble, linear_model_note
from rotorgen.runtime.linear.campbell import campbell
from rotorgen.runtime.errors import ModelError, OptionError
from rotorgen.runtime.interrupts import say_kept
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.model.rotor import BallBearing, path_component
from rotorgen.runtime.model.toml_io import load
from rotorgen.runtime.present.results import dumps
from rotorgen.runtime.files import write_text
from rotorgen.runtime.linear.unbalance import unbalance_response
from rotorgen.runtime.units import RPM_PER_RAD_S



def bundled_example():
    """Path of the bundled turbocharger model (examples/turbocharger.toml)."""
    return Path(str(resources.files("rotorgen.examples") / "turbocharger.toml"))


def add_common(parser):
    parser.add_argument("model", nargs="?", help="rotor model (TOML); default: the bundled turbocharger")
    parser.add_argument("--out", metavar="DIR", help="output folder (default: rotorgen-output/<model name>)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--no-plots", action="store_true", help="write no plots")
    parser.add_argument("--allow-python-elements", action="store_true",
                        help="let the model name .py element modules; they are executed and can run any code (default: refused; "
                             "name the .element data file that `rotorgen derive --out` writes)")


def add_modal(p):
    add_common(p)
    p.add_argument("--speed-rpm", type=options.speed_rpm, default=0.0, help="rotor speed (rpm), default 0")
    p.add_argument("--modes", type=options.positive_int, default=8, help="number of modes (default 8)")


def add_campbell(p):
    add_common(p)
    p.add_argument("--min-rpm", type=options.speed_rpm, default=0.0, help="lowest speed (rpm), default 0")
    p.add_argument("--max-rpm", type=options.speed_rpm, default=30000.0, help="highest speed (rpm), default 30000")
    p.add_argument("--speeds", type=options.whole(2, options.MAX_POINTS), default=200, help="number of speeds (default 200)")
    p.add_argument("--modes", type=options.positive_int, default=8, help="number of branches (default 8)")
    p.add_argument("--orders", type=options.orders, default=(1.0,),
                   help="excitation orders (> 0) for critical speeds, comma-separated (default 1)")
    p.set_defaults(check_options=check_speed_range)


def add_unbalance(p):
    add_common(p)
    p.add_argument("--min-rpm", type=options.speed_rpm, default=100.0, help="lowest speed (rpm), default 100")
    p.add_argument("--max-rpm", type=options.speed_rpm, default=30000.0, help="highest speed (rpm), default 30000")
    p.add_argument("--speeds", type=options.whole(2, options.MAX_POINTS), default=400, help="number of speeds (default 400)")
    p.add_argument("--nodes", type=options.nodes, default=None,
                   help="nodes to report, comma-separated (default: disc and bearing nodes)")
    p.set_defaults(check_options=check_speed_range)


def check_speed_range(args):
    """campbell, unbalance: --min-rpm < --max-rpm."""
    options.ordered(args, "min_rpm", "max_rpm", strict=True)


def _add_integration(p, scheme):
    """--step, --scheme (default ``scheme``), --alpha, --start: the transient's options, shared by its commands."""
    p.add_argument("--step", type=options.positive_float, default=1e-4, help="time step h (s), default 1e-4")
    p.add_argument("--scheme", choices=("houbolt", "newmark", "hht", "sdirk"), default=scheme,
                   help=f"integrator (default {scheme}; sdirk: 5-stage SDIRK of order 4, fewer steps at equal accuracy)")
    p.add_argument("--alpha", type=options.hht_alpha, default=-0.05, help="HHT-alpha's alpha (-1/3..0), default -0.05")
    p.add_argument("--start", choices=("equilibrium", "rest"), default="equilibrium",
                   help="initial state: static equilibrium under gravity (default) or q = 0")


def add_transient(p):
    add_common(p)
    p.add_argument("--speed-rpm", type=options.speed_rpm, default=1000.0,
                   help="constant rotor speed (rpm), default 1000 (the paper's)")
    p.add_argument("--t-end", type=options.positive_float, default=10.0, help="simulated time (s), default 10 (the paper's)")
    _add_integration(p, "houbolt")  # as in the paper
    p.add_argument("--ramp-to-rpm", type=options.positive_speed_rpm, default=None,
                   help="run-up (or coast-down) at constant acceleration from --speed-rpm to this speed over --t-end, with "
                        "the Ω̇ terms; adds the order tracking run_up.png (1× amplitude and peak-to-peak against speed) and waterfall.png")
    p.add_argument("--newton-rtol", type=options.newton_rtol, default=1e-8,
                   help="Newton tolerance of each step (of an SDIRK stage), relative to the force scale (default 1e-8; "
                        "for sdirk at its long steps 1e-5 gives the same trajectory to ~1e-6 of the swing, 10-25 %% faster)")
    p.add_argument("--output-every", type=options.positive_int, default=1,
                   help="record every N-th step (default 1; at most the run's number of steps)")
    p.set_defaults(check_options=check_transient)


def check_transient(args):
    """transient: a step within the run and a whole number of them, --output-every within its steps, a ramp from a
    speed > 0."""
    options.step_within(args)
    options.whole_steps(args)
    steps = round(args.t_end / args.step)
    if args.output_every > steps:
        raise OptionError(f"--output-every {args.output_every}: the run has {steps} steps (--t-end {args.t_end:g} s, "
                          f"--step {args.step:g} s); allowed: 1..{steps}")
    if args.ramp_to_rpm is not None and not args.speed_rpm > 0:
        raise OptionError(f"--ramp-to-rpm {args.ramp_to_rpm:g} from --speed-rpm {args.speed_rpm:g}: the start speed must "
                          "be > 0 (the order tracking follows the spin angle; the paper's seal closure is undefined at rest)")


def add_sweep(p):
    add_common(p)
    p.add_argument("--speeds-rpm", type=options.speeds_rpm, default="1000:15000:8",
                   help="speeds (rpm): LOW:HIGH:N (N evenly spaced) or a comma-separated list; default 1000:15000:8")
    p.add_argument("--t-end", type=options.positive_float, default=0.5, help="simulated time per point (s), default 0.5")
    _add_integration(p, "newmark")
    p.add_argument("--monte-carlo", type=options.whole(0, options.MAX_POINTS), default=0, metavar="N",
                   help="N random draws of unbalance and ball-bearing clearance at each speed (default 0: none)")
    p.add_argument("--seed", type=options.nonnegative_int, default=0, help="seed of the Monte Carlo draws (default 0)")
    p.add_argument("--unbalance-spread", type=options.spread_percent, default=10.0,
                   help="Monte Carlo: unbalance me within +-this %% (0 to below 100, default 10)")
    p.add_argument("--clearance-spread", type=options.spread_percent, default=10.0,
                   help="Monte Carlo: ball-bearing clearance within +-this %% (default 10; 0 for a rotor without ball bearings)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler (tcp://host:8786); default: local")
    p.add_argument("--workers", type=options.positive_int, default=2,
                   help="local worker processes without --scheduler (default 2; 1: this process)")
    p.add_argument("--retry-failed", action="store_true", help="run again the points an earlier run of this sweep recorded as failed")
    p.set_defaults(check_options=check_sweep)


def check_sweep(args):
    """sweep: a step within each run and a whole number of them, at most MAX_POINTS points in all."""
    options.step_within(args)
    options.whole_steps(args)
    total = len(args.speeds_rpm) * max(1, args.monte_carlo)
    if total > options.MAX_POINTS:
        raise OptionError(f"--speeds-rpm and --monte-carlo {args.monte_carlo}: {total:,} points; allowed at most "
                          f"{options.MAX_POINTS:,}")


#: The time step of run's transient (s).
RUN_STEP = 1e-4


def add_run(p):
    add_common(p)
    p.add_argument("--speed-rpm", type=options.speed_rpm, default=1000.0,
                   help="speed of the modal analysis at speed and of the transient (rpm), default 1000")
    p.add_argument("--max-rpm", type=options.positive_speed_rpm, default=30000.0, help="highest speed of the sweeps (rpm), default 30000")
    p.add_argument("--t-end", type=options.nonnegative_float, default=10.0,
                   help=f"simulated time of the transient (s), default 10; 0 skips it, else at least its step {RUN_STEP:g} s")
    p.set_defaults(check_options=check_run)


def check_run(args):
    """run: a transient, if any, at least one step long."""
    if 0 < args.t_end < RUN_STEP:
        raise OptionError(f"--t-end {args.t_end:g} s is shorter than the transient's step {RUN_STEP:g} s; allowed: 0 (no "
                          f"transient) or at least {RUN_STEP:g} s")


class Job:
    """Model, output folder and reporting shared by the commands."""

    def __init__(self, args):
        self.args = args
        self.path = Path(args.model) if args.model else bundled_example()
        self.rotor = load(self.path, allow_python_elements=args.allow_python_elements)
        self.out = Path(args.out) if args.out else Path("rotorgen-output") / path_component(self.rotor.name)
        output_folder(self.out, "--out" if args.out else "the output folder")
        self.assembly = assemble(self.rotor)
        note = linear_model_note(self.rotor)
        if note and args.command not in ("transient", "bifurcation", "sweep"):
            print(f"rotorgen {args.command}: note: {note}", file=sys.stderr)
        self.summary = {"model": str(self.path), "output": str(self.out), "files": []}
        self._system = None

    @property
    def system(self):
        """The model's CasADi System, built once per command (the stability map and the transient share it)."""
        if self._system is None:
            from rotorgen.runtime.system.system import System

            self._system = System(self.rotor, self.assembly)
        return self._system

    def file(self, name):
        path = self.out / name
        self.summary["files"].append(str(path))
        return path

    def plot(self, name, function, *args, module="plots", **kwargs):
        """Draw ``<module>.<function>(*args, path=..., **kwargs)`` unless --no-plots (matplotlib loads only then)."""
        if not self.args.no_plots:
            import importlib

            plots = importlib.import_module(module if "." in module else f"rotorgen.runtime.present.{module}")
            getattr(plots, function)(*args, path=self.file(name), **kwargs)

    def finish(self, text_lines):
        write_text(self.file("summary.json"), dumps(self.summary) + "\n")
        if self.args.json:
            print(dumps(self.summary))
        else:
            print("\n".join(text_lines + [f"results in {self.out}/: " + ", ".join(Path(f).name for f in self.summary["files"])]))
        return 0


def output_folder(path, what):
    """Make the folder ``path`` (and its parents) for results; OptionError naming ``what`` and ``path`` where it
    cannot be made or written (a file in the way, no permission), before any work."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        in_the_way = " (a file is in the way)" if isinstance(exc, (FileExistsError, NotADirectoryError)) else ""
        raise OptionError(f"{what} {path}: cannot be made: {exc.strerror}{in_the_way}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OptionError(f"{what} {path}: cannot be written (no permission)")
    return path


def _speeds(lo_rpm, hi_rpm, n, what):
    if not (n >= 2 and hi_rpm > lo_rpm >= 0):
        raise ModelError(f"{what}: need 0 <= --min-rpm < --max-rpm and --speeds >= 2, got {lo_rpm}, {hi_rpm}, {n}")
    return np.linspace(lo_rpm, hi_rpm, n) / RPM_PER_RAD_S


def _modal(job, speed_rpm, n_modes, tag):
    m = modes(job.assembly, speed_rpm / RPM_PER_RAD_S, n_modes)
    reports.save_modes(m, job.file(f"modal_{tag}.nc"))
    job.plot(f"mode_shapes_{tag}.png", "mode_shapes", m)
    job.summary[f"modal_{tag}"] = reports.modes_summary(m)
    lines = [f"modes at {speed_rpm:g} rpm:"] + [
        f"  {k + 1:2d}  {f:10.4f} Hz  zeta {_ratio(z)}  {w}" for k, (f, z, w) in enumerate(zip(m.frequency_hz, m.damping_ratio, m.whirl))
    ]
    return lines


def _campbell(job, speeds, n_modes, orders):
    c = campbell(job.assembly, speeds, n_modes, orders=orders)
    reports.save_campbell(c, job.file("campbell.nc"))
    job.plot("campbell.png", "campbell_diagram", c)
    job.summary["campbell"] = {**reports.campbell_summary(c), "interrupted": c.interrupted, "message": c.message}
    lines = [f"Campbell diagram, {len(c.speeds)} speeds {c.speeds[0] * RPM_PER_RAD_S:g}-{c.speeds[-1] * RPM_PER_RAD_S:g} rpm; critical speeds:"]
    lines += [f"  {x.speed * RPM_PER_RAD_S:10.1f} rpm  {x.frequency_hz:9.3f} Hz  {x.order:g}x  {x.whirl}" for x in c.critical_speeds]
    lines += [f"  stability threshold {t.speed * RPM_PER_RAD_S:.1f} rpm (branch {t.branch})" for t in c.thresholds]
    if c.interrupted:
        lines.append("  " + c.message)
    return lines, c


def _unbalance(job, speeds, nodes, c=None):
    u = unbalance_response(job.assembly, speeds)
    reports.save_unbalance(u, job.file("unbalance.nc"))
    job.plot("bode.png", "bode", u, nodes, **({"campbell": c} if c is not None else {}))
    job.summary["unbalance"] = reports.unbalance_summary(u, nodes)
    undamped = not np.any(job.assembly.at(float(speeds[-1]))[1])
    if undamped:
        job.summary["unbalance"]["note"] = "undamped linear model: peaks at critical speeds are unbounded, their values depend on the speed grid"
    lines = ["unbalance response, peak orbit semi-axis" + (" (undamped linear model: peaks at critical speeds are "
             "unbounded and depend on the speed grid):" if undamped else ":")] + [
        f"  node {n['node']} {n['label']}: {n['peak_major_semi_axis_m'] * 1e6:.3f} um at {n['peak_speed_rpm']:.0f} rpm"
        for n in job.summary["unbalance"]["nodes"]
    ]
    return lines


def _default_nodes(rotor, nodes):
    """--nodes (a tuple, or None for the disc and bearing nodes), checked against the model's nodes."""
    if nodes:
        bad = [n for n in nodes if n >= rotor.n_nodes]
        if bad:
            raise OptionError(f"--nodes {','.join(map(str, nodes))}: nodes {bad} do not exist; allowed 0..{rotor.n_nodes - 1}")
        return list(nodes)
    return sorted({d.node for d in rotor.discs} | {b.node for b in rotor.bearings})


def node_option(rotor, node, default):
    """--node (None: ``default``), checked against the model's nodes."""
    if node is None:
        return default
    if node >= rotor.n_nodes:
        raise OptionError(f"--node {node}: no such node in {rotor.name!r}; allowed 0..{rotor.n_nodes - 1}")
    return node


def _modes_option(rotor, n_modes):
    """--modes, at most one mode per coordinate of the model."""
    if n_modes > rotor.n_dofs:
        raise OptionError(f"--modes {n_modes}: {rotor.name!r} has {rotor.n_dofs} coordinates, so at most "
                          f"{rotor.n_dofs} modes; allowed 1..{rotor.n_dofs}")
    return n_modes


def modal_command(args):
    job = Job(args)
    return job.finish(_modal(job, args.speed_rpm, _modes_option(job.rotor, args.modes), f"{args.speed_rpm:g}rpm"))


def campbell_command(args):
    job = Job(args)
    speeds = _speeds(args.min_rpm, args.max_rpm, args.speeds, "campbell")
    lines, c = _campbell(job, speeds, _modes_option(job.rotor, args.modes), args.orders)
    job.finish(lines)
    if c.interrupted:
        return say_kept(args.command, c.message, job.summary["files"])
    return 0


def unbalance_command(args):
    job = Job(args)
    if not np.any(job.assembly.F_unbalance):
        raise ModelError(f"{job.path}: the model has no unbalance, so no unbalance response; add [[unbalance]] entries")
    nodes = _default_nodes(job.rotor, args.nodes)
    return job.finish(_unbalance(job, _speeds(args.min_rpm, args.max_rpm, args.speeds, "unbalance"), nodes))


class _Progress:
    """Progress of a long run on stderr: simulated time, share done, elapsed and estimated remaining time.

    The estimate is the rate since the first report (the first block also compiles the step, seconds that
    the rest of the run does not repeat), and is left out until there is such a rate."""

    def __init__(self, what):
        import time

        self.what, self.start, self.clock, self.last = what, time.perf_counter(), time.perf_counter, -1.0
        self.first = None  # (simulated, wall) time of the first report

    def __call__(self, t, t_end):
        now = self.clock() - self.start
        if self.first is None:
            self.first = (t, now)
        share = t / t_end
        if share - self.last < 0.1 - 1e-9 and share < 1:  # a report every 10 % (and at the end)
            return
        self.last = share
        t0, w0 = self.first
        left = ""
        if t > t0:
            left = f", about {(now - w0) / (t - t0) * (t_end - t):.1f} s left"
        print(f"{self.what}: t = {t:.4g} of {t_end:.4g} s ({100 * share:.0f} %), {now:.1f} s elapsed{left}",
              file=sys.stderr, flush=True)


def history_fits(rotor, t_end, step, output_every=1):
    """OptionError where a transient's kept history would not fit in memory (the integrator's own estimate,
    :func:`rotorgen.runtime.transient.integrate.check_memory`), with the figures: refused before the equilibrium and any
    compilation rather than at the run's start."""
    from rotorgen.runtime.errors import IntegrationError
    from rotorgen.runtime.transient.integrate import BLOCK_SIZE, check_memory

    try:
        check_memory(rotor.n_dofs, round(t_end / step), output_every, BLOCK_SIZE, step)
    except IntegrationError as exc:
        raise OptionError(f"--t-end {t_end:g} s at --step {step:g} s and --output-every {output_every}: not enough "
                          f"memory: {exc}") from None


def _transient(job, args):
    from rotorgen.runtime.transient import integrate
    from rotorgen.runtime.transient.post import spectrum

    history_fits(job.rotor, args.t_end, args.step, args.output_every)
    system = job.system
    speed = args.speed_rpm / RPM_PER_RAD_S
    ramp = args.ramp_to_rpm
    acceleration = 0.0 if ramp is None else (ramp - args.speed_rpm) / RPM_PER_RAD_S / args.t_end  # rad/s²
    scheme = integrate.Scheme(args.scheme, args.alpha if args.scheme == "hht" else 0.0)
    q0 = system.static_equilibrium(speed) if args.start == "equilibrium" else None
    tr = integrate.run(system, scheme, h=args.step, t_end=args.t_end, speed=speed, q0=q0, rtol=args.newton_rtol,
                       output_every=args.output_every, progress=_Progress("transient"), acceleration=acceleration)
    reports.save_transient(tr, job.file("transient.nc"))
    nodes = _default_nodes(job.rotor, None)
    disc = job.rotor.discs[-1].node if job.rotor.discs else nodes[0]  # the spectrum's and waterfall's node
    job.summary["transient"] = reports.transient_summary(tr, nodes)
    if len(tr.t) > 32:
        job.plot("time_histories.png", "time_histories", tr, module="plots_transient")
        job.plot("orbits.png", "orbits", tr, module="plots_transient")
        job.plot("phase_planes.png", "phase_planes", tr, module="plots_transient")
        if ramp is None:
            job.plot("spectrum.png", "spectrum_plot", spectrum(tr, disc, "v"), module="plots_transient")
    what = f"{args.speed_rpm:g} rpm" if ramp is None else f"{args.speed_rpm:g} → {ramp:g} rpm ({acceleration:.4g} rad/s²)"
    lines = [f"transient at {what}, {scheme.name}, h = {args.step:g} s: {tr.status} after "
             f"{tr.steps} steps ({tr.wall_time:.1f} s); worst Newton residual {tr.worst_residual:.2e} N"]
    if tr.message:
        lines.append("  " + tr.message)
    lines += [f"  node {n['node']} {n['label']}: peak-to-peak v {n['peak_to_peak_v_m'] * 1e6:.3f} um, "
              f"w {n['peak_to_peak_w_m'] * 1e6:.3f} um" for n in job.summary["transient"]["nodes"]]
    if ramp is not None:
        lines += _run_up(job, tr, nodes, disc)
    return lines, tr


def _run_up(job, tr, nodes, disc):
    """The run-up's order tracking: run_up.png, the summary's "run_up" (per node the largest 1× amplitude of
    v and w and the speed where), its lines, and the waterfall of short-time spectra of the last disc's v."""
    from rotorgen.runtime.transient.post import run_up, run_up_spectra

    try:
        tracks = [run_up(tr, n) for n in nodes]
    except ValueError as e:  # too short a run, or too coarse an output: said, not fatal
        return [f"  run-up tracking left out: {e}"]
    job.summary["run_up"] = []
    lines = []
    for r in tracks:
        entry = {"node": r.node}
        for d in ("v", "w"):
            a = getattr(r, f"amplitude_{d}")
            k = int(np.argmax(a))
            entry[f"largest_1x_{d}_m"], entry[f"at_rpm_{d}"] = float(a[k]), float(r.speed_rpm[k])
        job.summary["run_up"].append(entry)
        lines.append(f"  node {r.node}: largest 1× amplitude v {entry['largest_1x_v_m'] * 1e6:.3f} um at "
                     f"{entry['at_rpm_v']:.0f} rpm, w {entry['largest_1x_w_m'] * 1e6:.3f} um at {entry['at_rpm_w']:.0f} rpm")
    job.plot("run_up.png", "run_up_plot", tr, module="plots_transient")
    try:
        spectra, speeds = run_up_spectra(tr, disc, "v")
    except ValueError as e:
        return lines + [f"  run-up waterfall left out: {e}"]
    job.plot("waterfall.png", "waterfall", spectra, speeds, module="plots_transient", rotor_name=job.rotor.name)
    return lines


def _stability(job, speeds):
    """The stability map of the autonomous rotor (no unbalance): equilibria and Hopf points against speed."""
    from rotorgen.runtime.nonlinear import equilibria

    system = job.system
    auto = equilibria.autonomous(system)
    eq = equilibria.equilibria(auto, speeds, equilibria.linear_guess(system))
    equilibria.save_equilibria(eq, job.file("stability.nc"))
    job.plot("stability.png", "stability_map", eq)
    job.summary["stability"] = {
        "note": eq.note,
        "hopf_points": [{"speed_rpm": h.speed * RPM_PER_RAD_S, "frequency_hz": h.frequency_hz, "whirl": h.whirl,
                         "unstable_above": h.unstable_above} for h in eq.hopf],
        "unstable_at_rpm": [float(s * RPM_PER_RAD_S) for s, st in zip(eq.speeds, eq.stability) if st == "unstable"][:1],
    }
    how = {"averaged": "Hertz forces averaged over a ball pass", "linear": "linear bearing stiffness"}.get(eq.bearings, eq.bearings)
    lines = [f"stability of the equilibrium (no unbalance; {how}):"]
    lines += [f"  Hopf point at {h.speed * RPM_PER_RAD_S:.0f} rpm, {h.frequency_hz:.2f} Hz, {h.whirl} whirl, "
              f"{'unstable above' if h.unstable_above else 'stable above'}" for h in eq.hopf] or ["  no Hopf point in the range"]
    return lines


def _transient_kept(job, tr):
    """Say on stderr how far an interrupted transient ran and which files keep it; the exit status."""
    return say_kept(job.args.command, f"interrupted at t = {tr.t[-1]:.6g} s after {tr.steps} steps", job.summary["files"])


def transient_command(args):
    job = Job(args)
    lines, tr = _transient(job, args)
    job.finish(lines)
    if tr.status == "interrupted":
        return _transient_kept(job, tr)
    return 0 if tr.status == "completed" else 1


class _SweepProgress:
    """Progress of a sweep on stderr: points done, failed and remaining, elapsed and estimated remaining time."""

    def __call__(self, p):
        last = ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in p.last["params"].items())
        earlier = f", {p.skipped} of them from an earlier run" if p.skipped else ""
        print(f"sweep: {p.done} done, {p.failed} failed, {p.remaining} remaining of {p.total}{earlier} ({p.last['status']}: {last}); "
              f"{p.elapsed_s:.1f} s elapsed, about {p.eta_s:.0f} s left", file=sys.stderr, flush=True)


def sweep_command(args):
    """Transients over speeds (and Monte Carlo draws), on local processes or a Dask cluster, resumable in --out."""
    from rotorgen.runtime.studies import sweep
    from rotorgen.runtime.model.toml_io import to_toml

    job = Job(args)
    history_fits(job.rotor, args.t_end, args.step)
    speeds = args.speeds_rpm
    if args.monte_carlo:
        tasks = sweep.monte_carlo_tasks(speeds, args.monte_carlo, args.seed, args.unbalance_spread / 100, args.clearance_spread / 100)
        sweep.perturbed(job.rotor, 1.0, 1.0 + args.clearance_spread / 100)  # a clearance spread needs a ball bearing: fail early
    else:
        tasks = sweep.speed_tasks(speeds)
    nodes = tuple(sorted(d.node for d in job.rotor.discs)) or (0,)
    # to_toml: the element paths absolute (the workers' folder is not the model file's), the opt-in passed on
    runner = sweep.TransientPoint(to_toml(job.rotor), args.t_end, args.step, args.scheme,
                                  args.alpha if args.scheme == "hht" else 0.0, args.start, nodes=nodes,
                                  allow_python_elements=args.allow_python_elements)
    result = sweep.sweep(tasks, runner, job.out / "sweep", scheduler=args.scheduler, workers=args.workers,
                         progress=_SweepProgress(), retry_failed=args.retry_failed)
    job.summary["files"].append(str(result.path / "index.jsonl"))
    points = []
    for params, status, record in zip(result.tasks, result.status, result.records):
        point = {**params, "status": status}
        if status == "done":
            values = record["values"]
            point.update({"transient": values["status"], "message": values["message"], "nodes": values["nodes"],
                          "peak_to_peak_v_m": values["peak_to_peak_v_m"], "peak_to_peak_w_m": values["peak_to_peak_w_m"]})
        elif status == "failed":
            point["error"] = record["error"]
        points.append(point)
    job.summary["sweep"] = {"results": str(result.path), "interrupted": result.interrupted, "points": points}
    if not args.monte_carlo:
        _waterfall(job, result, nodes)
    lines = [f"sweep of {len(tasks)} transients of {args.t_end:g} s, {args.scheme}, h = {args.step:g} s; "
             f"peak-to-peak (v, w) at nodes {', '.join(map(str, nodes))}:"]
    for p in points:
        where = f"  {p['speed_rpm']:9.0f} rpm" + (f" draw {p['draw']:3d}" if "draw" in p else "")
        if p["status"] == "done":
            ptp = "; ".join(f"{v * 1e6:.3f}, {w * 1e6:.3f} um" for v, w in zip(p["peak_to_peak_v_m"], p["peak_to_peak_w_m"]))
            lines.append(f"{where} {p['transient']:>9s} {ptp}" + (f"  {p['message']}" if p["message"] else ""))
        else:
            lines.append(f"{where} {p['status']:>9s} " + p.get("error", ""))
    if result.interrupted:
        lines.append("interrupted: run the same command again to resume (finished points are not recomputed)")
    job.finish(lines)
    if result.interrupted:
        return 130
    return 0 if all(p.get("transient") == "completed" for p in points) else 1


def _waterfall(job, result, nodes):
    """waterfall.png of the first reported node's v from the sweep's finished points (those with spectra)."""
    from rotorgen.runtime.transient.post import Spectrum, rotor_lines

    spectra, speeds = [], []
    for k, params in enumerate(result.tasks):
        arrays = result.arrays(k)
        if "spectrum_hz" not in arrays:
            continue
        speed = params["speed_rpm"] / RPM_PER_RAD_S
        f = arrays["spectrum_hz"]
        spectra.append(Spectrum(f, arrays["spectrum_v_m"][0], rotor_lines(job.rotor, speed), float("nan"), float("nan"),
                                float(f[1] - f[0]), f"v at node {nodes[0]}"))
        speeds.append(params["speed_rpm"])
    if len(spectra) >= 2:
        job.plot("waterfall.png", "waterfall", spectra, speeds, module="plots_transient", rotor_name=job.rotor.name)


def run_command(args):
    """The main job: modes at rest and at speed, the Campbell diagram, the unbalance response and, for a
    rotor with seals or ball bearings, the nonlinear transient at ``--speed-rpm``."""
    job = Job(args)
    lines = _modal(job, 0.0, 8, "0rpm") + _modal(job, args.speed_rpm, 8, f"{args.speed_rpm:g}rpm")
    more, c = _campbell(job, _speeds(0.0, args.max_rpm, 200, "run"), 8, (1.0,))
    lines += more
    if c.interrupted:  # the rest of the job is not started
        job.finish(lines)
        return say_kept(args.command, c.message, job.summary["files"])
    if np.any(job.assembly.F_unbalance):
        lines += _unbalance(job, _speeds(min(100.0, args.max_rpm / 10), args.max_rpm, 400, "run"), _default_nodes(job.rotor, None), c)
    if job.rotor.seals:
        lines += _stability(job, _speeds(min(100.0, args.max_rpm / 10), args.max_rpm, 300, "run"))
    if args.t_end > 0 and (job.rotor.seals or any(isinstance(b, BallBearing) for b in job.rotor.bearings)):
        transient_args = argparse.Namespace(speed_rpm=args.speed_rpm, t_end=args.t_end, step=RUN_STEP, scheme="houbolt",
                                            alpha=0.0, start="equilibrium", output_every=1, newton_rtol=1e-8,
                                            ramp_to_rpm=None)
        more, tr = _transient(job, transient_args)
        lines += more
        if tr.status == "interrupted":
            job.finish(lines)
            return _transient_kept(job, tr)
    return job.finish(lines)


def _ratio(z, noise=1e-10):
    """A damping ratio for people: round-off of an undamped rotor shown as 0."""
    return f"{z:+.3e}" if abs(z) > noise else " 0        "


def add_continue(p):
    add_common(p)
    p.add_argument("--min-rpm", type=options.positive_speed_rpm, default=10000.0,
                   help="start speed of the continuation (rpm), default 10000")
    p.add_argument("--max-rpm", type=options.positive_speed_rpm, default=20000.0,
                   help="end speed (rpm, above or below --min-rpm), default 20000")
    p.add_argument("--node", type=options.nonnegative_int, default=None, help="node of the amplitude (default: the last disc's)")
    p.add_argument("--dof", choices=("v", "w"), default="v", help="coordinate of the amplitude (default v)")
    p.add_argument("--steps-per-cycle", type=options.positive_int, default=32,
                   help="collocation steps per cycle of the fastest excitation (default 32; check by doubling)")
    p.add_argument("--segments", type=options.positive_int, default=None,
                   help="shooting segments (default: one per revolution of the common period, at least 1)")
    p.add_argument("--step", type=options.positive_float, default=0.05,
                   help="largest continuation step, about a relative speed change (default 0.05)")
    p.add_argument("--max-points", type=options.points, default=100, help="most points on the branch (default 100)")
    p.add_argument("--method", choices=("shooting", "hb"), default="shooting",
                   help="shooting (default) or harmonic balance with Hill stability; its folds are confirmed by shooting")
    p.add_argument("--harmonics", type=options.positive_int, default=None,
                   help="harmonic balance: harmonics of the common period's frequency (default 16 per cycle of the fastest excitation)")
    p.add_argument("--samples", type=options.positive_int, default=None,
                   help="harmonic balance: AFT time samples per period (default: 16 per fastest cycle, at least 4H+1, "
                        "a power of 2; given: at least 2H+1)")
    p.add_argument("--condensed", action="store_true",
                   help="harmonic balance: unknowns on the bearing and seal coordinates only (the shaft solved exactly "
                        "by its receptances), stability from the monodromy along each orbit instead of Hill's method")
    p.set_defaults(check_options=check_continue)


def check_continue(args):
    """continue: two different speeds; the harmonic balance's options only with --method hb, samples >= 2H + 1."""
    if args.min_rpm == args.max_rpm:
        raise OptionError(f"--min-rpm {args.min_rpm:g} and --max-rpm {args.max_rpm:g}: allowed are two different speeds")
    if args.method != "hb":
        given = [f for f, v in (("--harmonics", args.harmonics), ("--samples", args.samples), ("--condensed", args.condensed or None))
                 if v is not None]
        if given:
            raise OptionError(f"{', '.join(given)}: options of the harmonic balance; allowed with --method hb only")
    if args.harmonics is not None and args.samples is not None and args.samples < 2 * args.harmonics + 1:
        raise OptionError(f"--samples {args.samples} for --harmonics {args.harmonics}: allowed at least 2H + 1 = "
                          f"{2 * args.harmonics + 1}")


def add_whirl(p):
    add_common(p)
    p.add_argument("--min-rpm", type=options.positive_speed_rpm, default=None,
                   help="start speed (rpm), past the Hopf point of the seal whirl (default: 1.04 × that speed)")
    p.add_argument("--max-rpm", type=options.positive_speed_rpm, default=15000.0, help="end speed (rpm), default 15000")
    p.add_argument("--harmonics", type=options.positive_int, default=5,
                   help="harmonics of the whirl frequency (default 5; check by raising it)")
    p.add_argument("--amplitude", type=options.positive_float, default=1e-5,
                   help="amplitude (m) of the critical mode in the start guess, default 1e-5")
    p.add_argument("--step", type=options.positive_float, default=60.0,
                   help="largest continuation step in speed (rad/s), default 60")
    p.add_argument("--max-points", type=options.points, default=40, help="most points on the branch (default 40)")
    p.add_argument("--node", type=options.nonnegative_int, default=None, help="node of the amplitude (default: the first seal's)")
    p.add_argument("--bearings", choices=("averaged", "linear"), default="averaged",
                   help="ball bearings: Hertz force averaged over a ball pass (default) or their linear stiffness")
    p.set_defaults(check_options=check_whirl)


def check_whirl(args):
    """whirl: --min-rpm, if given, below --max-rpm."""
    options.ordered(args, "min_rpm", "max_rpm", strict=True)


class _PointReport:
    """Progress of a continuation on stderr: point, speed, step, elapsed time."""

    def __init__(self, what):
        import time

        self.what, self.clock = what, time.perf_counter
        self.start = self.clock()

    def __call__(self, i, speed, h):
        print(f"{self.what}: point {i} at {speed * RPM_PER_RAD_S:.1f} rpm (step {h:.3g}), {self.clock() - self.start:.1f} s elapsed",
              file=sys.stderr, flush=True)


def continue_command(args):
    """Periodic orbits of the forced rotor continued in speed by shooting, with Floquet stability per point."""
    import math

    from rotorgen.runtime.nonlinear import rotor_periodic as rp
    from rotorgen.runtime.nonlinear.measure import measure

    job = Job(args)
    node = node_option(job.rotor, args.node, job.rotor.discs[-1].node if job.rotor.discs else 0)
    common = rp.common_period(job.rotor)
    segments = args.segments or max(1, math.floor(common.revolutions))
    rf = rp.forced_system(job.system, steps_per_cycle=args.steps_per_cycle, n_segments=segments)
    lo, hi = args.min_rpm / RPM_PER_RAD_S, args.max_rpm / RPM_PER_RAD_S
    print(f"continue: common period {common.revolutions} revolution(s), {rf.n_steps} steps, {segments} segment(s); "
          f"transient start and shooting at {args.min_rpm:g} rpm", file=sys.stderr, flush=True)
    start = rp.periodic_orbit(rf, lo)
    if args.method == "hb":
        return _continue_hb(args, job, rf, start, node, common)
    branch = rf.continue_branch((lo, hi), start=start, h0=min(0.02, args.step), h_max=args.step,
                                max_points=args.max_points, progress=_PointReport("continue"))
    amp = measure(rf, branch, node, args.dof)
    rp.save_branch(rf, branch, job.file("continuation.nc"), amp)
    rp.save_orbit(rf, start, job.file("orbit_start.nc"))
    job.plot("branch.png", "branch_plot", branch, amp, module="plots_continuation")
    job.plot("floquet_start.png", "floquet_plot", start, module="plots_continuation",
             title=f"Floquet multipliers at {args.min_rpm:g} rpm, max |μ| = {abs(start.multipliers[0]):.6f}")
    last = rp.orbit_at(rf, branch, len(branch.lam) - 1)
    job.plot("floquet_end.png", "floquet_plot", last, module="plots_continuation",
             title=f"Floquet multipliers at {branch.lam[-1] * RPM_PER_RAD_S:.0f} rpm, max |μ| = {abs(last.multipliers[0]):.6f}")
    points = [{"speed_rpm": float(s * RPM_PER_RAD_S), "stable": bool(st), "max_multiplier_modulus": float(abs(mu[0])),
               "amplitude_m": float(a)} for s, st, mu, a in zip(branch.lam, branch.stable, branch.spectrum, amp.values)]
    job.summary["continue"] = {
        "node": node, "dof": args.dof, "amplitude": amp.label, "status": branch.status, "message": branch.message,
        "interrupted": branch.interrupted, "period_revolutions": str(common.revolutions), "common_period": common.note,
        "integrator": rf.shooting.description,
        "nonsmooth": branch.nonsmooth, "start_diagnostic": start.diagnostic, "points": points,
        "special": [{"kind": s.kind, "speed_rpm": float(s.lam * RPM_PER_RAD_S)} for s in branch.special],
    }
    lines = [f"periodic orbits continued in speed, {args.min_rpm:g} to {args.max_rpm:g} rpm: {branch.status} ({branch.message})",
             f"  period {common.revolutions} revolution(s); {rf.shooting.description}; Hertz term: {branch.nonsmooth}",
             f"  start: residual {start.residual:.1e}, Liouville diagnostic {start.diagnostic:.1e}"]
    lines += [f"  {p['speed_rpm']:9.1f} rpm  max |mu| {p['max_multiplier_modulus']:.6f}  {'stable  ' if p['stable'] else 'unstable'}  "
              f"{amp.label} {p['amplitude_m'] * 1e6:.3f} um" for p in points]
    lines += [f"  {s.kind} at {s.lam * RPM_PER_RAD_S:.1f} rpm" for s in branch.special]
    job.finish(lines)
    if branch.interrupted:
        return _kept(job, branch.interrupted_by, branch.lam[-1], len(branch.lam))
    return 0 if branch.status == "completed" else 1


def whirl_command(args):
    """The seal-whirl limit cycles of the balanced rotor past the Hopf point of its equilibrium, continued in speed by
    the condensed harmonic balance, with Floquet stability per point (whirl.autonomous_hb)."""
    from dataclasses import replace

    from rotorgen.runtime.nonlinear import equilibria, whirl
    from rotorgen.runtime.nonlinear import rotor_hb as rh
    from rotorgen.runtime.nonlinear.measure import measure
    from rotorgen.runtime.errors import ConvergenceError
    from rotorgen.runtime.system.system import System

    job = Job(args)
    system = System(replace(job.rotor, unbalances=()))
    if not system.rotor.seals:
        raise ModelError("whirl: the rotor has no seal; the whirl cycles start at a Hopf point of a seal's cross-coupling")
    node = node_option(system.rotor, args.node, system.rotor.seals[0].node)
    top = args.max_rpm / RPM_PER_RAD_S
    rc = whirl.autonomous_hb(system, args.harmonics, args.bearings)
    eq = equilibria.equilibria(rc.auto, np.linspace(500 / RPM_PER_RAD_S, top, 40), equilibria.linear_guess(system))
    hopf = [h for h in eq.hopf if h.unstable_above]
    if not hopf:
        raise ModelError(f"whirl: the equilibrium has no Hopf point below --max-rpm {args.max_rpm:g} (stable throughout, "
                         "or unstable from the start); allowed: a speed range with one")
    start_speed = args.min_rpm / RPM_PER_RAD_S if args.min_rpm is not None else 1.04 * hopf[0].speed
    if not hopf[0].speed < start_speed < top:
        raise ModelError(f"whirl: --min-rpm {start_speed * RPM_PER_RAD_S:g} must lie between the Hopf point "
                         f"({hopf[0].speed * RPM_PER_RAD_S:.0f} rpm) and --max-rpm {args.max_rpm:g}")
    print(f"whirl: Hopf point at {hopf[0].speed * RPM_PER_RAD_S:.1f} rpm ({hopf[0].frequency_hz:.3f} Hz, {hopf[0].whirl}); "
          f"cycle at {start_speed * RPM_PER_RAD_S:.0f} rpm, H = {args.harmonics}, {rc.cycles.N} unknowns", file=sys.stderr, flush=True)
    try:
        start = whirl.whirl_cycle(rc, start_speed, args.amplitude)
    except ConvergenceError as exc:
        raise ConvergenceError(f"no whirl cycle found at {start_speed * RPM_PER_RAD_S:.0f} rpm from the critical mode at "
                               f"--amplitude {args.amplitude:g} m ({exc}); try another --amplitude or --min-rpm") from exc
    branch = rc.cycles.continue_branch(start, top, h0=min(5.0, args.step), h_max=args.step, max_points=args.max_points,
                                       progress=_PointReport("whirl"))
    amp = measure(rc, branch, node)
    sp = branch.special
    rh.save_cycles(rc, branch, job.file("whirl.nc"), amp, {"hopf_speed_rad_s": hopf[0].speed})
    job.plot("whirl.png", "branch_plot", branch, amp, module="plots_continuation",
             title=f"seal-whirl limit cycles, H = {args.harmonics} (Hopf point {hopf[0].speed * RPM_PER_RAD_S:,.0f} rpm)")
    points = [{"speed_rpm": float(p * RPM_PER_RAD_S), "whirl_frequency_hz": float(u[-1] / (2 * np.pi)), "stable": bool(st),
               "max_multiplier_modulus": float(np.abs(mu).max()), "amplitude_m": float(a)}
              for p, u, st, mu, a in zip(branch.lam, branch.u, branch.stable, branch.spectrum, amp.values)]
    job.summary["whirl"] = {
        "hopf_speed_rpm": hopf[0].speed * RPM_PER_RAD_S, "hopf_frequency_hz": hopf[0].frequency_hz, "whirl": hopf[0].whirl,
        "harmonics": args.harmonics, "bearings": args.bearings, "node": node, "amplitude": amp.label,
        "status": branch.status, "message": branch.message, "interrupted": branch.interrupted, "nonsmooth": branch.nonsmooth,
        "start": {"trivial_multiplier_error": start.trivial_error, "liouville_error": start.liouville_error,
                  "lawson_steps": start.steps},
        "points": points, "special": [{"kind": s.kind, "speed_rpm": float(s.lam * RPM_PER_RAD_S)} for s in sp],
    }
    lines = [f"seal-whirl limit cycles (condensed harmonic balance, H = {args.harmonics}) from {start_speed * RPM_PER_RAD_S:.0f} to "
             f"{args.max_rpm:g} rpm: {branch.status} ({branch.message})",
             f"  Hopf point of the equilibrium {hopf[0].speed * RPM_PER_RAD_S:.1f} rpm, {hopf[0].frequency_hz:.3f} Hz, "
             f"{hopf[0].whirl}; {branch.nonsmooth}",
             f"  start: trivial multiplier {start.trivial_error:.1e} from 1, Liouville {start.liouville_error:.1e}"]
    lines += [f"  {p['speed_rpm']:9.1f} rpm  {p['whirl_frequency_hz']:8.3f} Hz  max |mu| {p['max_multiplier_modulus']:.6f}  "
              f"{'stable  ' if p['stable'] else 'unstable'}  {amp.label} {p['amplitude_m'] * 1e6:.3f} um" for p in points]
    lines += [f"  {s.kind} at {s.lam * RPM_PER_RAD_S:.1f} rpm (not confirmed by shooting)" for s in sp]
    job.finish(lines)
    if branch.interrupted:
        return _kept(job, branch.interrupted_by, branch.lam[-1], len(branch.lam))
    return 0 if branch.status == "completed" else 1


def _kept(job, by, speed, points):
    """Say on stderr where an interrupted continuation stopped (``speed`` rad/s after ``points`` points) and which
    files keep them; the exit status of an interruption."""
    return say_kept(job.args.command, f"interrupted ({by}) at {speed * RPM_PER_RAD_S:,.0f} rpm after {points} points",
                    job.summary["files"])


def _continue_hb(args, job, rf, start, node, common):
    """``rotorgen continue --method hb``: the harmonic-balance branch, Hill stability (or, ``--condensed``, the
    monodromy along each orbit), folds confirmed by shooting."""
    from rotorgen.runtime.nonlinear import rotor_hb as rh
    from rotorgen.runtime.nonlinear.measure import measure

    fastest = max(c for _, c in common.cycles)
    H = args.harmonics or 16 * fastest
    rhb = rh.harmonic_balance(rf, H, args.samples, condensed=args.condensed)
    method = "harmonic balance, condensed onto the nonlinear coordinates" if args.condensed else "harmonic balance"
    stability = "monodromy" if args.condensed else "Hill"
    lo, hi = args.min_rpm / RPM_PER_RAD_S, args.max_rpm / RPM_PER_RAD_S
    print(f"continue: harmonic balance, H = {H}, {rhb.hb.n_time} samples per period, {rhb.hb.N} unknowns; "
          "folds are confirmed by shooting", file=sys.stderr, flush=True)
    branch = rhb.continue_branch((lo, hi), start=start, h0=min(0.02, args.step), h_max=args.step,
                                 max_points=args.max_points, confirm=rf, progress=_PointReport("continue (hb)"))
    amp = measure(rhb, branch, node, args.dof)
    rh.save_branch(rhb, branch, job.file("continuation_hb.nc"), amp)
    job.plot("branch_hb.png", "branch_plot", branch, amp, module="plots_continuation",
             title=f"harmonic balance, H = {H}: periodic orbits against speed ({branch.status})")
    points = [{"speed_rpm": float(s * RPM_PER_RAD_S), "stable": bool(st), "max_multiplier_modulus": float(mu), "amplitude_m": float(a)}
              for s, st, mu, a in zip(branch.lam, branch.stable, np.abs(branch.spectrum[:, 0]), amp.values)]
    folds = [{"hb_speed_rpm": c.hb_speed * RPM_PER_RAD_S, "confirmed": bool(c.confirmed), "message": c.message,
              "shooting_speed_rpm": None if c.shooting_speed is None else c.shooting_speed * RPM_PER_RAD_S} for c in branch.checks]
    special = [s for s in branch.special if s.kind != "fold"]  # the folds are listed with their verdicts
    job.summary["continue"] = {
        "method": method, "stability": stability, "H": H, "n_time": rhb.hb.n_time, "unknowns": rhb.hb.N,
        "node": node, "dof": args.dof,
        "amplitude": amp.label, "status": branch.status, "message": branch.message, "interrupted": branch.interrupted,
        "period_revolutions": str(common.revolutions), "common_period": common.note, "nonsmooth": branch.nonsmooth,
        "points": points, "folds": folds,
        "special": [{"kind": s.kind, "speed_rpm": float(s.lam * RPM_PER_RAD_S)} for s in special],
    }
    lines = [f"{method} (H = {H}, {rhb.hb.n_time} samples, {rhb.hb.N} unknowns) continued in speed, {args.min_rpm:g} to "
             f"{args.max_rpm:g} rpm: {branch.status} ({branch.message})",
             f"  period {common.revolutions} revolution(s); Hertz term: {branch.nonsmooth}"]
    lines += [f"  {p['speed_rpm']:9.1f} rpm  max |mu| {p['max_multiplier_modulus']:.6f} ({stability})  "
              f"{'stable  ' if p['stable'] else 'unstable'}  {amp.label} {p['amplitude_m'] * 1e6:.3f} um" for p in points]
    lines += [f"  fold at {f['hb_speed_rpm']:.1f} rpm: {f['message']}" for f in folds]
    lines += [f"  {s.kind} at {s.lam * RPM_PER_RAD_S:.1f} rpm" for s in special]
    job.finish(lines)
    if branch.interrupted:
        return _kept(job, branch.interrupted_by, branch.lam[-1], len(branch.lam))
    return 0 if branch.status == "completed" else 1
