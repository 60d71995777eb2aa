#!/usr/bin/env python3
"""Independent hand check of thesis Table V in the generalized-friction model
(docs/chapter3.md, "Table V trial 2"; pinned by tests/table_v_trial_2.rs).

Not the Rust code: SciPy's not-a-knot spline of the CC stride (thesis 2.1),
the printed equations only -- b by the law of cosines (c = 0), G = b/(a d
|sin theta2|) (3.6), dG/dphi by a central difference, theta_m' = phi'/(G l)
(3.7) and its derivative, eta from the sign of the screw power e6 l theta_m',
w = u q_C from (C.9) with (3.21), q_C^2 from the quadrature (C.8) (exact
tracking: q_C(T) = sqrt(Q(T))), friction loss = int (1 - eta) e6 l theta_m'.

Usage: python3 table_v_hand_check.py [DATA_DIR]   (needs numpy, scipy)
"""
import sys
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.integrate import simpson

data_dir = sys.argv[1] if len(sys.argv) > 1 else '/work/shared/data'
d = np.genfromtxt(f'{data_dir}/ccf-orthotrak/orthotrak_sub1_fast_walk.csv', delimiter=',', names=True)
t = d['time_s']
sp = CubicSpline(t, np.radians(d['knee_angle_deg']), bc_type='not-a-knot')
sm = CubicSpline(t, d['knee_flex_moment_Nm_per_kg'] * 78.0, bc_type='not-a-knot')
alpha, R, Jm, m = 0.054, 0.0821, 1.29e-4, 2.1          # Table I
# C (F), K (N m/rad), a (m), d (m), gamma, phi_l (rad), lead (mm/rev), q_C0 (C)
trials = {1: [122.89, 32.32, 0.061, 0.30, 0.49, 1.32, 5, 4078],
          2: [140.82, 31.16, 0.091, 0.23, 2.43, 1.35, 2, 4503],
          3: [70.39, 32.18, 0.061, 0.30, 0.58, 1.32, 5, 2332],
          4: [117.40, 32.15, 0.062, 0.30, 2.26, 1.33, 5.08, 3933],
          5: [151.62, 30.69, 0.036, 0.29, 2.71, 1.28, 3, 4930]}
printed = {1: (0.056, 1.85, 9.67), 2: (0.060, 1.92, 9.58), 3: (0.056, 1.85, 9.66),
           4: (0.055, 1.84, 9.66), 5: (0.060, 1.94, 9.53)}


def terms(p, tt, eta_fixed=None):
    C, K, a, dd, gam, phil, lmm, q0 = p
    l = lmm * 1e-3 / (2 * np.pi)
    ph, dph, ddph, Mk = sp(tt), sp(tt, 1), sp(tt, 2), sm(tt)
    Gf = lambda x: (np.sqrt(a * a + dd * dd - 2 * a * dd * np.cos(np.pi - phil - x))
                    / (a * dd * np.abs(np.sin(np.pi - phil - x))))
    G = Gf(ph)
    h = 1e-6
    dG = (Gf(ph + h) - Gf(ph - h)) / (2 * h)
    w = dph / (G * l)
    acc = (ddph - dph ** 2 * dG / G) / (G * l)
    F = G * (Mk - K * ph)
    e6 = F - m * l * acc
    eta = np.where(e6 * w >= 0, 0.9, 1 / 0.9) if eta_fixed is None else np.full_like(ph, eta_fixed)
    J = Jm + m * eta * l * l
    uq = R * C / alpha * (J * acc - eta * l * F + alpha ** 2 / R * w)
    return dict(l=l, G=G, w=w, acc=acc, F=F, e6=e6, eta=eta, uq=uq, th2=np.pi - phil - ph)


tt = np.linspace(0, t[-1], (len(t) - 1) * 64 + 1)


def evaluate(p):
    C, q0 = p[0], p[7]
    r = terms(p, tt)
    s = np.sin(r['th2'])
    if not (np.all(s > 0) or np.all(s < 0)):
        return None
    rate = 2 * r['uq'] * (alpha * r['w'] - r['uq'] / C) / R
    Q = q0 * q0 + np.concatenate([[0], np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(tt))])
    if np.any(Q <= 0):
        return None
    q = np.sqrt(Q)
    u = r['uq'] / q
    loss = simpson((1 - r['eta']) * r['e6'] * r['l'] * r['w'], x=tt)
    return q[-1] - q0, (q[-1] ** 2 - q0 ** 2) / (2 * C), loss, np.max(np.abs(u)), np.mean(np.abs(u) > 1)


print("t = 0 (u with q_C = q_C0):")
for k, p in trials.items():
    r = terms(p, np.array([0.0]))
    vc = p[7] / p[0]
    print(f"  trial {k}: G l = {r['G'][0] * r['l']:.4e}, lead/a = {p[6] / p[2]:.1f}, V_C0 = {vc:.3f} V, "
          f"back-EMF = {alpha * r['w'][0]:.3f} V (/V_C = {alpha * r['w'][0] / vc:.4f}), u(0) = {r['uq'][0] / p[7]:.4f}, "
          f"u(0) at eta = 0.9 / 1 / 1/0.9: " +
          " / ".join(f"{terms(p, np.array([0.0]), e)['uq'][0] / p[7]:.4f}" for e in (0.9, 1.0, 1 / 0.9)))
print("whole stride:")
for k, p in trials.items():
    g, E, loss, umax, frac = evaluate(p)
    print(f"  trial {k}: gain {g:.5f} C, energy {E:.3f} J, friction {loss:.3f} J, max|u| {umax:.4f}, "
          f"|u| > 1 on {100 * frac:.1f} % of the stride   (thesis {printed[k]})")
print("trial 2, one parameter changed:")
for name, idx, values in [('lead', 6, [2, 3, 4, 5, 6, 6.35]), ('a', 2, [0.021, 0.024, 0.026, 0.031, 0.036, 0.061]),
                          ('d', 3, [0.03, 0.13, 0.30]), ('phi_l', 5, [0.35, 1.05, 1.53, 2.43])]:
    for v in values:
        p = list(trials[2]); p[idx] = v
        r = evaluate(p)
        print(f"  {name} = {v}: " + ("geometrically infeasible" if r is None else
              f"gain {r[0]:.5f} C, energy {r[1]:.3f} J, friction {r[2]:.3f} J, max|u| {r[3]:.4f}"))
best = None
for a in np.arange(0.018, 0.034, 0.0005):
    for pl in np.arange(1.20, 1.56, 0.01):
        p = list(trials[2]); p[2] = a; p[5] = pl
        r = evaluate(p)
        if r and r[3] <= 1 and (best is None or r[0] > best[2][0]):
            best = (a, pl, r)
a, pl, r = best
print(f"trial 2, best feasible (a, phi_l) on a grid (lead 2, printed C, K, d, q_C0): a = {a:.4f}, phi_l = {pl:.2f}: "
      f"gain {r[0]:.5f} C, energy {r[1]:.3f} J, friction {r[2]:.3f} J, max|u| {r[3]:.4f}")
