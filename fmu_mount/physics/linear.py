"""Linear time-invariant systems and their exact responses.

``LinearSystem`` holds state-space matrices

    dy/dt = A y + B u,      z = C y + D u

with named states, inputs and outputs.  :func:`exact_response` computes the
response to a uniformly sampled input *exactly* (no integration error) by
discretising with the matrix exponential (Van Loan's block method): on each
sample interval the input is taken as ``u(t_k + tau) = u_k + r_k tau`` and

    y_{k+1} = Phi y_k + G0 u_k + G1 r_k,
    Phi = e^{A h},  G0 = int_0^h e^{A s} ds B,  G1 = int_0^h e^{A s} (h - s) ds B,

all read off ``expm([[A, B, 0], [0, 0, I], [0, 0, 0]] h)``.  The slope
``r_k`` is zero for a zero-order hold, ``(u_{k+1} - u_k)/h`` for linear
interpolation, or given explicitly (``hold="ramp"``, the first-order hold of
the HydraulicMount FMU, which advances ``x`` with the ``v`` it was given).

scipy (``scipy.linalg.expm``) is imported only inside the reference
functions: the FMUs never call them, so their copy of the physics needs numpy
alone.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._checks import ParameterError, check_choice, check_vector

__all__ = ["LinearSystem", "exact_response", "uniform_step"]


@dataclass(frozen=True)
class LinearSystem:
    """State-space model ``dy/dt = A y + B u, z = C y + D u`` with names."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple = field(default=())
    input_names: tuple = field(default=())
    output_names: tuple = field(default=())

    def __post_init__(self):
        A = check_vector("A", self.A, ndim=2)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ParameterError("A", f"array of shape {A.shape}", "a square matrix")
        B = check_vector("B", self.B, ndim=2, length=n)
        C = check_vector("C", self.C, ndim=2)
        if C.shape[1] != n:
            raise ParameterError("C", f"array of shape {C.shape}", f"{n} columns (one per state)")
        D = check_vector("D", self.D, ndim=2, length=C.shape[0])
        if D.shape[1] != B.shape[1]:
            raise ParameterError("D", f"array of shape {D.shape}", f"{B.shape[1]} columns (one per input)")
        for attr, arr in (("A", A), ("B", B), ("C", C), ("D", D)):
            object.__setattr__(self, attr, arr)
        for attr, count in (("state_names", n), ("input_names", B.shape[1]), ("output_names", C.shape[0])):
            names = tuple(getattr(self, attr)) or tuple(f"{attr[0]}{i}" for i in range(count))
            if len(names) != count:
                raise ParameterError(attr, names, f"{count} names")
            object.__setattr__(self, attr, names)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def output_index(self, name: str) -> int:
        """Index of output ``name``; raises naming the known outputs."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise ParameterError("output", name, "one of " + ", ".join(self.output_names)) from None

    def transfer(self, s, input_weights) -> np.ndarray:
        """Frequency response ``C (sI - A)^-1 B w(s) + D w(s)`` at complex ``s``.

        ``input_weights(s)`` returns the input vector per unit excitation
        (for the mount: ``[1, s]``, displacement and its rate).  Solved, never
        inverted.  Returns an array of shape (len(s), n_outputs).
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        n = self.n_states
        out = np.empty((s.size, self.C.shape[0]), dtype=complex)
        eye = np.eye(n)
        for k, sk in enumerate(s):
            w = np.asarray(input_weights(sk), dtype=complex)
            rhs = self.B @ w
            y = np.linalg.solve(sk * eye - self.A, rhs) if n else np.zeros(0)
            out[k] = self.C @ y + self.D @ w
        return out


def uniform_step(t) -> float:
    """Return the step of a uniform time grid, or raise naming ``t``."""
    t = check_vector("t", t)
    if t.size < 2:
        raise ParameterError("t", f"{t.size} sample(s)", "at least 2 uniformly spaced times")
    d = np.diff(t)
    h = float(d.mean())
    if h <= 0 or np.max(np.abs(d - h)) > 1e-9 * max(abs(t[-1]), h) + 1e-12 * h:
        raise ParameterError("t", "non-uniform or decreasing grid", "uniformly increasing sample times")
    return h


def _van_loan(A, B, h):
    from scipy.linalg import expm  # reference path only; see module docstring

    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n:n + m] = B
    M[n:n + m, n + m:] = np.eye(m)
    E = expm(M * h)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def exact_response(system: LinearSystem, t, u, *, hold: str = "linear", slope=None, y0=None,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Exact response of ``system`` to the sampled input ``u`` on the uniform grid ``t``.

    Parameters
    ----------
    u : array (len(t), n_inputs)
        input samples (for a 1-input system a 1-D array is accepted).
    hold : "zoh" | "linear" | "ramp"
        how the input evolves between samples (see module docstring).
    slope : array like ``u``
        the slopes ``r_k`` for ``hold="ramp"``.
    y0 : initial state (zeros by default).

    Returns ``(y, z)``: states (len(t), n) and outputs (len(t), n_outputs),
    the outputs evaluated with the input samples ``u_k`` at ``t_k``.
    """
    hold = check_choice("hold", hold, ("zoh", "linear", "ramp"))
    h = uniform_step(t)
    m = system.B.shape[1]
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    u = check_vector("u", u, ndim=2, length=len(t))
    if u.shape[1] != m:
        raise ParameterError("u", f"array of shape {u.shape}", f"{m} columns (one per input)")
    if hold == "ramp":
        if slope is None:
            raise ParameterError("slope", None, "an array of input slopes when hold='ramp'")
        r = np.asarray(slope, dtype=float)
        if r.ndim == 1 and m == 1:
            r = r[:, None]
        r = check_vector("slope", r, ndim=2, length=len(t))
    elif hold == "linear":
        r = np.zeros_like(u)
        r[:-1] = np.diff(u, axis=0) / h
    else:
        r = np.zeros_like(u)
    Phi, G0, G1 = _van_loan(system.A, system.B, h)
    n = system.n_states
    y = np.empty((len(t), n))
    y[0] = np.zeros(n) if y0 is None else check_vector("y0", y0, length=n)
    for k in range(len(t) - 1):
        y[k + 1] = Phi @ y[k] + G0 @ u[k] + G1 @ r[k]
    z = y @ system.C.T + u @ system.D.T
    return y, z


