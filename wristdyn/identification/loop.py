"""Fixed-step closed-loop and open-loop simulation of an identification model, with exact
parameter sensitivities, chained by ``mapaccum`` and compiled.

One sample (tick) k of the closed loop, of length Ts::

    y_k      = Q(q(t_k) + n_k)                        measured position (noise n, encoder Q)
    (xc, f)  = controller.step(xc, r_k, y_k)          per joint, f [force unit]
    u_k      = M f                                     mixing (identity for a drive)
    x        ← RK4 step of h = Ts/n_sub, n_sub times, u_k and the load w_k held
    out_k    = (q(t_k), v(t_k), u_k, y_k)

Open loop: u_k is given (the measured input) and there is no controller.

For fitting, the sensitivities S = ∂(x, xc)/∂p of the free parameters p are propagated
through every substep (forward mode, exact derivatives of the discrete map)::

    S_x ← Φ_x S_x + Φ_u ∂u/∂p + Φ_p,     ∂u/∂p = M (∂f/∂xc S_c + ∂f/∂y ∂q/∂x S_x)

(the fitting loop sees no noise and no quantisation, which are not differentiable). The
tick is an MX Function calling one SX substep function, so the generated C code holds the
model once. ``mapaccum`` chains ``chunk`` ticks; longer traces are simulated chunk by chunk
(a few Python calls), so one compiled library serves every trace length. The library is
compiled with :func:`wristdyn.codegen.compile_function` (cached on disk; uncompiled
fallback with a warning).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.codegen import compile_function
from wristdyn.exceptions import ParameterError, StabilityError
from wristdyn.identification.controller import CascadeController
from wristdyn.identification.models import IdentificationModel
from wristdyn.simulation.schemes import RK4

#: RK4's stability limit on the negative real axis, h·|λ| ≤ 2.785
_RK4_LIMIT = 2.785

FloatArray = NDArray[np.floating[Any]]


def rk4_step(model: IdentificationModel, x: Any, u: Any, p: Any, w: Any, h: float) -> Any:
    """One classical RK4 step of the model's ODE ẋ = rhs(x, u, p, w) with u, p and the load
    w held (:class:`~wristdyn.simulation.schemes.RK4`).

    x: state [state units]; u: input [input unit]; p: parameters [SI]; w: load [load
    unit] (CasADi symbols or numbers); h: step [s]. Returns the state after h.
    """
    return RK4().step(lambda xs: model.rhs(xs, u, p, w), x, h, ())


def substeps_for(model: IdentificationModel, ts: float, p: FloatArray | None = None) -> int:
    """Smallest number of RK4 substeps per sample that keeps the fastest mode of the model
    (at rest, :meth:`IdentificationModel.fastest_rate`) inside RK4's stability region with
    a 30 % margin: ``n_sub = ceil(1.3·Ts·|λ|max/2.785)`` (at least 1).

    ts: sample time [s]; p: parameter values [SI] (default nominal)
    """
    rate = model.fastest_rate(p)
    return max(1, math.ceil(1.3 * ts * rate / _RK4_LIMIT))


def _quantise(y: Any, resolution: float) -> Any:
    """Mid-tread quantiser ``res·round(y/res)`` (the encoder reports the nearest count)."""
    if resolution <= 0:
        return y
    return resolution * ca.floor(y / resolution + 0.5)


#: chunk Functions already built in this process, by structure (see LoopSimulator._key)
_FUNCTIONS: dict[tuple[Any, ...], Any] = {}


class _Buffered:
    """A Function evaluated on numpy arrays bound once through ``Function.buffer()``
    (empty inputs and outputs allowed, unlike :class:`wristdyn.codegen.BufferedCall`):
    converting CasADi DM results to numpy costs more than the compiled run itself."""

    def __init__(self, f: Any) -> None:
        self.function = f
        self._buf, self._trigger = f.buffer()
        self.inputs = [np.zeros(max(int(f.nnz_in(i)), 1)) for i in range(f.n_in())]
        self.outputs = [np.zeros(max(int(f.nnz_out(i)), 1)) for i in range(f.n_out())]
        for i, a in enumerate(self.inputs):
            self._buf.set_arg(i, a.data)
        for i, a in enumerate(self.outputs):
            self._buf.set_res(i, a.data)
        self._nnz_in = [int(f.nnz_in(i)) for i in range(f.n_in())]
        self._nnz_out = [int(f.nnz_out(i)) for i in range(f.n_out())]

    def set(self, i: int, value: Any) -> None:
        """Copy value (column-major nonzeros) into input i."""
        n = self._nnz_in[i]
        if n:
            self.inputs[i][:n] = np.asarray(value, dtype=float).reshape(-1, order="F")

    def out(self, i: int) -> FloatArray:
        """Output i's nonzeros (a view; copy before the next call)."""
        return self.outputs[i][: self._nnz_out[i]]

    def __call__(self) -> None:
        self._trigger()


