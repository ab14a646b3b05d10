"""MODEL.md's published values (frictional discs, mu_p = 0.4), in one place.

Steady shear (J < 1e-2): mu = 0.28 + 2.5 J^0.5, phi = 0.812 - 0.79 J^0.5,
Z = 3.18 - 5.2 J^0.41; viscosity law eta/eta_f = a (phi_c - phi)^-n +
a' (phi_c - phi)^(1-n), a = 0.18, n = 2, a' = 1.9, phi_c = 0.812 +- 0.002.
Strain-amplitude sweep: phi_c = 0.812 for gamma_0 >= 0.33, about 0.835 for
gamma_0 <= 0.05; |mu*|_c = mu_c^SS [1 - k_1 tanh(k_2/gamma_0)] with
mu_c^SS = 0.28, k_1 = 0.29 +- 0.03, k_2 = 0.04 +- 0.01; Z_c =
Z_c^SS [1 - c_1 tanh(c_2/gamma_0)] with Z_c^SS = 3.18, c_2 = 0.53 +- 0.21
(c_1 not given). MODEL.md gives no values for mu_p = 0.
"""

from __future__ import annotations

import math

import numpy as np

MU_P = 0.4            # the friction these values are for
J_MAX = 1e-2          # the steady laws were fitted for J < 1e-2
COX_MERZ_GAMMA0 = 1.0  # gamma_0 >= 1 lies on the steady-shear curves

# steady-shear laws: name -> (c, a, n); value = c + sign a J^n
STEADY_LAWS = {"mu": (0.28, 2.5, 0.5), "phi": (0.812, 0.79, 0.5), "Z": (3.18, 5.2, 0.41)}
STEADY_SIGNS = {"mu": +1.0, "phi": -1.0, "Z": -1.0}
PHI_C_ERR = 0.002     # phi_c = 0.812 +- 0.002 (viscosity law)
ETA_LAW = {"a": 0.18, "n": 2.0, "a_prime": 1.9, "phi_c": 0.812}

# (value, error or None) of each published fit parameter
TANH = {"mu_c_SS": (0.28, None), "k_1": (0.29, 0.03), "k_2": (0.04, 0.01),
        "Z_c_SS": (3.18, None), "c_1": (None, None), "c_2": (0.53, 0.21)}
STEADY_PARAMS = {"mu_c": (0.28, None), "a_mu": (2.5, None), "n_mu": (0.5, None),
                 "phi_c": (0.812, PHI_C_ERR), "a_phi": (0.79, None), "n_phi": (0.5, None),
                 "Z_c": (3.18, None), "a_Z": (5.2, None), "n_Z": (0.41, None)}


def steady_law(kind, J):
    c, a, n = STEADY_LAWS[kind]
    return c + STEADY_SIGNS[kind] * a * np.asarray(J, dtype=float) ** n


def mu_ref(J):
    return steady_law("mu", J)


def phi_ref(J):
    return steady_law("phi", J)


def Z_ref(J):
    return steady_law("Z", J)


def eta_law(phi):
    """Steady viscosity law eta/eta_f (phi < phi_c), NaN at and above phi_c."""
    p = ETA_LAW
    x = p["phi_c"] - np.asarray(phi, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(x > 0, p["a"] * x ** -p["n"] + p["a_prime"] * x ** (1 - p["n"]), np.nan)


def phi_c(gamma0):
    """Published phi_c at gamma_0 (None = steady shear) -> (value, error) or None
    where MODEL.md gives no number (0.05 < gamma_0 < 0.33)."""
    if gamma0 is None or gamma0 >= 0.33 - 1e-9:
        return 0.812, PHI_C_ERR
    if gamma0 <= 0.05 + 1e-9:
        return 0.835, None
    return None


def mu_c(gamma0):
    """Published |mu*|_c at gamma_0 (None = steady) -> (value, error), the error
    propagated linearly from those of k_1 and k_2."""
    A = TANH["mu_c_SS"][0]
    if gamma0 is None:
        return A, None
    (k1, e1), (k2, e2) = TANH["k_1"], TANH["k_2"]
    t = math.tanh(k2 / gamma0)
    d_k1 = -A * t
    d_k2 = -A * k1 * (1.0 - t * t) / gamma0
    return A * (1.0 - k1 * t), math.hypot(d_k1 * e1, d_k2 * e2)


def Z_c(gamma0):
    """Published Z_c: only Z_c^SS = 3.18 for steady shear (c_1 is not given)."""
    return (TANH["Z_c_SS"][0], None) if gamma0 is None else None
