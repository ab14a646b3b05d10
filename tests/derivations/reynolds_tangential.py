#!/usr/bin/env python3
"""Numerical check of scheme 2's tangential lubrication law (docs/lubrication.md,
"Tangential lubrication"), independent of the closed forms: for two nearly
touching discs it solves the 2D Reynolds equation with the moving curved
surfaces by quadrature, integrates the tractions to forces and torques, and
compares them with F_i = -[B s + C G (1/a_i - 1/a_j)/2] t,
T_i = -a_i B s + C G a_i/(2R), T_j = -a_j B s - C G a_j/(2R), B = sqrt(2) pi
(R/h)^1/2, C = 4 sqrt(2) pi R^2 (R/h)^1/2.  Also: the plane limit (Jeffrey and
Onishi 1981), the power -(B s^2 + C G^2), the balance of angular momentum.
Plain Python (no numpy).  Run: python3 tests/derivations/reynolds_tangential.py

Frame: x along t = (-n_y, n_x), so n = (0, -1): disc j below (centre (0, -a_j),
its top y_lo = -x^2/(2 a_j)), disc i above (centre (0, h + a_i), its bottom
y_up = h + x^2/(2 a_i)); eta = 1; right-handed, so spins are the code's."""
import math
import sys

N = 40000  # quadrature intervals in theta, x = L tan(theta)


def film(ai, aj, h, ui, wi, uj, wj):
    """Forces (x) and torques on i and j from the Reynolds film, by quadrature."""
    L = math.sqrt(2 * h * ai * aj / (ai + aj))

    def H(x, Xi=0.0, Xj=0.0):  # the gap with the discs' centres at x = Xi, Xj
        return h + (x - Xi) ** 2 / (2 * ai) + (x - Xj) ** 2 / (2 * aj)

    # dH/dt from the moving geometry (centres translate along x; no approach):
    # linear in x, so two central differences give it everywhere
    e = 1e-4

    def dHdt(x):
        return (H(x, ui * e, uj * e) - H(x, -ui * e, -uj * e)) / (2 * e)

    c0, c1 = dHdt(0.0), dHdt(1.0) - dHdt(0.0)  # dH/dt = c0 + c1 x
    V_up = ui + ai * wi  # surface velocities along x (rigid motion at the surfaces)
    V_lo = uj - aj * wj
    Vm, s = 0.5 * (V_up + V_lo), V_up - V_lo
    # flux q = Q - c0 x - c1 x^2/2 (dq/dx = -dH/dt); p' = 12 (Vm H - q)/H^3
    th = [-0.5 * math.pi + math.pi * (k + 0.5) / N for k in range(N)]  # midpoints
    dth = math.pi / N
    xs = [L * math.tan(t) for t in th]
    jac = [L / math.cos(t) ** 2 for t in th]
    Hs = [H(x) for x in xs]

    def integ(f):
        return sum(f(k) * jac[k] for k in range(N)) * dth

    # Q from p(+inf) = p(-inf): int p' dx = 0, p' linear in Q
    a0 = integ(lambda k: 12 * (Vm * Hs[k] + c0 * xs[k] + c1 * xs[k] ** 2 / 2) / Hs[k] ** 3)
    a1 = integ(lambda k: -12 / Hs[k] ** 3)
    Q = -a0 / a1
    dp = [12 * (Vm * Hs[k] - (Q - c0 * xs[k] - c1 * xs[k] ** 2 / 2)) / Hs[k] ** 3 for k in range(N)]
    # int p x dx = -int p' x^2/2 dx (by parts; p ~ x^-3 far away, so p x^2 -> 0): a cumulative
    # p would carry its quadrature error out to x ~ L N, where x dx blows it up
    Px = integ(lambda k: -0.5 * dp[k] * xs[k] ** 2)
    # the normal force int p dx = -int p' x dx (by parts likewise)
    Pn = integ(lambda k: -dp[k] * xs[k])
    # du/dy at the upper (i) and lower (j) surfaces; u = V_lo + s (y-y_lo)/H + p'/2 (y-y_lo)(y-y_up)
    tau_up = [s / Hs[k] + 0.5 * dp[k] * Hs[k] for k in range(N)]
    tau_lo = [s / Hs[k] - 0.5 * dp[k] * Hs[k] for k in range(N)]
    # body i (above, outward normal (x/a_i, -1)): f_x = -p x/a_i - du/dy|up, f_y = p;
    # torque about its centre (lever (x, -a_i)): x f_y + a_i f_x = -a_i du/dy|up
    Fi = -Px / ai - integ(lambda k: tau_up[k])
    Fiy = Pn
    Ti = integ(lambda k: -ai * tau_up[k])
    # body j (below, outward normal (x/a_j, 1)): f_x = -p x/a_j + du/dy|lo; lever (x, a_j)
    Fj = -Px / aj + integ(lambda k: tau_lo[k])
    Tj = integ(lambda k: -aj * tau_lo[k])
    return Fi, Fiy, Ti, Fj, Tj


