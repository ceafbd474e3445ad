"""Cost per converged point of continuing a periodic branch: rotorgen against AUTO-07p (issue 5).

System: a chain of N unit masses (N = 5, 10, 20: 10, 20, 40 states), fixed to a wall at mass 1 and free at mass N,
linked by equal springs scaled so that the first natural frequency is ω₁ = 1, with stiffness-proportional damping
C = 0.05 K (damping ratio 0.025 ω_j in mode j), a cubic spring γ x_N³ and the forcing F cos Ωt on the free end:

    M ẍ + C ẋ + K x + γ x_N³ e_N = F cos(Ωt) e_N,   M = I,   γ = 0.1 m₁,   F = 0.18 m₁,

with m₁ the modal mass of mode 1 normalised to a unit tip displacement, so that the one-mode approximation is NLvib's
Duffing oscillator x'' + 0.05 x' + x + 0.1 x³ = 0.18 cos Ωt (Krack & Gross 2019, ch. 4).  The branch in Ω over
[0.7, 2.0] has two folds (near 1.11 and 1.17-1.18) and an unstable middle part.  Nondimensional units.

Programs, each continuing the same branch from the same converged orbit at Ω = 0.7 until Ω passes 2.0:

* rotorgen, shooting (runtime/numerics/shooting.py): single shooting, Gauss-Legendre collocation (degree 4) with 20 fixed
  steps per period (SETTINGS), residual and Jacobian compiled to C, pseudo-arclength continuation with Broyden correctors and
  the Jacobian (hence the monodromy matrix and the Floquet multipliers) once per converged point; folds, branch
  points, PD and NS detected and folds located.
* AUTO-07p 0.9.2 (Debian package auto-07p), orthogonal collocation (NTST = 20, NCOL = 4, adaptive mesh IAD = 3),
  the forcing made autonomous with AUTO's oscillator x' = x + Ωy − x(x²+y²), y' = −Ωx + y − y(x²+y²) (demo frc;
  stable solution x = sin Ωt, y = cos Ωt, so cos Ωt = y), NDIM = 2N + 2; analytic Jacobian (JAC = 1), Floquet
  multipliers at every point (ISP = 2), folds located (ILP = 1); the start is the homotopy F: 0 → F from the
  analytic start of STPNT (not timed).  Run as its compiled executable, single-threaded (OMP_NUM_THREADS = 1),
  with the same Newton tolerance 1e-8 (EPSL = EPSU = 1e-8, rotorgen tol = 1e-8).
* rotorgen, harmonic balance condensed onto the nonlinear coordinate (runtime/numerics/hb_condensed.py, continue_branch),
  H = 9 harmonics, n_time = 55: 19 unknowns whatever N, the chain's linear part solved exactly by its modal
  receptances, Newton corrector; without stability, and with the Floquet multipliers of the monodromy along each
  orbit (Lawson RK4, 152 steps a period, and 304 as a check) and the fold, BP, PD and NS tests at every point.
* AUTO-07p also with ISP = 0 (no Floquet multipliers, no PD/NS/BP tests; folds still located, ILP = 1), the
  counterpart of harmonic balance without stability.
* With --full-hb: harmonic balance on all coordinates (runtime/numerics/harmonic_balance.py, Hill's method), once.

Cost per converged point = wall time of the continuation run / number of points on the branch (AUTO: rows of its
fort.7, located special points included; rotorgen: points of the Branch).  Excluded and reported separately:
AUTO's Fortran compile, rotorgen's CasADi build and C compile, the start orbits.  Median of --repeat runs, the
programs' runs interleaved (shooting, AUTO ISP = 2, AUTO ISP = 0, condensed HB without and with stability, in
each round) so that all see the same load of a shared machine.

Accuracy, at about a dozen of each program's own points: the reference orbit at the same Ω is rotorgen's shooting
with REF_STEPS = 800 collocation steps (error ~ (800/20)^-8 times the program's), sampled by scipy's DOP853 at
rtol = atol = 1e-12 from its z(0) (an independent integrator, which also checks its periodicity).  Errors:
"orbit", max over the program's own samples of |z − z_ref| / max |z_ref| (all states; AUTO's samples are its
stored collocation points, timed by the phase of its oscillator); "amplitude", |A − A_ref| / A_ref with
A = max_t |x_N(t)| of each program's own representation (rotorgen's and harmonic balance's uniform samples by
their trigonometric interpolant, AUTO's by its piecewise polynomials).  Folds are compared with the reference's,
located by continuing the reference through each fold.  Results and discussion: benchmarks/RESULTS_continuation.md.

Run (AUTO is not a dependency of rotorgen; install it for the benchmark only):

    apt-get install -y auto-07p gfortran            # Debian; or set AUTO_DIR to an AUTO-07p build
    /tmp/venv/bin/python benchmarks/continuation_vs_auto.py             # 10, 20, 40 states, about 25 min on 2 cores
    /tmp/venv/bin/python benchmarks/continuation_vs_auto.py 10 40 --repeat 5 --no-errors --no-hb   # timing only

Without AUTO the script says so, and how to install it, and times rotorgen alone.  It writes nothing but temporary
files (AUTO's work directory and rotorgen's compile cache, both under a temporary directory it removes).
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

# One thread everywhere, set before NumPy loads: the machine is shared, and AUTO is built with OpenMP (on a busy
# 2-core machine its default two threads made it 9x slower).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from rotorgen.runtime.numerics.shooting import ForcedSystem, Shooting, ShootingConvergenceError  # noqa: E402

OMEGA_RANGE = (0.7, 2.0)
ZETA_1, GAMMA_MODAL, FORCE_MODAL = 0.025, 0.1, 0.18  # NLvib's Duffing, in modal terms
TOL = 1e-8  # Newton tolerance of both programs
REF_STEPS = 800
INSTALL_HINT = ("AUTO-07p not found: install it with `apt-get install -y auto-07p gfortran` (Debian/Ubuntu), or set "
                "AUTO_DIR to an AUTO-07p build (with lib/*.o and cmds/cmds.make); timing rotorgen alone")


# -- the system ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Chain:
    """The forced Duffing chain: K, C (N, N); γ (cubic spring on x_N); F (force amplitude on mass N)."""

    N: int
    K: np.ndarray
    C: np.ndarray
    gamma: float
    force: float

    @property
    def states(self):
        return 2 * self.N


def chain(N):
    K = np.zeros((N, N))
    K[0, 0] = 1.0  # the wall spring
    for i in range(N - 1):
        K[i:i + 2, i:i + 2] += [[1.0, -1.0], [-1.0, 1.0]]
    w2, V = np.linalg.eigh(K)
    K = K / w2[0]  # ω₁ = 1
    phi = V[:, 0] / V[-1, 0]
    m1 = phi @ phi
    return Chain(N, K, 2 * ZETA_1 * K, GAMMA_MODAL * m1, FORCE_MODAL * m1)


def forced_system(ch):
    N = ch.N
    z, t, p = ca.SX.sym("z", 2 * N), ca.SX.sym("t"), ca.SX.sym("p", 1)
    x, v = z[:N], z[N:]
    e = np.zeros(N)
    e[-1] = 1.0
    acc = -ca.mtimes(ca.DM(ch.C), v) - ca.mtimes(ca.DM(ch.K), x) + ca.DM(e) * (ch.force * ca.cos(p[0] * t) - ch.gamma * x[-1] ** 3)
    f = ca.Function("duffing_chain", [z, t, p], [ca.vertcat(v, acc)], ["z", "t", "p"], ["zdot"])
    return ForcedSystem(f, (OMEGA_RANGE[0],), 0, parameter_names=("Omega",))


def rhs_numpy(ch, Omega):
    N = ch.N

    def rhs(t, z):
        x, v = z[:N], z[N:]
        a = -ch.C @ v - ch.K @ x
        a[-1] += ch.force * np.cos(Omega * t) - ch.gamma * x[-1] ** 3
        return np.concatenate([v, a])

    return rhs


# -- AUTO-07p -----------------------------------------------------------------------------------------------------


def _f(x):
    return ("%.17e" % float(x)).replace("e", "d")


def auto_equations(ch):
    """The AUTO equations file (Fortran 90): FUNC with its analytic Jacobian, STPNT at F = 0 (the homotopy start)."""
    N, n = ch.N, 2 * ch.N
    L = ["SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)", "  IMPLICIT NONE",
         "  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC", "  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)",
         "  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)", "  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)",
         "  DOUBLE PRECISION BET, S, X, Y, SS",
         "  BET = PAR(1)", "  S = PAR(2)", f"  X = U({n + 1})", f"  Y = U({n + 2})", "  SS = X*X + Y*Y"]
    L += [f"  F({i + 1}) = U({N + i + 1})" for i in range(N)]
    for i in range(N):
        terms = [f"({_f(-ch.K[i, j])})*U({j + 1})" for j in range(N) if ch.K[i, j]]
        terms += [f"({_f(-ch.C[i, j])})*U({N + j + 1})" for j in range(N) if ch.C[i, j]]
        if i == N - 1:
            terms += [f"({_f(-ch.gamma)})*U({N})**3", f"S*({_f(ch.force)})*Y"]
        L.append(f"  F({N + i + 1}) = " + " &\n      + ".join(terms))
    L += [f"  F({n + 1}) = X + BET*Y - X*SS", f"  F({n + 2}) = -BET*X + Y - Y*SS", "  IF (IJAC == 0) RETURN",
          "  DFDU = 0d0"]
    L += [f"  DFDU({i + 1},{N + i + 1}) = 1d0" for i in range(N)]
    for i in range(N):
        L += [f"  DFDU({N + i + 1},{j + 1}) = {_f(-ch.K[i, j])}" for j in range(N) if ch.K[i, j]]
        L += [f"  DFDU({N + i + 1},{N + j + 1}) = {_f(-ch.C[i, j])}" for j in range(N) if ch.C[i, j]]
    L += [f"  DFDU({n},{N}) = DFDU({n},{N}) - 3d0*({_f(ch.gamma)})*U({N})**2", f"  DFDU({n},{n + 2}) = S*({_f(ch.force)})",
          f"  DFDU({n + 1},{n + 1}) = 1d0 - SS - 2d0*X*X", f"  DFDU({n + 1},{n + 2}) = BET - 2d0*X*Y",
          f"  DFDU({n + 2},{n + 1}) = -BET - 2d0*X*Y", f"  DFDU({n + 2},{n + 2}) = 1d0 - SS - 2d0*Y*Y",
          "  IF (IJAC == 1) RETURN", "  DFDP(1:NDIM,1:2) = 0d0",
          f"  DFDP({n + 1},1) = Y", f"  DFDP({n + 2},1) = -X", f"  DFDP({n},2) = ({_f(ch.force)})*Y",
          "END SUBROUTINE FUNC",
          "SUBROUTINE STPNT(NDIM,U,PAR,T)", "  IMPLICIT NONE", "  INTEGER, INTENT(IN) :: NDIM",
          "  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)", "  DOUBLE PRECISION, INTENT(IN) :: T",
          "  DOUBLE PRECISION TPI", "  TPI = 8d0*DATAN(1d0)",
          f"  PAR(1) = {_f(OMEGA_RANGE[0])}", "  PAR(2) = 0d0", "  PAR(11) = TPI/PAR(1)", "  U = 0d0",
          f"  U({n + 1}) = DSIN(TPI*T)", f"  U({n + 2}) = DCOS(TPI*T)", "END SUBROUTINE STPNT"]
    L += [f"SUBROUTINE {s}\nEND SUBROUTINE {s}" for s in ("BCND", "ICND", "FOPT", "PVLS")]
    return "\n".join(L) + "\n"


def find_auto():
    """AUTO_DIR (or the Debian package's /usr/lib/auto-07p) if it holds AUTO's objects and a Fortran compiler exists."""
    d = Path(os.environ.get("AUTO_DIR", "/usr/lib/auto-07p"))
    if not (d / "cmds" / "cmds.make").exists() or not list((d / "lib").glob("*.o")):
        return None
    return d if shutil.which("gfortran") or shutil.which("f95") else None


@dataclass
class AutoSolution:
    """One stored solution of fort.8: t (NTPL,) scaled time in [0, 1]; U (NTPL, NDIM); par (NPAR,); label, kind;
    point, its number on the branch (PT)."""

    t: np.ndarray
    U: np.ndarray
    par: np.ndarray
    label: int
    kind: int
    point: int = 0


class Auto:
    """AUTO-07p run as its own executable in a work directory (what its `auto` CLI does, without the CLI)."""

    def __init__(self, auto_dir, work, ch):
        self.dir, self.work, self.ch = Path(auto_dir), Path(work), ch
        self.work.mkdir(parents=True, exist_ok=True)
        (self.work / "chain.f90").write_text(auto_equations(ch))
        make = {}
        for line in (self.dir / "cmds" / "cmds.make").read_text().splitlines():
            words = line.split()
            if len(words) >= 2 and words[1] == "=" and words[0] in ("FC", "FFLAGS", "OPT"):
                make[words[0]] = " ".join(words[2:]).replace("$(AUTO_DIR)", str(self.dir))
        fc = (make.get("FC") or "gfortran").split()
        flags = (make.get("FFLAGS", "") + " " + make.get("OPT", "")).split()
        flags = [f for f in flags if not f.startswith("-ffile-prefix-map")]
        t0 = time.perf_counter()
        subprocess.run(fc + flags + ["-c", "chain.f90", "-o", "chain.o"], cwd=self.work, check=True, capture_output=True)
        subprocess.run(fc + flags + ["chain.o", "-o", "chain.exe"] + sorted(str(p) for p in (self.dir / "lib").glob("*.o")),
                       cwd=self.work, check=True, capture_output=True)
        self.compile_seconds = time.perf_counter() - t0

    def run(self, constants, restart=None):
        """Run with the constants (dict, AUTO's c-file syntax) from the solutions file ``restart`` (or STPNT).
        Returns (wall seconds, fort.7 rows, fort.8 text)."""
        text = "\n".join(f"{k} = {v!r}" for k, v in constants.items()) + "\n"
        (self.work / "fort.2").write_text(text)
        for name in ("fort.3", "fort.7", "fort.8", "fort.9"):
            (self.work / name).unlink(missing_ok=True)
        if restart is not None:
            (self.work / "fort.3").write_text(restart)
        t0 = time.perf_counter()
        out = subprocess.run([str(self.work / "chain.exe")], cwd=self.work, stdin=subprocess.DEVNULL,
                             capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
        wall = time.perf_counter() - t0
        if out.returncode != 0:
            raise RuntimeError(f"AUTO failed ({out.returncode}): {out.stdout[-2000:]} {out.stderr[-2000:]}")
        rows = [r.split() for r in (self.work / "fort.7").read_text().splitlines()]
        rows = [r for r in rows if r and r[0] != "0"]
        fort9 = self.work / "fort.9"
        self.fort9 = fort9.read_text() if fort9.exists() else ""
        return wall, rows, (self.work / "fort.8").read_text()

    def base(self):
        return dict(NDIM=self.ch.states + 2, IPS=2, NCOL=4, IAD=3, JAC=1, ISP=2, NBC=0, NINT=0, EPSL=TOL, EPSU=TOL,
                    EPSS=1e-6, ITMX=8, ITNW=7, NWTN=3, NPR=100000, IPLT=self.ch.N)

    def homotopy(self, ntst):
        """F: 0 → F at Ω = 0.7 (ICP = [2, 11]); returns the fort.8 text holding the end point, label 2."""
        c = dict(self.base(), IRS=0, ILP=0, ICP=[2, 11], NTST=ntst, NMX=100, DS=0.1, DSMIN=1e-4, DSMAX=0.5,
                 UZSTOP={2: 1.0})
        wall, rows, s = self.run(c)
        return wall, s

    def continuation(self, start, ntst, dsmax, npr=100000, isp=2):
        """The branch in Ω from ``start``; ``isp`` AUTO's ISP: 2 Floquet multipliers and bifurcation tests at every
        point, 0 neither (folds are still located, ILP = 1)."""
        c = dict(self.base(), IRS=2, ILP=1, ICP=[1, 11], NTST=ntst, NMX=5000, DS=0.01, DSMIN=1e-6, DSMAX=dsmax,
                 UZSTOP={1: OMEGA_RANGE[1]}, NPR=npr, ISP=isp)
        return self.run(c, start)


def parse_fort8(text):
    """The solutions of a fort.8 file (AUTO-07p manual, ch. 'Output files': one header line of integers, then NROWPR
    rows; the first NTPL·(NDIM+1) numbers are (t, U), the last NPAR the parameters)."""
    lines, out, i = text.splitlines(), [], 0
    while i < len(lines):
        h = [int(v) for v in lines[i].split()]
        ntpl, nar, nrow, npar = h[6], h[7], h[8], h[11]
        vals = np.array(" ".join(lines[i + 1:i + 1 + nrow]).replace("D", "E").split(), float)
        tab = vals[:ntpl * nar].reshape(ntpl, nar)
        out.append(AutoSolution(tab[:, 0], tab[:, 1:], vals[-npar:], h[3], h[2], abs(h[1])))
        i += 1 + nrow
    return out


# -- reference and errors -----------------------------------------------------------------------------------------


def amplitude_uniform(x):
    """max |x(t)| over a period of the trigonometric interpolant of samples x at t_j = jT/m, j < m (spectrally
    accurate for a smooth periodic x): the largest of 64 m resampled values, refined by Newton on the derivative."""
    x = np.asarray(x, float)
    m = len(x)
    c = np.fft.rfft(x) / m
    c = c[: (m - 1) // 2 + 1]  # drop the Nyquist term of an even m (of the order of the truncation error)
    k = np.arange(len(c))
    fine = np.fft.irfft(np.concatenate([c, np.zeros(32 * m)]) * 64 * m, n=64 * m)
    best = 0.0
    for sign in (1.0, -1.0):
        tau = 2 * np.pi * np.argmax(sign * fine) / (64 * m)
        for _ in range(8):
            e = np.exp(1j * k * tau)
            d1 = 2 * np.real(np.sum(1j * k * c * e))
            d2 = 2 * np.real(np.sum(-(k**2) * c * e))
            if d2 == 0:
                break
            tau -= d1 / d2
        value = c[0].real + 2 * np.real(np.sum(c[1:] * np.exp(1j * k[1:] * tau)))
        best = max(best, sign * value)
    return float(best)


def amplitude_piecewise(x, ncol):
    """max |x| of AUTO's piecewise polynomial: on each mesh interval, the degree-ncol polynomial through its ncol + 1
    equally spaced stored points (AUTO's representation of the collocation solution)."""
    best = 0.0
    for j in range(0, len(x) - 1, ncol):
        s = np.linspace(0.0, 1.0, ncol + 1)
        c = np.polyfit(s, x[j:j + ncol + 1], ncol)
        r = np.roots(np.polyder(c))
        cand = np.concatenate([[0.0, 1.0], r[(np.abs(r.imag) < 1e-12) & (r.real >= 0) & (r.real <= 1)].real])
        best = max(best, float(np.max(np.abs(np.polyval(c, cand)))))
    return best


class Reference:
    """Periodic orbits of the chain with REF_STEPS collocation steps, sampled by DOP853 (rtol = atol = 1e-12)."""

    def __init__(self, ch):
        self.ch = ch
        self.shooting = Shooting(forced_system(ch), n_steps=REF_STEPS)

    def z0(self, Omega, guess):
        return self.shooting.solve(guess, (Omega,), tol=1e-11).z0

    def sample(self, Omega, z0, t):
        """z at the times t in [0, T] (any order), integrated from z0 at t = 0; and the periodicity |z(T) − z0|."""
        T = 2 * np.pi / Omega
        order = np.argsort(t)
        grid = np.concatenate([np.asarray(t, float)[order], [T]])
        sol = solve_ivp(rhs_numpy(self.ch, Omega), (0.0, T), z0, method="DOP853", rtol=1e-12, atol=1e-12,
                        t_eval=np.clip(grid, 0.0, T))
        Z = np.empty((len(t), len(z0)))
        Z[order] = sol.y[:, :-1].T
        return Z, float(np.max(np.abs(sol.y[:, -1] - z0)))

    def transport(self, Omega, t0, z):
        """z at t = T (one period's phase 0) from z at t0 ∈ [0, T): the guess for an orbit given at another phase."""
        T = 2 * np.pi / Omega
        sol = solve_ivp(rhs_numpy(self.ch, Omega), (t0, T), z, method="DOP853", rtol=1e-12, atol=1e-12)
        return sol.y[:, -1]

    def errors(self, Omega, t, Z, A):
        """(orbit error, amplitude error, periodicity of the reference) of a program's samples Z (m, n) at times
        t (m,) and its amplitude A = max |x_N|; None where the reference does not converge (at a fold)."""
        try:
            z0 = self.z0(Omega, self._guess(Omega, t, Z))
        except ShootingConvergenceError:
            return None
        Zr, periodicity = self.sample(Omega, z0, t)
        T = 2 * np.pi / Omega
        A_ref = amplitude_uniform(self.sample(Omega, z0, np.linspace(0, T, 513)[:-1])[0][:, self.ch.N - 1])
        return float(np.max(np.abs(Z - Zr)) / np.max(np.abs(Zr))), abs(A - A_ref) / A_ref, periodicity

    def _guess(self, Omega, t, Z):
        k = int(np.argmin(t))
        return Z[k] if t[k] == 0 else self.transport(Omega, t[k], Z[k])


def subset(n_points, count=12):
    return sorted(set(np.linspace(0, n_points - 1, count).round().astype(int).tolist()))


# -- the runs -----------------------------------------------------------------------------------------------------


class Counting:
    """A ZeroProblem whose Jacobian and residual evaluations are counted."""

    def __init__(self, problem):
        self.counts = {"jacobian": 0, "residual": 0}

        def evaluate(u, lam):
            self.counts["jacobian"] += 1
            return problem.evaluate(u, lam)

        def residual(u, lam):
            self.counts["residual"] += 1
            return problem.residual(u, lam)

        self.problem = replace(problem, evaluate=evaluate, residual=residual if problem.residual else None)


class ShootingRun:
    """rotorgen's shooting continuation, built (and compiled) once; ``once()`` times one continuation.  ``shooting``
    the Shooting class (another version's, for benchmarks/compile_latency.py); ``compile_cpu`` the compiler's CPU
    seconds (its child processes'), which the load of a shared machine inflates less than the wall time."""

    def __init__(self, ch, steps, h_max, shooting=Shooting):
        cpu, t0 = _children_cpu(), time.perf_counter()
        self.shooting = shooting(forced_system(ch), n_steps=steps, compile=True)
        self.build = time.perf_counter() - t0 - self.shooting.compile_seconds
        self.compile, self.compile_cpu = self.shooting.compile_seconds, _children_cpu() - cpu
        self.start = self.shooting.solve(np.zeros(ch.states), (OMEGA_RANGE[0],), tol=1e-12)
        self.h_max, self.walls = h_max, []

    def once(self):
        c = Counting(self.shooting.zero_problem("Omega"))
        t0 = time.perf_counter()
        self.branch = c.problem.continue_branch(self.start.z0, OMEGA_RANGE[0], lam_range=OMEGA_RANGE, h0=0.01,
                                                h_max=self.h_max, tol=TOL)
        self.walls.append(time.perf_counter() - t0)
        self.counts, self.points = c.counts, len(self.branch.lam)
        self.folds = sorted(f.lam for f in self.branch.points_of("fold"))

    @property
    def wall(self):
        return statistics.median(self.walls)


def _children_cpu():
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


class AutoRun:
    """AUTO-07p's continuation from its homotopy's end point; ``once()`` times one run of the executable."""

    def __init__(self, auto, ntst, dsmax, isp=2):
        self.auto, self.ntst, self.dsmax, self.isp, self.walls = auto, ntst, dsmax, isp, []
        self.compile = auto.compile_seconds
        _, self.start = auto.homotopy(ntst)

    def once(self):
        wall, rows, _ = self.auto.continuation(self.start, self.ntst, self.dsmax, isp=self.isp)
        self.walls.append(wall)
        self.points, self.end = len(rows), float(rows[-1][4])
        self.folds = sorted(float(r[4]) for r in rows if r[2] == "5")  # TY 5: a fold (LP) of periodic orbits

    def solutions(self):
        """The same run again, storing about a dozen of its points (not timed)."""
        _, _, s8 = self.auto.continuation(self.start, self.ntst, self.dsmax, npr=max(1, self.points // 12), isp=self.isp)
        return parse_fort8(s8)

    @property
    def wall(self):
        return statistics.median(self.walls)


class HBRun:
    """rotorgen's harmonic-balance continuation, without and with stability; ``once()`` times one run of each.

    ``condensed``: runtime/numerics/hb_condensed.py (unknowns on the nonlinear coordinate only, Floquet multipliers from the
    monodromy along the orbit); else runtime/numerics/harmonic_balance.py on all coordinates (Hill's method)."""

    def __init__(self, ch, H, ds_max, condensed=True, floquet_steps=None):
        from rotorgen.runtime.numerics.harmonic_balance import HarmonicBalance
        from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance

        q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
        f_nl = ca.Function("cubic", [q], [ch.gamma * q**3], ["q"], ["f"])
        e = np.zeros(ch.N)
        e[-1] = ch.force
        f_ex = ca.Function("forcing", [t, w], [ca.DM(e) * ca.cos(w * t)], ["t", "omega"], ["f"])
        t0 = time.perf_counter()
        extra = dict(floquet_steps=floquet_steps) if condensed else {}
        kind = CondensedHarmonicBalance if condensed else HarmonicBalance
        self.hb = kind(np.eye(ch.N), ch.C, ch.K, H, f_nl=f_nl, f_ex=f_ex, nl_dofs=[ch.N - 1], **extra)
        self.build, self.ds_max = time.perf_counter() - t0, ds_max
        self.out = {False: dict(walls=[]), True: dict(walls=[])}

    def once(self, stabilities=(False, True)):
        for stability in stabilities:
            r = self.out[stability]
            if "error" in r:
                continue
            try:
                t0 = time.perf_counter()
                br = self.hb.continue_branch(OMEGA_RANGE, h0=0.01, h_max=self.ds_max, stability=stability, tol=TOL)
                r["walls"].append(time.perf_counter() - t0)
            except Exception as e:  # noqa: BLE001 - the benchmark reports a failing variant and goes on
                self.out[stability] = dict(error=f"{type(e).__name__}: {str(e)[:300]}")
                continue
            r.update(branch=br, wall=statistics.median(r["walls"]), points=len(br.lam),
                     folds=sorted(f.lam for f in br.points_of("fold")))

    def result(self):
        return dict(self.out, build=self.build, hb=self.hb)


# Points this close (in Ω) to a fold of the reference are left out of the multiplier errors: there a multiplier
# moves as √(Ω_fold − Ω), so the orbit's own error (~1e-6) is amplified (AUTO's worst, 3.5e-3 at 40 states, was
# a point 3.7e-4 from the upper fold).
FOLD_GUARD = 5e-3


def _near_fold(Omega, folds):
    return any(abs(Omega - f) < FOLD_GUARD for f in folds)


def multiplier_errors(ref, hb, br, folds=(), count=8):
    """Largest |μ − μ_ref| over about ``count`` points of a branch of ``hb`` with multipliers (none within FOLD_GUARD of
    ``folds``), the reference's from its monodromy (REF_STEPS collocation steps, tol 1e-11); the multipliers
    matched one to one (Hungarian)."""
    from scipy.optimize import linear_sum_assignment

    worst = 0.0
    for i in subset(len(br.lam), count):
        Omega = float(br.lam[i])
        if _near_fold(Omega, folds):
            continue
        s = hb_solution(hb, br, i)
        try:
            o = ref.shooting.solve(np.concatenate([s.q(0.0)[:, 0], s.q(0.0, 1)[:, 0]]), (Omega,), tol=1e-11)
        except ShootingConvergenceError:
            continue
        mu = np.linalg.eigvals(o.monodromy)
        D = np.abs(br.spectrum[i][:, None] - mu[None, :])
        r, c = linear_sum_assignment(D)
        worst = max(worst, float(D[r, c].max()))
    return worst


def errors_shooting(ref, run, steps):
    sh, br = run.shooting, run.branch
    rows = []
    for i in subset(len(br.lam)):
        Omega = float(br.lam[i])
        o = sh.orbit(br.u[i], (Omega,), n_samples=steps + 1)  # the step ends: rotorgen's own solution, no resampling
        rows.append(ref.errors(Omega, o.t[:-1], o.z[:-1], amplitude_uniform(o.z[:-1, ref.ch.N - 1])))
    return rows


def auto_multipliers(fort9):
    """{point number: complex multipliers} from AUTO's fort.9 ("BR PT Multiplier i Re Im Abs. Val." lines, printed
    to 6 significant digits)."""
    out = {}
    for line in fort9.splitlines():
        w = line.split()
        if len(w) >= 6 and w[2] == "Multiplier" and w[3] != "s:":
            try:
                out.setdefault(abs(int(w[1])), []).append(complex(float(w[4]), float(w[5])))
            except ValueError:
                continue
    return {k: np.array(v) for k, v in out.items()}


def auto_multiplier_errors(ref, run, N, folds=()):
    """Largest error of AUTO's multipliers (ISP = 2) at its stored points, against the reference's monodromy at the
    same Ω: each of the chain's 2N reference multipliers matched to one of AUTO's 2N + 2 (two are its forcing
    oscillator's), one to one (Hungarian); points within FOLD_GUARD of ``folds`` left out."""
    from scipy.optimize import linear_sum_assignment

    sols = run.solutions()
    mult = auto_multipliers(run.auto.fort9)
    worst = 0.0
    for s in sols:
        if s.kind == 5 or s.point not in mult or _near_fold(float(s.par[0]), folds):
            continue
        Omega = float(s.par[0])
        theta = np.mod(np.arctan2(s.U[:, 2 * N], s.U[:, 2 * N + 1]), 2 * np.pi)
        k = int(np.argmin(theta))
        guess = s.U[k, :2 * N] if theta[k] == 0 else ref.transport(Omega, theta[k] / Omega, s.U[k, :2 * N])
        try:
            o = ref.shooting.solve(guess, (Omega,), tol=1e-11)
        except ShootingConvergenceError:
            continue
        mu = np.linalg.eigvals(o.monodromy)
        D = np.abs(mu[:, None] - mult[s.point][None, :])
        r, c = linear_sum_assignment(D)
        worst = max(worst, float(D[r, c].max()))
    return worst


def errors_auto(ref, run, N):
    rows = []
    for s in run.solutions():
        if s.kind == 5:  # a located fold: no orbit at fixed Ω to compare with
            continue
        Omega = float(s.par[0])
        theta = np.mod(np.arctan2(s.U[:, 2 * N], s.U[:, 2 * N + 1]), 2 * np.pi)  # x = sin Ωt, y = cos Ωt
        keep = slice(0, len(theta) - 1)  # t = 1 repeats t = 0
        rows.append(ref.errors(Omega, theta[keep] / Omega, s.U[keep, :2 * N], amplitude_piecewise(s.U[:, N - 1], 4)))
    return rows


def hb_solution(hb, br, i):
    """The HBSolution (every coordinate) at point ``i`` of a branch of ``hb``, as the branch's post-processing gives its
    coefficients."""
    from rotorgen.runtime.numerics.fourier import HBSolution, harmonic_amplitudes

    C = hb.coefficients_along(br.u[i:i + 1], br.lam[i:i + 1])[0]
    return HBSolution(float(br.lam[i]), hb.H, hb.n_time, C, harmonic_amplitudes(C), 0.0, 0)


def errors_hb(ref, hb, br, N):
    rows = []
    for i in subset(len(br.lam)):
        Omega = float(br.lam[i])
        s = hb_solution(hb, br, i)
        t = np.linspace(0, s.period, 129)[:-1]
        rows.append(ref.errors(Omega, t, np.vstack([s.q(t), s.q(t, 1)]).T, amplitude_uniform(s.q(t)[N - 1])))
    return rows


def reference_folds(ref, run):
    """The folds of the reference, continued through from the shooting branch's point before each fold."""
    br, out = run.branch, []
    for f in br.points_of("fold"):
        i, h = f.after, br.step[f.after + 1]
        near = ref.shooting.zero_problem("Omega").continue_branch(br.u[i], br.lam[i], tangent=br.tangent[i], h0=h,
                                                                  h_max=h, max_points=3, tol=1e-12, detect=("fold",))
        out += [g.lam for g in near.points_of("fold")]
    return sorted(out)


def summary(rows):
    """The largest errors over the points checked, and how many points were checked (and skipped at folds)."""
    a = np.array([r for r in rows if r is not None])
    return dict(orbit=float(np.max(a[:, 0])), amplitude=float(np.max(a[:, 1])), periodicity=float(np.max(a[:, 2])),
                points=len(a), skipped=sum(r is None for r in rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("states", nargs="*", type=int, default=[10, 20, 40])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=None, help="rotorgen collocation steps per period (default by size)")
    ap.add_argument("--ntst", type=int, default=None, help="AUTO's NTST (default by size)")
    ap.add_argument("--h-max", type=float, default=None, help="rotorgen's largest continuation step")
    ap.add_argument("--dsmax", type=float, default=None, help="AUTO's DSMAX")
    ap.add_argument("--harmonics", type=int, default=9, help="harmonic balance H")
    ap.add_argument("--no-hb", action="store_true")
    ap.add_argument("--full-hb", action="store_true", help="also harmonic balance on all coordinates (slow at 40 states)")
    ap.add_argument("--no-errors", action="store_true")
    args = ap.parse_args()
    auto_dir = find_auto()
    if auto_dir is None:
        print(INSTALL_HINT)
    print(f"machine: {os.cpu_count()} cores, load average at start {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']} OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")
    tmp = Path(tempfile.mkdtemp(prefix="rotorgen_vs_auto_"))
    os.environ.setdefault("ROTORGEN_CACHE", str(tmp / "cache"))  # a cold cache: the compile time is measured
    table = []
    try:
        for states in args.states:
            N = states // 2
            ch = chain(N)
            steps = args.steps or SETTINGS[states]["steps"]
            ntst = args.ntst or SETTINGS[states]["ntst"]
            print(f"\n== {states} states (N = {N} masses), Ω from {OMEGA_RANGE[0]} to {OMEGA_RANGE[1]} ==", flush=True)
            h_max = args.h_max or SETTINGS[states]["h_max"]
            dsmax = args.dsmax or SETTINGS[states]["dsmax"]
            row = dict(states=states, steps=steps, ntst=ntst, h_max=h_max, dsmax=dsmax)
            sh = ShootingRun(ch, steps, h_max)
            au = au0 = None
            if auto_dir is not None:
                auto = Auto(auto_dir, tmp / f"auto{states}", ch)
                au, au0 = AutoRun(auto, ntst, dsmax, isp=2), AutoRun(auto, ntst, dsmax, isp=0)
            hbc = hbf = None
            if not args.no_hb:  # condensed HB: default Lawson steps (8(2H + 1)), and twice as many (multipliers ~10x closer)
                hbc = HBRun(ch, args.harmonics, SETTINGS[states]["ds_max_condensed"])
                hbf = HBRun(ch, args.harmonics, SETTINGS[states]["ds_max_condensed"], floquet_steps=16 * (2 * args.harmonics + 1))
            for _ in range(args.repeat):  # interleaved, so that all see the same load
                sh.once()
                if au is not None:
                    au.once()
                    au0.once()
                if hbc is not None:
                    hbc.once()
                    hbf.once(stabilities=(True,))
            row["shooting"], row["auto"], row["auto0"] = sh, au, au0
            c = sh.counts
            print(f"rotorgen shooting ({steps} steps, h_max {h_max}): {sh.points} points in {sh.wall:.2f} s "
                  f"(runs {', '.join(f'{w:.2f}' for w in sh.walls)}), {sh.wall / sh.points * 1e3:.1f} ms/point; "
                  f"{c['jacobian'] / sh.points:.2f} Jacobians and {c['residual'] / sh.points:.2f} residuals per point; "
                  f"build {sh.build:.2f} s, C compile {sh.compile:.1f} s ({sh.compile_cpu:.1f} s compiler CPU; issue 17's target "
                  f"< 10 s); folds {[f'{f:.8f}' for f in sh.folds]}; "
                  f"{sh.branch.status}", flush=True)
            for run, what in ((au, "Floquet multipliers, ISP = 2"), (au0, "no multipliers, ISP = 0")):
                if run is None:
                    continue
                print(f"AUTO-07p (NTST {ntst}, NCOL 4, DSMAX {dsmax}, {what}): {run.points} points in {run.wall:.2f} s "
                      f"(runs {', '.join(f'{w:.2f}' for w in run.walls)}), {run.wall / run.points * 1e3:.1f} ms/point; "
                      f"Fortran compile {run.compile:.1f} s; folds {[f'{f:.8f}' for f in run.folds]}; "
                      f"ended at Ω = {run.end:.6f}", flush=True)
            if au is not None:
                row["ratio"] = (au.wall / au.points) / (sh.wall / sh.points)
                print(f"ratio AUTO (ISP = 2) / rotorgen shooting, time per point: {row['ratio']:.2f}", flush=True)
            for condensed in ([True, False] if args.full_hb else [True]) if not args.no_hb else []:
                key = "hbc" if condensed else "hb"
                if condensed:
                    hb = hbc.result()
                else:  # slow at 40 states: once, after the others
                    full = HBRun(ch, args.harmonics, SETTINGS[states]["ds_max_hb"], condensed=False)
                    full.once()
                    hb = full.result()
                ds_max = (hbc if condensed else full).ds_max
                row[key] = hb
                name = "condensed harmonic balance" if condensed else "harmonic balance (all coordinates, Hill)"
                for stab in (False, True):
                    r = hb[stab]
                    if "error" in r:
                        print(f"rotorgen {name} (H = {args.harmonics}, stability {stab}) failed: {r['error']}")
                        continue
                    print(f"rotorgen {name} (H = {args.harmonics}, ds_max {ds_max}, stability {stab}): {r['points']} "
                          f"points in {r['wall']:.3f} s (runs {', '.join(f'{w:.3f}' for w in r['walls'])}), "
                          f"{r['wall'] / r['points'] * 1e3:.2f} ms/point; folds {[f'{f:.8f}' for f in r['folds']]}",
                          flush=True)
                if condensed:
                    row["hbf"] = fine = hbf.result()
                    if "wall" in fine[True]:
                        print(f"rotorgen condensed harmonic balance, {hbf.hb.floquet_steps} Lawson steps: "
                              f"{fine[True]['points']} points in {fine[True]['wall']:.3f} s, "
                              f"{fine[True]['wall'] / fine[True]['points'] * 1e3:.2f} ms/point", flush=True)
                if condensed and au is not None and "wall" in hb[False] and "wall" in hb[True]:
                    per = lambda x: x["wall"] / x["points"]  # noqa: E731
                    row["ratio_hbc"] = (au0.wall / au0.points) / per(hb[False])
                    row["ratio_hbc_stab"] = (au.wall / au.points) / per(hb[True])
                    row["ratio_hbf_stab"] = (au.wall / au.points) / per(row["hbf"][True]) if "wall" in row["hbf"][True] else float("nan")
                    print(f"ratio AUTO / condensed HB, time per point: {row['ratio_hbc']:.1f} without multipliers "
                          f"(AUTO ISP = 0), {row['ratio_hbc_stab']:.1f} with (AUTO ISP = 2), "
                          f"{row['ratio_hbf_stab']:.1f} with twice the Lawson steps", flush=True)
            if not args.no_errors:
                ref = Reference(ch)
                row["ref_folds"] = reference_folds(ref, sh)
                print(f"reference folds ({REF_STEPS} steps, tol 1e-12): {[f'{f:.10f}' for f in row['ref_folds']]}", flush=True)
                row["err_shooting"] = summary(errors_shooting(ref, sh, steps))
                print(f"errors rotorgen shooting: {row['err_shooting']}", flush=True)
                if au is not None:
                    row["err_auto"] = summary(errors_auto(ref, au, N))
                    print(f"errors AUTO: {row['err_auto']}", flush=True)
                    row["mu_auto"] = auto_multiplier_errors(ref, au, N, row["ref_folds"])
                    print(f"AUTO's Floquet multipliers (6 digits printed) against the reference's monodromy, points "
                          f"farther than {FOLD_GUARD} from a fold: max |Δμ| = {row['mu_auto']:.1e}", flush=True)
                for key in ("hbc", "hb"):
                    if key in row and "branch" in row[key][False]:
                        row[f"err_{key}"] = summary(errors_hb(ref, row[key]["hb"], row[key][False]["branch"], N))
                        print(f"errors {key}: {row[f'err_{key}']}", flush=True)
                for key in ("hbc", "hbf"):
                    if key in row and "branch" in row[key][True]:
                        row[f"mu_{key}"] = multiplier_errors(ref, row[key]["hb"], row[key][True]["branch"], row["ref_folds"])
                        print(f"condensed HB ({key}) Floquet multipliers against the reference's monodromy: max |Δμ| = "
                              f"{row[f'mu_{key}']:.1e}", flush=True)
            table.append(row)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\nload average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print_table(table)


def print_table(table):
    nan = float("nan")
    print("\n| states | rotorgen points | rotorgen ms/point | AUTO points | AUTO ms/point | AUTO / rotorgen | "
          "orbit error rotorgen / AUTO | amplitude error rotorgen / AUTO | folds rotorgen | folds AUTO | folds reference |")
    print("|---:|---:|---:|---:|---:|---:|---|---|---|---|---|")
    for r in table:
        sh, au = r["shooting"], r.get("auto")
        e_s, e_a = r.get("err_shooting", {}), r.get("err_auto", {})
        fmt = lambda fs: ", ".join(f"{f:.8f}" for f in fs)  # noqa: E731
        print(f"| {r['states']} | {sh.points} | {sh.wall / sh.points * 1e3:.1f} | {au.points if au else '-'} | "
              f"{au.wall / au.points * 1e3 if au else nan:.1f} | {r.get('ratio', nan):.2f} | "
              f"{e_s.get('orbit', nan):.1e} / {e_a.get('orbit', nan):.1e} | "
              f"{e_s.get('amplitude', nan):.1e} / {e_a.get('amplitude', nan):.1e} | {fmt(sh.folds)} | "
              f"{fmt(au.folds) if au else '-'} | {fmt(r.get('ref_folds', []))} |")
    hb = [r for r in table if "hbc" in r]
    if hb:
        print("\n| states | condensed HB points | ms/point, no multipliers | AUTO ISP = 0 ms/point | **AUTO / HB** | "
              "ms/point, Floquet | AUTO ISP = 2 ms/point | **AUTO / HB** | ms/point, Floquet, 2× steps | **AUTO / HB** | "
              "orbit error | amplitude error | max |Δμ| HB / HB 2× / AUTO | folds |")
        print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---|")
        for r in hb:
            a, b, e = r["hbc"][False], r["hbc"][True], r.get("err_hbc", {})
            au, au0 = r.get("auto"), r.get("auto0")
            per = lambda x: x["wall"] / x["points"] * 1e3 if "wall" in x else nan  # noqa: E731
            print(f"| {r['states']} | {a.get('points', '-')} | {per(a):.2f} | "
                  f"{au0.wall / au0.points * 1e3 if au0 else nan:.1f} | {r.get('ratio_hbc', nan):.1f} | {per(b):.2f} | "
                  f"{au.wall / au.points * 1e3 if au else nan:.1f} | {r.get('ratio_hbc_stab', nan):.1f} | "
                  f"{per(r['hbf'][True]) if 'hbf' in r else nan:.2f} | {r.get('ratio_hbf_stab', nan):.1f} | "
                  f"{e.get('orbit', nan):.1e} | {e.get('amplitude', nan):.1e} | {r.get('mu_hbc', nan):.1e} / "
                  f"{r.get('mu_hbf', nan):.1e} / {r.get('mu_auto', nan):.1e} | "
                  f"{', '.join(f'{f:.8f}' for f in a.get('folds', []))} |")


# Settings per size, the same for all three: rotorgen's steps per period and AUTO's NTST give both an orbit error of
# a few 1e-6 (the errors are printed; 20 steps and NTST = 20 were chosen on that, at 10 and 40 states), and the
# largest steps give both about the same number of points (AUTO's DSMAX = 0.2 mislocated the upper fold at 10 states).
SETTINGS = {states: dict(steps=20, ntst=20, h_max=0.2, dsmax=0.15, ds_max_hb=0.1, ds_max_condensed=0.06)
            for states in (10, 20, 40)}


if __name__ == "__main__":
    sys.exit(main())