@dataclass(frozen=True, eq=False)
class LoopSimulator:
    """Fixed-step simulation of a model, open loop or under a :class:`CascadeController`.

    model: the identification model
    ts: sample time [s]
    controller: the controller (None: open loop, the input is given)
    mixing: joint forces → model inputs (n_u × n_q) [1]; default identity (drive) or the
        antagonistic pairing of a rig plant
    free: names of the parameters whose sensitivities are propagated
    n_sub: RK4 substeps per sample (default :func:`substeps_for`)
    resolution: position quantisation step of the measurement fed back [position unit]
        (generation only; 0: none)
    chunk: samples per compiled mapaccum call
    compile: compile the chunk functions with :func:`wristdyn.codegen.compile_function`
    flags: compiler optimisation flags; default ``-O3`` for a drive, ``-O1`` for a rig
        plant (compiles the wrist's sensitivity code about twice as fast as ``-O3``; the
        library is cached on disk either way)
    """

    model: IdentificationModel
    ts: float
    controller: CascadeController | None = None
    mixing: FloatArray | None = None
    free: tuple[str, ...] = ()
    n_sub: int | None = None
    resolution: float = 0.0
    chunk: int = 1000
    compile: bool = True
    flags: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.ts <= 0 or not math.isfinite(self.ts):
            raise ParameterError(f"LoopSimulator: ts must be positive, got {self.ts!r}")
        if self.controller is not None and not math.isclose(self.controller.ts, self.ts):
            raise ParameterError(
                f"LoopSimulator: controller ts={self.controller.ts!r} s differs from the "
                f"trace's sample time {self.ts!r} s"
            )
        names = self.model.parameters().names
        for n in self.free:
            self.model.parameters().index(n)
        object.__setattr__(self, "free", tuple(n for n in names if n in set(self.free)))
        if self.n_sub is None:
            object.__setattr__(self, "n_sub", substeps_for(self.model, self.ts))
        mix = self.mixing
        if mix is None:
            from wristdyn.identification.models import PlantModel

            if isinstance(self.model, PlantModel):
                mix = self.model.antagonistic_mixing()
            else:
                mix = np.eye(self.model.n_u, self.model.n_q)
        mix = np.asarray(mix, dtype=float)
        if mix.shape != (self.model.n_u, self.model.n_q):
            raise ParameterError(
                f"LoopSimulator: mixing must be {self.model.n_u} x {self.model.n_q}, "
                f"got {mix.shape}"
            )
        object.__setattr__(self, "mixing", mix)
        if self.flags is None:
            from wristdyn.identification.models import PlantModel

            fl = ("-O1",) if isinstance(self.model, PlantModel) else ("-O3",)
            object.__setattr__(self, "flags", fl)

    # ---- sizes ------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """True under a controller."""
        return self.controller is not None

    @property
    def nc(self) -> int:
        """Controller state dimension (all joints)."""
        return 0 if self.controller is None else self.controller.n_states * self.model.n_q

    @property
    def nz(self) -> int:
        """Loop state dimension (plant and controller)."""
        return self.model.nx + self.nc

    @property
    def n_free(self) -> int:
        """Number of free parameters."""
        return len(self.free)

    @property
    def n_out(self) -> int:
        """Entries of out_k: q (n_q), v (n_q), u (n_u), y (n_q)."""
        return 3 * self.model.n_q + self.model.n_u

    def _free_index(self) -> list[int]:
        names = self.model.parameters().names
        return [names.index(n) for n in self.free]

    # ---- symbolic pieces ---------------------------------------------------------------

    @cached_property
    def _substep(self) -> ca.Function:
        """One RK4 substep and its Jacobians: (x, u, p, w) -> (x⁺, ∂x⁺/∂x, ∂x⁺/∂u, ∂x⁺/∂p_free)."""
        m = self.model
        x = ca.SX.sym("x", m.nx)
        u = ca.SX.sym("u", m.n_u)
        p = ca.SX.sym("p", len(m.parameters()))
        w = ca.SX.sym("w", m.n_q)
        xn = rk4_step(m, x, u, p, w, self.ts / float(self.n_sub or 1))
        # derivatives w.r.t. the free entries: substitute p_free symbols
        pfs = ca.SX.sym("pf", self.n_free)
        p_sub = ca.SX(p)
        for j, i in enumerate(self._free_index()):
            p_sub[i] = pfs[j]
        xn_f = ca.substitute(xn, p, p_sub)
        jx = ca.jacobian(xn_f, x)
        ju = ca.jacobian(xn_f, u)
        jp = ca.jacobian(xn_f, pfs) if self.n_free else ca.SX(m.nx, 0)
        return ca.Function(
            "ident_substep",
            [x, u, pfs, p, w],
            [xn_f, jx, ju, jp],
            ["x", "u", "pf", "p", "w"],
            ["xn", "jx", "ju", "jp"],
        )

    @cached_property
    def _plain_substep(self) -> ca.Function:
        m = self.model
        x = ca.SX.sym("x", m.nx)
        u = ca.SX.sym("u", m.n_u)
        p = ca.SX.sym("p", len(m.parameters()))
        w = ca.SX.sym("w", m.n_q)
        h = self.ts / float(self.n_sub or 1)
        return ca.Function("ident_plain_substep", [x, u, p, w], [rk4_step(m, x, u, p, w, h)])

    def _controller_fn(self, sens: bool) -> ca.Function:
        """(xc, r, y) -> (xc⁺, u[, ∂xc⁺/∂xc, ∂xc⁺/∂y, ∂u/∂xc, ∂u/∂y]) for all joints (SX)."""
        assert self.controller is not None
        c = self.controller
        n = self.model.n_q
        ns = c.n_states
        xc = ca.SX.sym("xc", self.nc)
        r = ca.SX.sym("r", n)
        y = ca.SX.sym("y", n)
        nxt, forces = [], []
        for j in range(n):
            xj, fj = c.step(xc[j * ns : (j + 1) * ns], r[j], y[j])
            nxt.append(xj)
            forces.append(fj)
        xcn = ca.vertcat(*nxt)
        u = ca.mtimes(ca.DM(self.mixing), ca.vertcat(*forces))
        outs = [xcn, u]
        names = ["xcn", "u"]
        if sens:
            outs += [
                ca.jacobian(xcn, xc),
                ca.jacobian(xcn, y),
                ca.jacobian(u, xc),
                ca.jacobian(u, y),
            ]
            names += ["dxc_xc", "dxc_y", "du_xc", "du_y"]
        return ca.Function("ident_ctrl", [xc, r, y], outs, ["xc", "r", "y"], names)

    def _tick(self, sens: bool) -> ca.Function:
        """The MX tick Function (see module doc)."""
        m = self.model
        n, nx, nc, npf = m.n_q, m.nx, self.nc, self.n_free
        p = ca.MX.sym("p", len(m.parameters()))
        pf = ca.MX.sym("pf", npf)
        x = ca.MX.sym("x", nx)
        xc = ca.MX.sym("xc", nc)
        w = ca.MX.sym("w", n)
        # per-sample input: reference (closed) or actuator input (open), and noise
        ext = ca.MX.sym("ext", n if self.closed else m.n_u)
        noise = ca.MX.sym("noise", n)
        sx = ca.MX.sym("sx", nx * npf)
        sc = ca.MX.sym("sc", nc * npf)
        Sx = ca.reshape(sx, nx, npf)
        Sc = ca.reshape(sc, nc, npf)
        # p with the free entries taken from pf
        idx = self._free_index()
        p_full = p
        if npf:
            parts = []
            for i in range(len(m.parameters())):
                parts.append(pf[idx.index(i)] if i in idx else p[i])
            p_full = ca.vertcat(*parts)
        q = x[:n]
        v = x[n : 2 * n]
        y = _quantise(q + noise, self.resolution)
        dy = Sx[:n, :]
        if self.closed:
            cfn = self._controller_fn(sens)
            res = cfn(xc, ext, y)
            xcn, u = res[0], res[1]
            if sens:
                dxc_xc, dxc_y, du_xc, du_y = res[2:]
                Scn = ca.mtimes(dxc_xc, Sc) + ca.mtimes(dxc_y, dy)
                dU = ca.mtimes(du_xc, Sc) + ca.mtimes(du_y, dy)
        else:
            xcn, u = xc, ext
            if sens:
                Scn = Sc
                dU = ca.MX.zeros(m.n_u, npf)
        xs = x
        if sens:
            sub = self._substep
            S = Sx
            for _ in range(int(self.n_sub or 1)):
                xs_next, jx, ju, jp = sub(xs, u, pf, p_full, w)
                S = ca.mtimes(jx, S) + ca.mtimes(ju, dU) + jp
                xs = xs_next
        else:
            plain = self._plain_substep
            for _ in range(int(self.n_sub or 1)):
                xs = plain(xs, u, p_full, w)
        out = ca.vertcat(q, v, u, y)
        ins = [x, xc, ext, w, noise, p, pf]
        in_names = ["x", "xc", "ext", "w", "noise", "p", "pf"]
        if sens:
            dout = ca.vertcat(dy, Sx[n : 2 * n, :], dU, dy)
            return ca.Function(
                "ident_tick_s",
                [x, xc, sx, sc, ext, w, noise, p, pf],
                [xs, xcn, ca.vec(S), ca.vec(Scn), out, ca.vec(dout)],
                ["x", "xc", "sx", "sc", "ext", "w", "noise", "p", "pf"],
                ["xn", "xcn", "sxn", "scn", "out", "dout"],
            )
        return ca.Function("ident_tick", ins, [xs, xcn, out], in_names, ["xn", "xcn", "out"])

    def _chunk(self, sens: bool) -> Any:
        """The chunk Function: ``chunk`` ticks by mapaccum, returning only the final
        accumulated states (and every sample's outputs), parameters given once."""
        tick = self._tick(sens)
        n_acc = 4 if sens else 2
        acc = tick.mapaccum("ident_acc_s" if sens else "ident_acc", self.chunk, n_acc)
        L = self.chunk
        ins = [ca.MX.sym(tick.name_in(i), tick.sparsity_in(i)) for i in range(tick.n_in())]
        args = list(ins[:n_acc])
        for i in range(n_acc, tick.n_in()):
            name = tick.name_in(i)
            if name in ("p", "pf"):
                args.append(ca.repmat(ins[i], 1, L))
            else:
                ins[i] = ca.MX.sym(name, tick.size1_in(i), L)
                args.append(ins[i])
        res = acc(*args)
        outs = [ca.densify(r[:, -1]) for r in res[:n_acc]] + [ca.densify(r) for r in res[n_acc:]]
        f = ca.Function(
            "ident_run_s" if sens else "ident_run",
            ins,
            outs,
            [tick.name_in(i) for i in range(tick.n_in())],
            [tick.name_out(i) for i in range(tick.n_out())],
        )
        return compile_function(f, flags=tuple(self.flags or ())) if self.compile else f

    def _key(self, sens: bool) -> tuple[Any, ...]:
        mix = np.asarray(self.mixing, dtype=float)
        return (
            self.model.structure_key(),
            repr(self.controller),
            self.ts,
            self.free,
            self.n_sub,
            self.resolution,
            self.chunk,
            self.compile,
            self.flags,
            mix.shape,
            mix.tobytes(),
            sens,
        )

    def _cached_chunk(self, sens: bool) -> Any:
        key = self._key(sens)
        f = _FUNCTIONS.get(key)
        if f is None:
            f = _FUNCTIONS[key] = self._chunk(sens)
        return f

    @cached_property
    def _chunk_plain(self) -> _Buffered:
        return _Buffered(self._cached_chunk(False))

    @cached_property
    def _chunk_sens(self) -> _Buffered:
        return _Buffered(self._cached_chunk(True))

    # ---- running ----------------------------------------------------------------------

    def initial_controller_state(self, r0: FloatArray, y0: FloatArray) -> FloatArray:
        """Controller state at rest for first reference r0 and measurement y0 (per joint)."""
        if self.controller is None:
            return np.zeros(0)
        return np.concatenate(
            [self.controller.init_state(float(r0[j]), float(y0[j])) for j in range(self.model.n_q)]
        )

    @staticmethod
    def _rows(a: Any, k: int, n: int, name: str) -> FloatArray:
        """(n, k) array from a (k,) or (k, n) per-sample sequence (None: zeros)."""
        if a is None:
            return np.zeros((n, k))
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 1 and n == 1 and arr.size == k:
            return arr.reshape(1, k).copy()
        if arr.shape == (k, n):
            return np.ascontiguousarray(arr.T)
        raise ParameterError(f"LoopSimulator: {name} must be (K,) or (K, {n}), got {arr.shape}")

    def run(
        self,
        ext: FloatArray,
        x0: FloatArray,
        p: FloatArray,
        *,
        load: FloatArray | None = None,
        noise: FloatArray | None = None,
        xc0: FloatArray | None = None,
        sensitivities: bool = False,
    ) -> tuple[FloatArray, FloatArray | None]:
        """Simulate K samples.

        ext: reference (closed loop, (K,) or (K, n_q)) [position unit] or input (open loop,
            (K,) or (K, n_u)) [input unit]
        x0: initial model state [SI]; p: full parameter vector [SI]
        load: external load per sample ((K,) or (K, n_q)) [load unit]; default zero
        noise: measurement noise added before quantisation ((K,) or (K, n_q)) [position
            unit]; default zero
        xc0: initial controller state (default at rest from ext[0] and the first
            measurement)
        sensitivities: also return ∂out/∂p_free
        Returns ``(out, dout)``: out (K, n_out) = [q, v, u, y] per sample (q, v at t_k, u
        applied from t_k, y the measured position); dout (K, n_out, n_free) or None.
        Raises :class:`StabilityError` if the run turns non-finite.
        """
        m = self.model
        k_total = int(np.asarray(ext).shape[0])
        n_ext = m.n_q if self.closed else m.n_u
        e = self._rows(ext, k_total, n_ext, "ext")
        w = self._rows(load, k_total, m.n_q, "load")
        nz = self._rows(noise, k_total, m.n_q, "noise")
        p = np.asarray(p, dtype=float).reshape(-1)
        pf = p[self._free_index()]
        x: Any = np.asarray(x0, dtype=float).reshape(-1)
        if xc0 is None:
            y0 = np.asarray(
                ca.evalf(_quantise(ca.DM(x[: m.n_q] + nz[:, 0]), self.resolution))
            ).reshape(-1)
            xc = self.initial_controller_state(e[:, 0], y0)
        else:
            xc = np.asarray(xc0, dtype=float).reshape(-1)
        L = self.chunk
        n_chunks = -(-k_total // L)
        pad = n_chunks * L - k_total
        if pad:
            e = np.hstack([e, np.repeat(e[:, -1:], pad, axis=1)])
            w = np.hstack([w, np.repeat(w[:, -1:], pad, axis=1)])
            nz = np.hstack([nz, np.zeros((m.n_q, pad))])
        outs = []
        douts = []
        npf = self.n_free
        sx: Any = np.zeros(m.nx * npf)
        sc: Any = np.zeros(self.nc * npf)
        for c in range(n_chunks):
            sl = slice(c * L, (c + 1) * L)
            call = self._chunk_sens if sensitivities else self._chunk_plain
            vals = [x, xc, sx, sc] if sensitivities else [x, xc]
            vals += [e[:, sl], w[:, sl], nz[:, sl], p, pf]
            for i, val in enumerate(vals):
                call.set(i, val)
            call()
            res = [call.out(i) for i in range(len(call.outputs))]
            if sensitivities:
                x, xc, sx, sc = (res[i].copy() for i in range(4))
                o = res[4].reshape(self.n_out, L, order="F").copy()
                douts.append(res[5].reshape(self.n_out * npf, L, order="F").copy())
            else:
                x, xc = res[0].copy(), res[1].copy()
                o = res[2].reshape(self.n_out, L, order="F").copy()
            outs.append(o)
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(o))):
                bad = np.flatnonzero(~np.all(np.isfinite(o), axis=0))
                k = c * L + (int(bad[0]) if bad.size else L - 1)
                raise StabilityError(
                    f"simulation of {m.name} turned non-finite at sample {k} "
                    f"(t = {k * self.ts:.6g} s); parameters {dict(zip(self.free, pf, strict=True))}"
                )
        out = np.hstack(outs)[:, :k_total].T
        if not sensitivities:
            return out, None
        dout = np.hstack(douts)[:, :k_total]
        dout = dout.reshape(self.n_out, npf, k_total, order="F").transpose(2, 0, 1)
        return out, dout

    def split_out(self, out: FloatArray) -> dict[str, FloatArray]:
        """Named views of an ``out`` array: position, velocity, input, measured."""
        n, nu = self.model.n_q, self.model.n_u
        return {
            "position": out[:, :n],
            "velocity": out[:, n : 2 * n],
            "input": out[:, 2 * n : 2 * n + nu],
            "measured": out[:, 2 * n + nu :],
        }


def simulate(
    sim: LoopSimulator,
    ext: FloatArray,
    x0: FloatArray,
    p: Sequence[float],
    **kw: Any,
) -> dict[str, FloatArray]:
    """Convenience: :meth:`LoopSimulator.run` without sensitivities, split by name."""
    out, _ = sim.run(np.asarray(ext, dtype=float), x0, np.asarray(p, dtype=float), **kw)
    return sim.split_out(out)
