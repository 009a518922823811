"""The common shape of every sampled-data element: a discrete map with explicit state.

A controller (or filter, or observer) is a frozen parameter dataclass that also knows
its discrete-time map

    x_c[k+1], y[k] = step(x_c[k], inputs[k], p)

with the state ``x_c`` a flat float array (``init_state()``) kept apart from the
parameters. ``step`` works on numpy floats and on CasADi ``SX``/``MX`` with the same
code (see :mod:`wristdyn.symbolic`), so a closed loop can be compiled into one
CasADi function. ``p`` optionally overrides the frozen parameter values for one call,
by name (mapping) or as a full vector in :meth:`StepMap.param_names` order.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import UnknownNameError
from wristdyn.symbolic import parameter_entries


def resolve(defaults: Mapping[str, Any], p: Any, owner: str) -> dict[str, Any]:
    """Parameter values for one step: the defaults, overridden by ``p``.

    defaults: name -> value of the frozen parameter set [SI units]
    p: ``None`` (use defaults); a mapping ``name -> value`` (partial override, values may
        be CasADi symbols); or a vector (numpy, list, CasADi column) of all values in the
        order of ``defaults`` (e.g. ``ca.SX.sym("p", n)`` for a symbolic parameter vector)
    owner: name of the controller, for error messages
    Returns a new dict name -> value.
    """
    out = dict(defaults)
    if p is None:
        return out
    names = list(defaults)
    if isinstance(p, Mapping):
        for k, v in p.items():
            if k not in out:
                raise UnknownNameError(
                    f"{owner}: unknown parameter {k!r}; known: {', '.join(names)}"
                )
            out[k] = v
        return out
    out.update(zip(names, parameter_entries(p, names, owner), strict=True))
    return out


class StepMap(ABC):
    """Abstract base of the discrete-time maps with explicit state."""

    #: names of the entries of the state vector, in order
    state_names: tuple[str, ...] = ()

    @property
    def n_states(self) -> int:
        """Length of the state vector."""
        return len(self.state_names)

    @abstractmethod
    def init_state(self) -> NDArray[np.float64]:
        """State at rest (all signals zero) [units per :attr:`state_names`]."""

    @abstractmethod
    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample: returns ``(x_c_next, output)``."""

    @abstractmethod
    def defaults(self) -> dict[str, Any]:
        """Parameter values that ``p`` may override, name -> value [SI units]."""

    def param_names(self) -> tuple[str, ...]:
        """Names accepted in ``p``, in the order of a full parameter vector."""
        return tuple(self.defaults())

    def _params(self, p: Any) -> dict[str, Any]:
        return resolve(self.defaults(), p, type(self).__name__)

    def simulate(self, *input_sequences: Any, x0: Any = None) -> tuple[NDArray[np.float64], Any]:
        """Run :meth:`step` over input sequences (numpy only; a convenience for tests).

        input_sequences: one array per input, first axis = sample index [input units]
        x0: initial state (default :meth:`init_state`)
        Returns ``(states, outputs)``: states has one row per sample *before* the step
        (shape (N, n_states)); outputs is an array with one entry/row per sample.
        """
        seqs = [np.asarray(s, dtype=float) for s in input_sequences]
        n = len(seqs[0]) if seqs else 0
        x = self.init_state() if x0 is None else np.asarray(x0, dtype=float)
        xs = np.zeros((n, x.size))
        ys = []
        for k in range(n):
            xs[k] = x
            x, y = self.step(x, *(s[k] for s in seqs))
            ys.append(np.asarray(y, dtype=float))
        return xs, np.array(ys)
