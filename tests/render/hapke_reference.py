#!/usr/bin/python3
"""Reference values for tests/render/photometry_test.cpp (Hapke), computed
independently of the C++ and GLSL code with numpy.

1. Hapke (1981, JGR 86, eq. 16 with the H approximation of eq. 44; 1993 book
   eq. 8.89 without roughness): the bidirectional reflectance
     r = w/(4 pi) mu0/(mu0 + mu) [(1 + B(g)) P(g) + H(mu0) H(mu) - 1],
     B(g) = B0 / (1 + tan(g/2) / h),  P(g) = (1 - b^2) / (1 + 2 b cos g + b^2)^1.5,
     H(x) = (1 + 2x) / (1 + 2x sqrt(1 - w)),
   and the radiance factor R = pi r (I/F), printed for a few geometries.
2. Chandrasekhar's exact H-function for isotropic scatterers (Radiative
   Transfer, 1960, eq. V.14): H(mu) = 1 / (1 - (w/2) mu int_0^1 H(x)/(mu + x) dx),
   solved by fixed-point iteration on a 400-point Gauss-Legendre grid. Hapke's
   approximation is within 4 % of it (Hapke 1981, Fig. 2), so (1 - w) in place
   of sqrt(1 - w) (an error of 9 % at w = 0.25, mu = 1) is detected independently.
Run: /usr/bin/python3 tests/render/hapke_reference.py
"""
import numpy as np


def radiance_factor(w, b0, h, b, mu0, mu, g):
    H = lambda x: (1 + 2 * x) / (1 + 2 * x * np.sqrt(1 - w))
    B = b0 / (1 + np.tan(g / 2) / h)
    P = (1 - b * b) / (1 + 2 * b * np.cos(g) + b * b) ** 1.5
    r = w / (4 * np.pi) * mu0 / (mu0 + mu) * ((1 + B) * P + H(mu0) * H(mu) - 1)
    return np.pi * r


def chandrasekhar_h(w, mu):
    x, wt = np.polynomial.legendre.leggauss(400)
    x, wt = 0.5 * (x + 1), 0.5 * wt
    Hx = np.ones_like(x)
    for _ in range(2000):
        Hx = 1 / (1 - 0.5 * w * x * np.sum(wt * Hx / (x[:, None] + x), axis=1))
    return 1 / (1 - 0.5 * w * mu * np.sum(wt * Hx / (mu + x)))


if __name__ == "__main__":
    for (w, b0, h, b) in [(0.25, 1.0, 0.06, -0.3), (0.6, 0.5, 0.1, 0.2)]:
        for (mu0, mu, g_deg) in [(0.8, 0.9, 20.0), (0.5, 1.0, 60.0), (0.3, 0.7, 100.0),
                                 (0.9, 0.9, 0.0)]:
            R = radiance_factor(w, b0, h, b, mu0, mu, np.radians(g_deg))
            print(f"{{{w}, {b0}, {h}, {b}, {mu0}, {mu}, {g_deg}, {R:.17g}}},")
    for w in [0.25, 0.6, 0.9]:
        for mu in [0.2, 0.5, 1.0]:
            print(f"{{{w}, {mu}, {chandrasekhar_h(w, mu):.10f}}},")
