"""Textbook systems with known periodic orbits, as lspump OdeSystems."""

import casadi as ca
import numpy as np

from lspump.orbits.system import OdeSystem
from lspump.solve.flow import Surface


def hopf_normal_form(mu=0.25, omega=2.0, a=-1.0, b=0.5, scale=(1.0, 1.0)):
    """z' = (mu + i omega) z + (a + i b) z |z|^2 in x = Re z, y = Im z. For mu > 0 > a the
    stable cycle has radius sqrt(-mu/a), angular frequency omega + b r^2 and the non-trivial
    Floquet multiplier exp(-2 mu T)."""
    x = ca.SX.sym("x", 2)
    c = ca.SX.sym("c", 4)
    m, w, A, B = c[0], c[1], c[2], c[3]
    r2 = x[0] ** 2 + x[1] ** 2
    f = ca.vertcat(
        m * x[0] - w * x[1] + (A * x[0] - B * x[1]) * r2,
        w * x[0] + m * x[1] + (B * x[0] + A * x[1]) * r2,
    )
    return OdeSystem.from_expressions(
        f"test-hopf-{scale}", x, c, f, [mu, omega, a, b], scale=scale, state_names=("x", "y")
    )


def van_der_pol(mu=1.0):
    x = ca.SX.sym("x", 2)
    c = ca.SX.sym("c", 1)
    f = ca.vertcat(x[1], c[0] * (1 - x[0] ** 2) * x[1] - x[0])
    return OdeSystem.from_expressions("test-vdp", x, c, f, [mu], state_names=("x", "v"))


def stop_oscillator(mu=1.0, level=1.5, k=1e5, zeta=1.0):
    """Van der Pol (amplitude ~2) on a penalty stop at x = level: the contact force
    max(0, k (x - level) + c v) for x > level, c = 2 zeta sqrt(k) (unit mass), of the same form
    as the pump's stops (the force jumps from 0 to c v at contact)."""
    x = ca.SX.sym("x", 2)
    c = ca.SX.sym("c", 4)
    m, lev, kk, cc = c[0], c[1], c[2], c[3]
    pen = ca.if_else(x[0] > lev, ca.fmax(0, kk * (x[0] - lev) + cc * x[1]), 0)
    f = ca.vertcat(x[1], m * (1 - x[0] ** 2) * x[1] - x[0] - pen)
    return OdeSystem.from_expressions(
        "test-stop-vdp",
        x,
        c,
        f,
        [mu, level, k, 2 * zeta * np.sqrt(k)],
        state_names=("x", "v"),
        surfaces=(Surface(0, "x=level", level_constant=1),),
        contacts={"stop": ("x=level", "above")},
    )