def law(ai, aj, h, ui, wi, uj, wj):
    R = ai * aj / (ai + aj)
    B = math.sqrt(2) * math.pi * math.sqrt(R / h)
    C = 4 * math.sqrt(2) * math.pi * R * R * math.sqrt(R / h)
    s = (ui - uj) + ai * wi + aj * wj
    G = 0.5 * ((ui - uj) * (1 / ai - 1 / aj) + (aj * wj - ai * wi) / R)
    Fi = -(B * s + 0.5 * C * (1 / ai - 1 / aj) * G)
    return Fi, -ai * B * s + C * G * ai / (2 * R), -Fi, -aj * B * s - C * G * aj / (2 * R), B, C, s, G


bad = 0


def close(name, got, want, tol):
    global bad
    ok = abs(got - want) <= tol
    bad += not ok
    print(f"  {name:28s} {got: .8e}  expected {want: .8e}  {'ok' if ok else 'FAIL'}")


cases = [  # ai, aj, h, u_i, w_i, u_j, w_j  (tangential velocities along t)
    (0.5, 0.5, 0.01, 0.3, 0.0, 0.0, 0.0),     # shear, equal
    (0.5, 0.5, 0.01, 0.0, 0.4, 0.0, 0.4),     # co-rotation: pure slip
    (0.5, 0.5, 0.01, 0.0, 0.4, 0.0, -0.4),    # counter-rotation: pure rolling
    (0.6, 0.25, 0.02, 0.2, -0.3, -0.1, 0.5),  # general, unequal
    (0.55, 0.35, 0.004, -0.1, 0.7, 0.25, -0.2),
]
for c in cases:
    ai, aj, h, ui, wi, uj, wj = c
    Fi, Fiy, Ti, Fj, Tj = film(*c)
    lFi, lTi, lFj, lTj, B, C, s, G = law(*c)
    sc = max(abs(lFi), abs(lTi), abs(lTj), B * 1e-3)
    print(f"a_i {ai} a_j {aj} h {h}: u_i {ui} w_i {wi} u_j {uj} w_j {wj}: s {s:.4g} G {G:.4g}")
    close("F_i.t", Fi, lFi, 1e-5 * sc)
    close("F_j.t", Fj, lFj, 1e-5 * sc)
    close("F_i.n (none)", Fiy, 0.0, 1e-5 * sc)
    close("T_i", Ti, lTi, 1e-5 * sc)
    close("T_j", Tj, lTj, 1e-5 * sc)
    # power of the loads = -(B s^2 + C G^2) (the film's own dissipation)
    P = Fi * ui + Ti * wi + Fj * uj + Tj * wj
    close("power", P, -(B * s * s + C * G * G), 1e-5 * sc * (abs(s) + abs(G) + 1))
    # angular momentum: torques + moments of the forces about the gap (levers a_i n, -a_j n
    # from it: i's centre is at +a_i y, but n = -y, so r_i - c = -a_i n) sum to zero
    close("T_i + T_j - (a_i + a_j) f", Ti + Tj - (ai + aj) * Fi, 0.0, 1e-5 * sc)

# the plane limit (Jeffrey and Onishi 1981): a_j -> inf, the plane at rest
a, h = 0.5, 0.01
K = 2 * math.sqrt(2) * math.pi * math.sqrt(a / h)
print("plane limit, a_j = 1e7:")
Fi, _, Ti, _, _ = film(a, 1e7, h, 0.3, 0.0, 0.0, 0.0)
close("translation: F / (-K U)", Fi / (-K * 0.3), 1.0, 1e-5)
close("translation: T (none)", Ti, 0.0, 1e-5 * K)
Fi, _, Ti, _, _ = film(a, 1e7, h, 0.0, 0.4, 0.0, 0.0)
close("rotation: F (none)", Fi, 0.0, 1e-5 * K)
close("rotation: T / (-K a^2 w)", Ti / (-K * a * a * 0.4), 1.0, 1e-5)
# the integrals of the derivation
R = 0.25
L = math.sqrt(2 * R * h)
I1 = sum(L / math.cos(t) ** 2 / (h * (1 + math.tan(t) ** 2)) for t in
         [-0.5 * math.pi + math.pi * (k + 0.5) / N for k in range(N)]) * math.pi / N
close("I1 / (pi sqrt(2R/h))", I1 / (math.pi * math.sqrt(2 * R / h)), 1.0, 1e-8)
print("FAILED" if bad else "all checks passed")
sys.exit(1 if bad else 0)
