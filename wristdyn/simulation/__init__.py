"""Closed-loop simulation: a continuous plant under a sampled controller, fixed-step,
code-generated, compiled, cached and batched.

What a plant provides (:class:`Plant`)
    ``f(x, u, p) -> xdot``
        casadi.Function, continuous dynamics ẋ [state units / s] (SX preferred).
    ``h(x, p) -> y``
        casadi.Function, sensor channels y [output units] (continuous values; noise,
        quantisation and filters are added by the loop or the controller).
    ``states``, ``inputs``, ``outputs``
        layouts: tuples of ``(name, SI unit)`` pairs, one per vector entry, in order.
    ``params``
        :class:`wristdyn.params.NamedVector`: names, units and default values of p.
    ``post_step(x_next, x, u, p) -> x_next`` (optional)
        casadi.Function applied after every substep, for nonsmooth laws acting on the
        discrete state (e.g. a stiction lock zeroing a velocity).
    ``positions`` (optional)
        names of the position states, used only by ``"symplectic_euler"``.

What a controller provides (:class:`Controller`)
    ``step(xc, y_meas, r, pc) -> (xc_next, u)``
        casadi.Function, the discrete map evaluated at ``t_k = t0 + k·Ts``; u is held
        (zero-order hold) until ``t_{k+1}``.
    ``states``, ``references``
        layouts of x_c and r; ``params``: NamedVector of p_c; ``ts``: Ts [s] (default
        1e-3); ``initial_state`` (default zeros).

Measurement noise is an explicit input sequence ``noise[k]`` [output units], generated
outside with a seeded rng (:func:`measurement_noise`), added to the sensors before the
controller: ``y_meas[k] = h(x(t_k), p) + noise[k]``. A run is therefore a deterministic
function of ``(x0, xc0, r[0..K-1], noise[0..K-1], p, pc)``.

One tick (controller step + ``n_sub`` plant substeps of h = Ts/n_sub, scheme ``"rk4"``,
``"euler"`` or ``"symplectic_euler"``) is one CasADi Function
``tick(x, xc, r, noise, p, pc) -> (x_next, xc_next, out)``; K ticks are chained by
``mapaccum`` into one run Function (see :mod:`wristdyn.simulation.engine`), compiled with
:mod:`wristdyn.codegen` (disk cache keyed by a hash of the serialized Function and the
compiler options; uncompiled fallback without a compiler) and called through a
FunctionBuffer. Batches map the run over parameter sets in one compiled call.

>>> loop = ClosedLoop(plant, controller, SimOptions(method="rk4", n_sub=10))
>>> trace = loop.simulate(x0, r, noise=measurement_noise(plant, len(r), 1e-4, seed=1))
>>> traces = loop.simulate_batch(x0, r, P)            # P: (n, np) parameter sets
>>> ref = simulate_reference(plant, controller, x0, r)  # cvodes between ticks, for tests

Results are :class:`wristdyn.trace.Trace` objects: K samples at ``t0 + k·Ts`` holding the
state at ``t_k``, the input applied from ``t_k``, the measurement and the reference (the
logged groups are chosen by :attr:`SimOptions.log`; see
:mod:`wristdyn.simulation.channels`). A run that turns non-finite raises
:class:`wristdyn.exceptions.StabilityError` naming the time of the first bad sample.
"""

from wristdyn.simulation.channels import DEFAULT_LOG, LOG_GROUPS, Channel
from wristdyn.simulation.controller import DEFAULT_TS, Controller
from wristdyn.simulation.engine import ClosedLoop, measurement_noise, simulate, simulate_batch
from wristdyn.simulation.options import DEFAULT_N_SUB, SimOptions
from wristdyn.simulation.plant import Plant, plant_from_expressions
from wristdyn.simulation.reference import simulate_reference
from wristdyn.simulation.schemes import SCHEMES, Scheme

__all__ = [
    "DEFAULT_LOG",
    "DEFAULT_N_SUB",
    "DEFAULT_TS",
    "LOG_GROUPS",
    "SCHEMES",
    "Channel",
    "ClosedLoop",
    "Controller",
    "Plant",
    "Scheme",
    "SimOptions",
    "measurement_noise",
    "plant_from_expressions",
    "simulate",
    "simulate_batch",
    "simulate_reference",
]
