"""The tests' exact zero-order hold: scipy's matrix exponential of the
balanced augmented matrix, scaled back (the reference ``tests/test_holds.py``
measures the package's hold against, and the hold of the stiff loop
``tests/test_budget.py`` discretizes)."""
import numpy as np
import scipy.linalg as scipy_linalg

from gree_drake.holds import balance


def augmented(A, B, h):
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * h, B * h
    return balance(M)


def balanced_zoh(A, B, h):
    """The reference: ``expm`` of the balanced ``[[A, B], [0, 0]] h``, scaled back."""
    n = A.shape[0]
    d, Mb = augmented(A, B, h)
    E = scipy_linalg.expm(Mb) * d[:, None] / d[None, :]
    return E[:n, :n], E[:n, n:]
