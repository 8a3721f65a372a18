"""A linear model with named signals: the one state-space type of the package.

``x' = A x + B u``, ``y = C x + D u`` (continuous, ``dt=None``) or
``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]`` (sampled every ``dt``
s), its states, inputs and outputs named, as python-control's ``StateSpace``
with signal labels. The linearized GREE (:class:`gree_drake.analysis.linear.
LinearModel`), its open-loop plant, the sampled loop, the antenna's structure
and pointing truth, the fused readouts and the noise paths are each one, with
what is their own beside it.

Examples
--------
>>> from gree_drake.statespace import StateSpace
>>> lag = StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=("u",), outputs=("y",))
>>> loop = lag.feedback(StateSpace.gain([[1.0]], inputs=("y",), outputs=("u",)))
>>> round(float(abs(loop.response(0.0, "u", "y")[0])), 6)   # 1/(s + 2) at DC
0.5
>>> loop.to_linear_system().num_continuous_states()
1
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .holds import balance

_KINDS = ("states", "inputs", "outputs")


def default_names(prefix: str, n: int) -> tuple:
    """The names of ``n`` unnamed signals: ``prefix[0]``, ``prefix[1]``..
    (python-control's).

    Parameters
    ----------
    prefix : str
        ``x``, ``u`` or ``y``.
    n : int
        How many.
    """
    return tuple(f"{prefix}[{i}]" for i in range(n))


def signal_names(name: str, n: int) -> tuple:
    """The names of a port's or a vector's ``n`` signals: ``name`` for one,
    ``name[0]``, ``name[1]``.. for more.

    Parameters
    ----------
    name : str
        The port's or vector's name.
    n : int
        Its size.
    """
    return (name,) if n == 1 else default_names(name, n)


def _names(field_name: str, given, n: int, prefix: str) -> tuple:
    """``given`` as a tuple of ``n`` distinct strings (:func:`default_names`
    if empty)."""
    names = tuple(given) if given else default_names(prefix, n)
    if len(names) != n:
        raise ValueError(f"{field_name}: {len(names)} names for {n} signals")
    if not all(isinstance(s, str) and s for s in names):
        raise ValueError(f"{field_name}: each name must be a non-empty string (got {names!r})")
    if len(set(names)) != n:
        twice = sorted({s for s in names if names.count(s) > 1})
        raise ValueError(f"{field_name}: each name once ({', '.join(twice)} given twice)")
    return names


def _unique(first: tuple, second: tuple) -> tuple:
    """The states of two models side by side, a name both have prefixed by
    ``1:`` or ``2:`` (which model it is)."""
    both = set(first) & set(second)
    return (tuple(f"1:{s}" if s in both else s for s in first)
            + tuple(f"2:{s}" if s in both else s for s in second))


@dataclass(frozen=True, eq=False)
class StateSpace:
    """``x' = A x + B u``, ``y = C x + D u`` (or sampled at ``dt``) with its
    signals named.

    Attributes
    ----------
    A, B, C, D : ndarray
        The matrices (SI units), shapes ``(n, n)``, ``(n, m)``, ``(p, n)``,
        ``(p, m)``; any may be empty.
    dt : float or None
        The sample period, s; ``None`` for a continuous model.
    states, inputs, outputs : tuple of str
        The signals' names, each once (``x[0]``, ``u[0]``, ``y[0]``... if not
        given).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None = None
    states: tuple = ()
    inputs: tuple = ()
    outputs: tuple = ()
    _balanced: list = field(init=False, repr=False)

    def __post_init__(self):
        A = np.asarray(self.A, dtype=float)
        n = A.shape[0] if A.ndim == 2 else 0
        A = A.reshape(n, n)
        B = np.asarray(self.B, dtype=float)
        C = np.asarray(self.C, dtype=float)
        m = B.shape[1] if B.ndim == 2 else (np.asarray(self.D).shape[1]
                                           if np.ndim(self.D) == 2 else 0)
        p = C.shape[0] if C.ndim == 2 else (np.asarray(self.D).shape[0]
                                           if np.ndim(self.D) == 2 else 0)
        shapes = {"B": (n, m), "C": (p, n), "D": (p, m)}
        values = {"B": B, "C": C, "D": np.asarray(self.D, dtype=float)}
        for key, shape in shapes.items():
            v = values[key]
            if v.size == 0 and 0 in shape:
                v = v.reshape(shape)
            if v.shape != shape:
                raise ValueError(f"{key}: shape {v.shape}, where A {A.shape} and the other "
                                 f"matrices make it {shape}")
            values[key] = v
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: a sample period > 0 s, or None for a continuous model "
                             f"(got {self.dt!r})")
        for key, value in (("A", A), *values.items()):
            object.__setattr__(self, key, value)
        for kind, size, prefix in zip(_KINDS, (n, m, p), "xuy"):
            object.__setattr__(self, kind, _names(kind, getattr(self, kind), size, prefix))
        object.__setattr__(self, "_balanced", [])     # transfer()'s, made once

    @classmethod
    def gain(cls, K, inputs=(), outputs=(), dt: float | None = None) -> "StateSpace":
        """A static gain ``y = K u`` (no states)."""
        K = np.atleast_2d(np.asarray(K, dtype=float))
        return cls(np.zeros((0, 0)), np.zeros((0, K.shape[1])), np.zeros((K.shape[0], 0)), K,
                   dt, (), inputs, outputs)

    @classmethod
    def from_linear_system(cls, system, states=(), inputs=(), outputs=()) -> "StateSpace":
        """Drake's ``LinearSystem`` (``Linearize``'s result among them) with names."""
        period = system.time_period()
        return cls(np.array(system.A()), np.array(system.B()), np.array(system.C()),
                   np.array(system.D()), period if period > 0 else None,
                   states, inputs, outputs)

    def __repr__(self) -> str:
        time = "continuous" if self.dt is None else f"sampled every {self.dt:g} s"

        def short(names):
            return ", ".join(names if len(names) <= 8 else names[:3] + ("...",) + names[-2:])
        return (f"<{type(self).__name__}: {self.nstates} states, {self.ninputs} inputs "
                f"({short(self.inputs)}), {self.noutputs} outputs ({short(self.outputs)}), "
                f"{time}>")

    @property
    def nstates(self) -> int:
        return self.A.shape[0]

    @property
    def ninputs(self) -> int:
        return self.B.shape[1]

    @property
    def noutputs(self) -> int:
        return self.C.shape[0]

    def _index(self, kind: str, name) -> int:
        names = getattr(self, kind)
        if isinstance(name, (int, np.integer)) and not isinstance(name, bool):
            if not 0 <= name < len(names):
                raise ValueError(f"{kind[:-1]}: index {name} outside 0..{len(names) - 1}")
            return int(name)
        if name not in names:
            raise ValueError(f"{kind[:-1]}: {name!r} is not one of this model's {kind} "
                             f"({', '.join(names) or 'none'})")
        return names.index(name)

    def state_index(self, name) -> int:
        """The position of state ``name`` (a name, or an index checked)."""
        return self._index("states", name)

    def input_index(self, name) -> int:
        """The position of input ``name``."""
        return self._index("inputs", name)

    def output_index(self, name) -> int:
        """The position of output ``name``."""
        return self._index("outputs", name)

    def output_row(self, name) -> np.ndarray:
        """The row of ``C`` that reads output ``name``."""
        return self.C[self.output_index(name)]

    def input_column(self, name) -> np.ndarray:
        """The column of ``B`` that input ``name`` drives."""
        return self.B[:, self.input_index(name)]

    def select(self, inputs=None, outputs=None) -> "StateSpace":
        """The same states with only the named inputs and outputs (all if
        ``None``), in the order given."""
        i = [self.input_index(s) for s in (self.inputs if inputs is None else inputs)]
        o = [self.output_index(s) for s in (self.outputs if outputs is None else outputs)]
        return StateSpace(self.A, self.B[:, i], self.C[o], self.D[np.ix_(o, i)], self.dt,
                          self.states, tuple(self.inputs[k] for k in i),
                          tuple(self.outputs[k] for k in o))

    def _matching(self, other: "StateSpace") -> None:
        if not isinstance(other, StateSpace):
            raise TypeError(f"other: must be a StateSpace (got {type(other).__name__})")
        if other.dt != self.dt:
            raise ValueError(f"other: sampled every {other.dt} s where this model is "
                             f"{'continuous' if self.dt is None else f'every {self.dt} s'}")

    def _route(self, names, into: tuple, what: str) -> np.ndarray:
        """The 0/1 matrix that takes signals ``into`` to ``names``."""
        missing = [s for s in names if s not in into]
        if missing:
            raise ValueError(f"other: its {what} {', '.join(missing)} are not among this "
                             f"model's ({', '.join(into)})")
        S = np.zeros((len(names), len(into)))
        for k, s in enumerate(names):
            S[k, into.index(s)] = 1.0
        return S

    def series(self, other: "StateSpace") -> "StateSpace":
        """This model followed by ``other``, each of ``other``'s inputs fed by
        this model's output of its name: inputs this model's, outputs
        ``other``'s, states this model's then ``other``'s."""
        self._matching(other)
        S = self._route(other.inputs, self.outputs, "inputs")
        n1, n2 = self.nstates, other.nstates
        A = np.block([[self.A, np.zeros((n1, n2))], [other.B @ S @ self.C, other.A]])
        B = np.vstack([self.B, other.B @ S @ self.D])
        C = np.hstack([other.D @ S @ self.C, other.C])
        return StateSpace(A, B, C, other.D @ S @ self.D, self.dt,
                          _unique(self.states, other.states), self.inputs, other.outputs)

    def feedback(self, other: "StateSpace", sign: float = -1.0) -> "StateSpace":
        """This model with ``other`` closed around it: ``other`` reads this
        model's outputs of its inputs' names and adds ``sign`` times its
        outputs to this model's inputs of their names. Inputs and outputs
        this model's (the reference is added to the feedback); states this
        model's then ``other``'s."""
        self._matching(other)
        S = self._route(other.inputs, self.outputs, "inputs")       # y1 -> u2
        P = self._route(other.outputs, self.inputs, "outputs").T    # y2 -> u1
        loop = np.eye(self.noutputs) - sign * self.D @ P @ other.D @ S
        cond = np.linalg.cond(loop)
        if not np.isfinite(cond) or cond > 1e12:
            raise ValueError("other: the loop it closes has no solution through the "
                             "feedthroughs (I - sign D1 D2 is singular)")
        M = np.linalg.inv(loop)
        n1, n2 = self.nstates, other.nstates
        Y = M @ np.hstack([self.C, sign * self.D @ P @ other.C])    # y1 from x
        Yr = M @ self.D                                              # y1 from r
        U = np.hstack([np.zeros((self.ninputs, n1)), sign * P @ other.C]) \
            + sign * P @ other.D @ S @ Y                             # u1 from x
        Ur = np.eye(self.ninputs) + sign * P @ other.D @ S @ Yr
        A = np.block([[self.A, np.zeros((n1, n2))], [np.zeros((n2, n1)), other.A]]) \
            + np.vstack([self.B @ U, other.B @ S @ Y])
        B = np.vstack([self.B @ Ur, other.B @ S @ Yr])
        return StateSpace(A, B, Y, Yr, self.dt, _unique(self.states, other.states),
                          self.inputs, self.outputs)

    def to_linear_system(self):
        """Drake's ``LinearSystem`` of this model (discrete at ``dt``)."""
        from pydrake.systems.primitives import LinearSystem
        return LinearSystem(self.A, self.B, self.C, self.D,
                            0.0 if self.dt is None else self.dt)

    def to_control(self):
        """A python-control ``StateSpace`` with the signals named (python-control
        installed: the ``test`` extra has it)."""
        try:
            import control
        except ImportError:
            raise ImportError("to_control needs python-control: pip install control") from None
        return control.ss(self.A, self.B, self.C, self.D, 0 if self.dt is None else self.dt,
                          states=list(self.states), inputs=list(self.inputs),
                          outputs=list(self.outputs))

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (rad/s, or ``z`` of a sampled model), sorted by
        real part then imaginary."""
        return np.sort_complex(np.linalg.eigvals(self.A)) if self.A.size else \
            np.zeros(0, dtype=complex)

    def transfer(self, s: complex) -> np.ndarray:
        """``C (s I - A)^-1 B + D`` at one complex ``s`` (rad/s; ``z`` of a
        sampled model), solved on the balanced ``D^-1 A D``
        (:func:`gree_drake.holds.balance`): the GREE's states span ten orders
        of magnitude."""
        n = self.nstates
        if n == 0:
            return self.D.astype(complex)
        if not self._balanced:
            self._balanced.append(balance(self.A))
        d, Ab = self._balanced[0]
        X = np.linalg.solve(s * np.eye(n) - Ab, (self.B / d[:, None]).astype(complex))
        return (self.C * d[None, :]) @ X + self.D

    def response(self, f_hz, input=0, output=0) -> np.ndarray:
        """The complex response at ``f_hz`` (Hz) from one input to one output
        (each a name or an index); ``z = exp(2 pi j f dt)`` for a sampled
        model."""
        i, o = self.input_index(input), self.output_index(output)
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        w = 2j * math.pi * f
        points = w if self.dt is None else np.exp(w * self.dt)
        return np.array([self.transfer(s)[o, i] for s in points])


def lyapunov(A, Q) -> np.ndarray:
    """``P`` with ``A P + P A' + Q = 0``: a stable continuous model's
    stationary covariance under white noise of intensity ``Q`` (Drake's
    ``RealContinuousLyapunovEquation``, which solves ``A' X + X A + Q = 0``:
    given ``A'``), made symmetric.

    Parameters
    ----------
    A : ndarray
        Stable state matrix.
    Q : ndarray
        Symmetric source term.
    """
    from pydrake.math import RealContinuousLyapunovEquation
    P = RealContinuousLyapunovEquation(np.asarray(A).T, np.asarray(Q))
    return 0.5 * (P + P.T)
