"""Reference values for `tests/spline.rs` from an independent implementation.

SciPy's `CubicSpline(bc_type="not-a-knot")` (not our code) is fitted to a fixed,
non-uniformly spaced input and evaluated, with its first and second
derivatives, at fixed query times inside and slightly outside the sites.
Also the 2- and 3-point cases (straight line, parabola), where SciPy and
MATLAB agree. Output: `scipy_not_a_knot_reference.json` beside this script.

Run once (values are checked in):  python3 scipy_not_a_knot_reference.py
Generated with SciPy 1.17.1, NumPy 2.4.6.
"""

import json
import math
import os

import numpy as np
import scipy
from scipy.interpolate import CubicSpline


def case(name, x, y, t):
    cs = CubicSpline(np.array(x), np.array(y), bc_type="not-a-knot", extrapolate=True)
    return {
        "name": name,
        "x": list(map(float, x)),
        "y": list(map(float, y)),
        "t": list(map(float, t)),
        "value": [float(v) for v in cs(t)],
        "first_derivative": [float(v) for v in cs(t, 1)],
        "second_derivative": [float(v) for v in cs(t, 2)],
    }


# Non-uniform sites (a gait-like time base with jitter) and a knee-angle-like
# signal, fixed by formula so that anyone can regenerate them.
n = 17
x = [0.0]
for k in range(1, n):
    x.append(x[-1] + 0.05 + 0.013 * math.sin(1.7 * k) ** 2)
y = [0.3 + 0.5 * math.sin(5.0 * xi) + 0.2 * math.cos(11.0 * xi) + 0.1 * xi for xi in x]
t = list(np.linspace(x[0] - 0.02, x[-1] + 0.02, 41)) + x  # includes every site

cases = [
    case("seventeen_nonuniform", x, y, t),
    case("four_points", [0.0, 0.3, 0.7, 1.0], [1.0, -0.5, 0.25, 2.0], list(np.linspace(-0.1, 1.1, 13))),
    case("three_points_parabola", [0.0, 0.4, 1.0], [1.0, 3.0, 2.0], list(np.linspace(-0.1, 1.1, 13))),
    case("two_points_line", [1.0, 3.0], [2.0, -1.0], [0.0, 1.0, 2.0, 3.0, 4.0]),
]

out = {
    "generator": f"scipy.interpolate.CubicSpline(bc_type='not-a-knot'), scipy {scipy.__version__}, numpy {np.__version__}",
    "cases": cases,
}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scipy_not_a_knot_reference.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
    f.write("\n")
print("wrote", path)
