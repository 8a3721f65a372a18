"""Eqs. (1)-(3) re-derived: the report's typos, and Newton-Euler == Eqs. (4a)-(4b)."""
import numpy as np
import pytest
from pydrake.symbolic import Expression, Variable

from blockcheck import as_expression, assert_same_expression
from gree_drake import GreeParams
from gree_drake.analysis.derivation import (com_accelerations, com_positions, coupling_forces,
                                   newton_euler_residuals, printed_eq1, printed_f_y2)
from gree_drake.blocks.rotor_equations import two_body_terms

P = GreeParams()
TH = [Variable("theta1"), Variable("theta2")]
W = [Variable("omega1"), Variable("omega2")]
AL = [Variable("alpha1"), Variable("alpha2")]
A0 = [Variable("x0dd"), Variable("y0dd")]
VARS = TH + W + AL + A0


def _second_time_derivative(expr):
    """d^2/dt^2 of expr(theta(t)) by the chain rule, with Drake's symbolic Differentiate."""
    first = sum(expr.Differentiate(TH[i]) * W[i] for i in range(2))
    return (sum(first.Differentiate(TH[i]) * W[i] for i in range(2))
            + sum(expr.Differentiate(TH[i]) * AL[i] for i in range(2)))


def test_eq1_corrected_is_the_second_derivative_of_the_kinematics():
    pos = [as_expression(x) for x in com_positions(P, [Expression(t) for t in TH])]
    acc = com_accelerations(P, TH, W, AL, A0)
    base = [A0[0], A0[1], A0[0], A0[1]]
    for k in range(4):
        assert_same_expression(acc[k], _second_time_derivative(pos[k]) + base[k], VARS)


def test_eq1_as_printed_has_two_typos():
    """x2'': the report's theta1'' must be theta2''; y2'': its x0'' must be y0''."""
    good = com_accelerations(P, TH, W, AL, A0)
    bad = printed_eq1(P, TH, W, AL, A0)
    from pydrake.math import sin
    assert_same_expression(bad[0], good[0], VARS)        # x1'' as printed is right
    assert_same_expression(bad[1], good[1], VARS)        # y1'' as printed is right
    assert_same_expression(bad[2] - good[2],
                           P.mass.l2 * (AL[1] - AL[0]) * sin(TH[1]), VARS)
    assert_same_expression(bad[3] - good[3], Expression(A0[0]) - A0[1], VARS)


def test_eq3_f_y2_as_printed_has_two_typos():
    """f_y2: the l1 term has s1 (printed s2), the last term m2 l2 (printed m1 l2)."""
    from pydrake.math import sin, cos
    m = P.mass
    good = coupling_forces(P, TH, W, AL, A0)[3]
    bad = printed_f_y2(P, TH, W, AL, A0)
    # Fixing the two typos in the printed form gives exactly the corrected one:
    fixed = (bad - m.m2 * m.l1 * (-W[0] ** 2 * sin(TH[1]))
             + m.m2 * m.l1 * (-W[0] ** 2 * sin(TH[0]))
             - (m.m1 - m.m2) * m.l2 * (-W[1] ** 2 * sin(TH[1]) + AL[1] * cos(TH[1])))
    assert_same_expression(fixed, good, VARS)
    env = {v: 0.3 + 0.1 * i for i, v in enumerate(VARS)}
    assert abs((as_expression(bad) - good).Evaluate(env)) > 1e-6


@pytest.mark.parametrize("seed", range(4))
def test_newton_euler_reproduces_eqs_4a_4b(seed):
    """Solve Eqs. (4a)-(4b) (two_body_terms) for the accelerations at a random
    state; the Newton-Euler residuals of each member vanish there, and not for
    other accelerations."""
    rng = np.random.default_rng(seed)
    p = GreeParams()
    if seed % 2:
        p.mass.I2 = 1e-9
    th, w = rng.uniform(-np.pi, np.pi, 2), rng.normal(scale=3.0, size=2)
    acc = rng.normal(scale=2.0, size=2)
    tau1, tau2 = rng.normal(scale=0.05), rng.normal(scale=1e-5)
    M, b, G = (np.asarray(x, float) for x in two_body_terms(p, th, w, acc))
    alpha = np.linalg.solve(M, G - b + np.array([tau1 - tau2, tau2]))
    r = newton_euler_residuals(p, th, w, alpha, acc, tau1, tau2)
    scale = max(abs(tau1), np.max(np.abs(G)))
    assert np.max(np.abs(r)) < 1e-12 * scale
    r_bad = newton_euler_residuals(p, th, w, alpha * 1.01 + 0.1, acc, tau1, tau2)
    assert np.max(np.abs(r_bad)) > 1e-9 * scale
