"""A tight-tolerance reference for the fixed-step engine: the same sampled loop, with the
plant integrated between ticks by a variable-step solver.

Between ``t_k`` and ``t_{k+1}`` the plant ODE ``ẋ = f(x, u[k], p)`` is solved by CasADi's
``cvodes`` (SUNDIALS, BDF with Newton, error-controlled) at relative tolerance ``rtol`` and
absolute tolerance ``atol``, with ``u[k]`` held. The controller, the sensor map, the noise and
the logged channels are exactly as in :class:`~wristdyn.simulation.ClosedLoop`, so the two
traces differ only by the integration error of the fixed-step scheme (plus the solver
tolerance). The loop runs in Python, one solver call per tick: a test tool, not a fast path.

A plant's ``post_step`` projection acts per fixed substep and has no variable-step analogue;
the reference refuses such plants.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from wristdyn.exceptions import ConvergenceError, ParameterError
from wristdyn.params import require_positive
from wristdyn.simulation.channels import DEFAULT_LOG, build_trace, log_channels, logged_values
from wristdyn.simulation.controller import Controller
from wristdyn.simulation.engine import ClosedLoop
from wristdyn.simulation.options import SimOptions
from wristdyn.simulation.plant import Plant
from wristdyn.trace import Trace


def simulate_reference(
    plant: Plant,
    controller: Controller,
    x0: Any,
    reference: Any,
    *,
    p: Any = None,
    pc: Any = None,
    xc0: Any = None,
    noise: Any = None,
    t0: float = 0.0,
    log: tuple[str, ...] = DEFAULT_LOG,
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> Trace:
    """The closed loop with the plant solved by cvodes between ticks (ZOH controller).

    plant, controller: as for :class:`~wristdyn.simulation.ClosedLoop` (no ``post_step``)
    x0, reference, p, pc, xc0, noise, t0: as for :meth:`ClosedLoop.simulate`
        (x0 [state units], reference (K, nr) [ref units], noise (K, ny) [output units],
        t0 [s])
    log: channel groups to log (see :class:`~wristdyn.simulation.SimOptions`)
    rtol: relative tolerance of cvodes [1]; atol: absolute tolerance [state units]
    Returns a :class:`Trace` with the same channels and sample times as the engine's.
    Raises :class:`ParameterError` for a plant with ``post_step`` or bad inputs, and
    :class:`ConvergenceError` if cvodes fails on a tick.
    """
    if plant.post_step is not None:
        raise ParameterError(
            f"simulate_reference: plant {plant.name!r} has a post_step projection, which acts "
            "per fixed substep; a variable-step reference cannot reproduce it"
        )
    require_positive("simulate_reference", rtol=rtol, atol=atol)
    # reuse the engine's checks of sizes and inputs (no compilation happens here)
    loop = ClosedLoop(plant, controller, SimOptions(log=log, compile=False, n_sub=1))
    x, xc, pa, pca, ref, nz = loop.run_inputs(x0, reference, p, pc, xc0, noise)
    k = ref.shape[0]

    xs = ca.SX.sym("x", plant.nx)
    us = ca.SX.sym("u", plant.nu)
    ps = ca.SX.sym("p", len(plant.params))
    dae = {"x": xs, "p": ca.vertcat(us, ps), "ode": plant.f(xs, us, ps)}
    solver_opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 1_000_000}
    solver = ca.integrator("reference", "cvodes", dae, 0.0, float(controller.ts), solver_opts)

    channels = log_channels(plant, controller, log)
    rows = np.empty((k, len(channels)))
    for i in range(k):
        y = np.asarray(plant.h(x, pa), dtype=np.float64).reshape(-1)
        y_meas = y + nz[i]
        xc_next, u = controller.step(xc, y_meas, ref[i], pca)
        u = np.asarray(u, dtype=np.float64).reshape(-1)
        rows[i] = logged_values(channels, x=x, u=u, y=y, y_meas=y_meas, r=ref[i], xc=xc)
        try:
            x = np.asarray(solver(x0=x, p=np.concatenate([u, pa]))["xf"]).reshape(-1)
        except RuntimeError as exc:
            raise ConvergenceError(
                f"simulate_reference: cvodes failed on tick {i} (t = {t0 + i * controller.ts:.6g}"
                f" s): {str(exc).strip().splitlines()[-1]}"
            ) from None
        xc = np.asarray(xc_next, dtype=np.float64).reshape(-1)
    time = t0 + controller.ts * np.arange(k)
    source = (
        f"simulated: wristdyn.simulation reference {plant.name} + {controller.name}, "
        f"cvodes rtol {rtol:g} atol {atol:g}, Ts {controller.ts:g} s"
    )
    meta = {
        "plant": plant.name,
        "controller": controller.name,
        "method": "cvodes",
        "rtol": rtol,
        "atol": atol,
        "ts": float(controller.ts),
        "t_final": float(t0 + k * controller.ts),
        "x_final": dict(zip(plant.state_names, x.tolist(), strict=True)),
        "xc_final": xc.tolist(),
    }
    return build_trace(time, rows, channels, source, meta)
