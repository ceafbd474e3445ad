"""The symbols every derivation shares: time, the axial coordinate and the spin.

The spin enters only through the spin angle ``phi(t)``: the speed is ``Omega = phi'(t)``
(rad/s) and the angular acceleration ``Omega_dot = phi''(t)`` (rad/s²), so that Lagrange's
equations produce the Ω̇ terms of a run-up by themselves.  At constant speed ``phi = Omega t``,
the ``Ω t`` of the paper's Eq. 4.

Element parameters (SI units):

=========  ==========================================================  =========
symbol     meaning                                                     unit
=========  ==========================================================  =========
``L``      element length                                              m
``rho``    density                                                     kg/m³
``A``      cross-section area                                          m²
``I_d``    diametral second moment of area (``I_D`` of Eq. 1, ``I``)   m⁴
``I_p``    polar second moment of area (``I_P`` of Eq. 1; 2 I_d)       m⁴
``E``      Young's modulus                                             Pa
``Phi``    shear parameter Φ = 12 E I_d / (κ G A L²)                    1
``P``      axial force, tension positive                               N
``T``      torque about the axis, positive along the spin              N·m
``g_v``    gravity component along v                                   m/s²
``g_w``    gravity component along w                                   m/s²
``m_d``    disc mass                                                   kg
``J_d``    disc diametral moment of inertia                            kg·m²
``J_p``    disc polar moment of inertia                                kg·m²
``e_u``    distance of the disc's centre of mass from the shaft axis   m
``beta``   angle of the unbalance at phi = 0, from w towards v         rad
=========  ==========================================================  =========

The tapered shaft element takes its section as polynomials in ξ = s/L: the area
A(s) = A_0 + A_1 ξ + A_2 ξ² (m²), the diametral second moment I_d(s) = I_0 + I_1 ξ + … + I_4 ξ⁴
(m⁴; I_p = 2 I_d, a circle), and κ G (``kappa_G``, Pa) for its shear stiffness κ G A(s).
"""

import sympy as sp

t = sp.Symbol("t", real=True)
s = sp.Symbol("s", real=True)

phi = sp.Function("phi", real=True)(t)
Omega = phi.diff(t)
Omega_dot = phi.diff(t, 2)

# Plain symbols that stand for phi, Omega and Omega_dot once the time derivatives are taken.
phi_s, Omega_s, Omega_dot_s = sp.symbols("phi Omega Omega_dot", real=True)

L = sp.Symbol("L", positive=True)
rho, A, I_d, I_p, E = sp.symbols("rho A I_d I_p E", positive=True)
Phi = sp.Symbol("Phi", nonnegative=True)
kGA = sp.Symbol("kappa_G_A", positive=True)  # shear stiffness κ G A, replaced by Φ
P, T = sp.symbols("P T", real=True)  # axial force (N, tension positive), torque (N·m, along the spin)
A_coefficients = sp.symbols("A_0:3", real=True)  # A(s) of a tapered element, by powers of s/L
I_coefficients = sp.symbols("I_0:5", real=True)  # I_d(s) of a tapered element, by powers of s/L
kappa_G = sp.Symbol("kappa_G", positive=True)  # κ G of a tapered element
g_v, g_w = sp.symbols("g_v g_w", real=True)
m_d, J_d, J_p = sp.symbols("m_d J_d J_p", positive=True)
e_u = sp.Symbol("e_u", nonnegative=True)
beta = sp.Symbol("beta", real=True)


def time_symbols(expr):
    """Replace phi(t), Omega = phi'(t) and Omega_dot = phi''(t) by plain symbols (as subtrees: each is one node of
    the expression, and ``xreplace`` replaces a derivative whole before looking inside it)."""
    return expr.xreplace({Omega_dot: Omega_dot_s, Omega: Omega_s, phi: phi_s})
