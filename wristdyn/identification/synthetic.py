"""Synthetic identification traces with known parameters, generated on the fly (seeded).

* :func:`bang_bang_reference` — point-to-point moves with bang-bang acceleration (+a for
  half the move, −a for the other half, exact under a zero-order hold) to random targets
  within ±amplitude, separated by random dwells: many speed levels in both directions,
  rests (Coulomb switching) and acceleration steps (inertia).
* :func:`closed_loop_trace` — the model under a :class:`CascadeController` following a
  reference, with position noise and encoder quantisation in the feedback (the controller
  sees what the sensor gives), and optional noise on the recorded force.
* :func:`open_loop_trace` — the model driven by a given input.
* :func:`drive_example` / :func:`rig_example` — ready-made problems (true model,
  controller, trace) for tests, benchmarks, notebooks and studies.

Traces are :class:`wristdyn.trace.Trace` objects with channels ``position`` (measured),
``input`` (force/torque [N m or N], or motor voltages [V] for a rig), ``reference``,
optionally ``load``, and the noise-free ``true_position`` and ``true_velocity``; the true
parameters, the controller and the noise settings are in ``meta``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError
from wristdyn.identification.controller import CascadeController, PIDGains
from wristdyn.identification.loop import LoopSimulator
from wristdyn.identification.models import (
    DriveModel,
    IdentificationModel,
    PlantModel,
    friction_law,
)
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.trace import Trace

FloatArray = NDArray[np.floating[Any]]


def bang_bang_reference(
    duration: float,
    ts: float = 1e-3,
    amplitude: float = 1.0,
    acceleration: float = 20.0,
    dwell: tuple[float, float] = (0.1, 0.5),
    min_move: float = 0.1,
    seed: int | np.random.Generator = 0,
    start: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """A bang-bang-acceleration point-to-point reference (module doc).

    duration: length [s]; ts: sample time [s]
    amplitude: targets are drawn uniformly in [−amplitude, amplitude] [rad or m]
    acceleration: nominal acceleration magnitude a [rad/s² or m/s²]; each move of
        distance d takes 2·n samples with n = max(1, round(sqrt(d/a)/ts)) and uses
        a' = d/(n·ts)² so that it ends exactly at the target at rest
    dwell: range of the rest time after each move [s]
    min_move: smallest move, as a fraction of the amplitude [1]
    seed: seed or Generator (``np.random.default_rng``)
    start: initial position [rad or m]
    Returns ``(t [s], r [rad or m])`` with K = round(duration/ts) samples.
    """
    require_positive(
        "bang_bang_reference",
        duration=duration,
        ts=ts,
        amplitude=amplitude,
        acceleration=acceleration,
    )
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    k_total = round(duration / ts)
    acc = np.zeros(k_total)
    k = max(1, round(float(rng.uniform(*dwell)) / ts))
    pos = start
    while k < k_total:
        target = pos
        while abs(target - pos) < min_move * amplitude:
            target = float(rng.uniform(-amplitude, amplitude))
        d = target - pos
        n = max(1, round(math.sqrt(abs(d) / acceleration) / ts))
        a = d / (n * ts) ** 2
        acc[k : min(k + n, k_total)] = a
        acc[min(k + n, k_total) : min(k + 2 * n, k_total)] = -a
        k += 2 * n + max(1, round(float(rng.uniform(*dwell)) / ts))
        pos = target
    # exact ZOH integration: v[k+1] = v[k] + a[k]·ts, r[k+1] = r[k] + v[k]·ts + a[k]·ts²/2
    v = np.concatenate([[0.0], np.cumsum(acc[:-1]) * ts])
    r = start + np.concatenate([[0.0], np.cumsum(v[:-1] * ts + acc[:-1] * ts**2 / 2)])
    return np.arange(k_total) * ts, r


def _channel(a: FloatArray) -> FloatArray:
    return a[:, 0] if a.ndim == 2 and a.shape[1] == 1 else a


def _simulate(
    model: IdentificationModel,
    p: FloatArray,
    ext: FloatArray,
    ts: float,
    controller: CascadeController | None,
    *,
    position_noise: float,
    resolution: float,
    force_noise: float,
    load: FloatArray | None,
    seed: int | np.random.Generator,
    n_sub: int | None,
    q0: FloatArray | None,
    mixing: FloatArray | None,
    compile: bool,
) -> tuple[dict[str, FloatArray], FloatArray]:
    require_nonnegative(
        "synthetic trace",
        position_noise=position_noise,
        resolution=resolution,
        force_noise=force_noise,
    )
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    k_total = ext.shape[0]
    sim = LoopSimulator(
        model, ts, controller, mixing=mixing, n_sub=n_sub, resolution=resolution, compile=compile
    )
    noise = position_noise * rng.standard_normal((k_total, model.n_q))
    q_init = np.zeros(model.n_q) if q0 is None else np.asarray(q0, dtype=float).reshape(-1)
    x0 = model.initial_state(q_init, np.zeros(model.n_q))
    out, _ = sim.run(ext, x0, p, load=load, noise=noise)
    sig = sim.split_out(out)
    force = sig["input"] + force_noise * rng.standard_normal(sig["input"].shape)
    return {**sig, "input": force}, noise


def _trace(
    model: IdentificationModel,
    p: FloatArray,
    sig: Mapping[str, FloatArray],
    ts: float,
    reference: FloatArray | None,
    load: FloatArray | None,
    source: str,
    meta: dict[str, Any],
) -> Trace:
    k_total = sig["position"].shape[0]
    chans: dict[str, FloatArray] = {
        "position": _channel(sig["measured"]),
        "input": _channel(sig["input"]),
        "true_position": _channel(sig["position"]),
        "true_velocity": _channel(sig["velocity"]),
    }
    units = {
        "position": model.position_unit,
        "input": model.input_unit,
        "true_position": model.position_unit,
        "true_velocity": model.velocity_unit,
    }
    if reference is not None:
        chans["reference"] = _channel(np.asarray(reference, dtype=float))
        units["reference"] = model.position_unit
    if load is not None:
        chans["load"] = load
        units["load"] = model.load_unit
    pv = model.parameters().with_values(p)
    meta = {
        **meta,
        "true_parameters": {n: pv[n] for n in pv.names},
        "model": model.name,
    }
    return Trace(np.arange(k_total) * ts, chans, units, source, meta)


def closed_loop_trace(
    model: IdentificationModel,
    controller: CascadeController,
    reference: FloatArray,
    *,
    p: FloatArray | None = None,
    position_noise: float = 0.0,
    resolution: float = 0.0,
    force_noise: float = 0.0,
    load: FloatArray | None = None,
    seed: int | np.random.Generator = 0,
    n_sub: int | None = None,
    mixing: FloatArray | None = None,
    compile: bool = True,
) -> Trace:
    """Simulate the model under the controller and record a trace (module doc).

    model: the true model; p: its full parameter vector [SI] (default nominal)
    controller: the controller (its ts is the sample time)
    reference: (K,) or (K, n_q) [position unit]; the plant starts at rest at reference[0]
    position_noise: σ of white noise added to the position before quantisation [pos. unit]
    resolution: encoder step of the mid-tread quantiser [position unit]; 0: none
    force_noise: σ of white noise on the recorded force/input [input unit]
    load: known external load (K,) or (K, n_q) [load unit]
    seed: seed of the noise; n_sub: RK4 substeps per sample (default from the model);
    mixing: joint forces → inputs (rig default: antagonistic pairs)
    """
    ts = controller.ts
    pv = model.parameters().array if p is None else np.asarray(p, dtype=float)
    ref = np.asarray(reference, dtype=float)
    q0 = ref[0].reshape(-1) if ref.ndim == 2 else ref[:1]
    sig, _ = _simulate(
        model,
        pv,
        ref,
        ts,
        controller,
        position_noise=position_noise,
        resolution=resolution,
        force_noise=force_noise,
        load=load,
        seed=seed,
        n_sub=n_sub,
        q0=q0,
        mixing=mixing,
        compile=compile,
    )
    meta = {
        "controller": controller.to_dict(),
        "position_noise": position_noise,
        "resolution": resolution,
        "force_noise": force_noise,
        "seed": seed if isinstance(seed, int) else "generator",
    }
    src = f"simulated: closed-loop {model.name}, {len(ref)} samples, seed {meta['seed']}"
    return _trace(model, pv, sig, ts, ref, load, src, meta)


def open_loop_trace(
    model: IdentificationModel,
    inputs: FloatArray,
    ts: float,
    *,
    p: FloatArray | None = None,
    q0: FloatArray | None = None,
    position_noise: float = 0.0,
    resolution: float = 0.0,
    load: FloatArray | None = None,
    seed: int | np.random.Generator = 0,
    n_sub: int | None = None,
    compile: bool = True,
) -> Trace:
    """Simulate the model driven by ``inputs`` ((K,) or (K, n_u) [input unit]) from rest at
    q0 [position unit] and record a trace; noise and quantisation as in
    :func:`closed_loop_trace`."""
    pv = model.parameters().array if p is None else np.asarray(p, dtype=float)
    sig, _ = _simulate(
        model,
        pv,
        np.asarray(inputs, dtype=float),
        ts,
        None,
        position_noise=position_noise,
        resolution=resolution,
        force_noise=0.0,
        load=load,
        seed=seed,
        n_sub=n_sub,
        q0=q0,
        mixing=None,
        compile=compile,
    )
    meta = {"position_noise": position_noise, "resolution": resolution, "seed": seed}
    src = f"simulated: open-loop {model.name}, {len(inputs)} samples"
    return _trace(model, pv, sig, ts, None, load, src, meta)


# ------------------------------------------------------------------ ready-made problems


#: true values of the example drives [SI], per friction variant (revolute units)
EXAMPLE_DRIVES: dict[str, dict[str, float]] = {
    "coulomb-viscous": {"inertia": 0.01, "viscous": 0.05, "coulomb": 0.2, "offset": 0.03},
    "asymmetric": {
        "inertia": 0.01,
        "viscous_pos": 0.05,
        "viscous_neg": 0.07,
        "coulomb_pos": 0.2,
        "coulomb_neg": 0.15,
        "offset": 0.03,
    },
    "stribeck": {
        "inertia": 0.01,
        "viscous": 0.05,
        "coulomb": 0.2,
        "static": 0.3,
        "stribeck_velocity": 0.2,
        "stribeck_exponent": 2.0,
    },
    "lugre": {
        "inertia": 0.01,
        "sigma0": 50.0,
        "sigma1": 0.5,
        "sigma2": 0.05,
        "coulomb": 0.2,
        "static": 0.3,
        "stribeck_velocity": 0.2,
        "stribeck_exponent": 2.0,
    },
}


def example_controller(ts: float = 1e-3, fir_taps: tuple[float, ...] = (1.0,)) -> CascadeController:
    """Cascade controller of the example drives: velocity PI (kp 1 N m s/rad, ki 20 N m/rad:
    ~100 rad/s bandwidth on 0.01 kg m²), position P (kp 20 1/s), ±3 N m saturation."""
    return CascadeController(
        ts=ts,
        position=PIDGains(kp=20.0),
        velocity=PIDGains(kp=1.0, ki=20.0),
        fir_taps=fir_taps,
        u_min=-3.0,
        u_max=3.0,
        drive_gain=1.0,
    )


@dataclass(frozen=True, eq=False)
class Example:
    """A synthetic identification problem.

    model: the true model (its nominal parameters are the truth)
    controller: the controller the trace was recorded under
    trace: the recorded trace
    true: the true parameter values by name [SI]
    """

    model: IdentificationModel
    controller: CascadeController
    trace: Trace
    true: dict[str, float]


def drive_example(
    friction: str = "coulomb-viscous",
    *,
    duration: float = 10.0,
    ts: float = 1e-3,
    noisy: bool = False,
    position_noise: float = 1e-5,
    resolution: float = 2 * math.pi / 2**16,
    force_noise: float = 0.0,
    kind: str = "revolute",
    seed: int = 0,
    amplitude: float = 1.0,
    acceleration: float = 20.0,
    load: bool = False,
    fir_taps: tuple[float, ...] | None = None,
    compile: bool = True,
    eps: float = 0.02,
) -> Example:
    """A 1-DOF drive with known friction under :func:`example_controller`, following a
    :func:`bang_bang_reference` (seeded).

    friction: variant (keys of :data:`EXAMPLE_DRIVES`)
    duration [s], ts [s]: trace length and sample time
    noisy: add position noise (σ ``position_noise`` [rad or m]) and encoder quantisation
        (``resolution``, default a 16-bit encoder, 2π/65536 rad) in the feedback; the controller
        then uses a 4-tap moving-average prefilter unless ``fir_taps`` is given
    force_noise: σ of the recorded force noise [N m or N]
    kind: ``"revolute"`` or ``"prismatic"``
    load: add a known sinusoidal external load (0.05 N m at 0.3 Hz) as channel ``load``
    eps: smoothing speed of the friction law [rad/s or m/s]
    """
    if friction not in EXAMPLE_DRIVES:
        raise ParameterError(
            f"drive_example: unknown friction {friction!r}; choices: {', '.join(EXAMPLE_DRIVES)}"
        )
    true = dict(EXAMPLE_DRIVES[friction])
    inertia = true.pop("inertia")
    law = friction_law(friction, **true)
    model = DriveModel(law, inertia, kind, eps)  # type: ignore[arg-type]
    taps = fir_taps if fir_taps is not None else ((0.25,) * 4 if noisy else (1.0,))
    ctl = example_controller(ts, taps)
    rng = np.random.default_rng(seed)
    _, r = bang_bang_reference(duration, ts, amplitude, acceleration, seed=rng)
    w = None
    if load:
        w = 0.05 * np.sin(2 * math.pi * 0.3 * np.arange(len(r)) * ts)
    trace = closed_loop_trace(
        model,
        ctl,
        r,
        position_noise=position_noise if noisy else 0.0,
        resolution=resolution if noisy else 0.0,
        force_noise=force_noise,
        load=w,
        seed=rng,
        compile=compile,
    )
    return Example(model, ctl, trace, {n: model.parameters()[n] for n in model.parameters()})


#: controller gains of the rig examples (joint position P, joint velocity PI [V per rad/s])
RIG_CONTROLLERS: dict[str, CascadeController] = {
    "tendon_rig_1dof": CascadeController(
        ts=1e-3,
        position=PIDGains(kp=15.0),
        velocity=PIDGains(kp=2.0, ki=20.0),
        u_min=-10.0,
        u_max=10.0,
    ),
    "spherical_wrist_3dof": CascadeController(
        ts=1e-3,
        position=PIDGains(kp=10.0),
        velocity=PIDGains(kp=2.0, ki=20.0),
        u_min=-10.0,
        u_max=10.0,
    ),
}


#: default (amplitude [rad], acceleration [rad/s²]) of the rig examples' references, within
#: what the motors reach at 10 V (thesis 5.7: Y is about 3.5 times slower than X and Z)
RIG_REFERENCES: dict[str, tuple[float, float]] = {
    "tendon_rig_1dof": (0.4, 5.0),
    "spherical_wrist_3dof": (0.15, 1.0),
}


def rig_example(
    rig: str,
    *,
    duration: float = 2.0,
    noisy: bool = False,
    position_noise: float = 1e-4,
    seed: int = 0,
    amplitude: float | None = None,
    acceleration: float | None = None,
    true: Mapping[str, float] | None = None,
    compile: bool = False,
) -> Example:
    """A rig plant under a per-joint cascade (:data:`RIG_CONTROLLERS`, antagonistic
    voltage pairs), every joint following its own :func:`bang_bang_reference`.

    rig: ``"tendon_rig_1dof"`` or ``"spherical_wrist_3dof"``
    duration [s]; noisy: position noise σ ``position_noise`` [rad]; seed
    amplitude [rad], acceleration [rad/s²]: of the references (default
        :data:`RIG_REFERENCES`)
    true: parameter values replacing the nominal ones (the truth) [SI]
    compile: compile the generating simulation (off by default: one short run of a rig
        costs less uncompiled than the C compilation of its plant)
    """
    model = PlantModel(rig)
    ctl = RIG_CONTROLLERS[rig]
    amp_default, acc_default = RIG_REFERENCES[rig]
    amplitude = amp_default if amplitude is None else amplitude
    acceleration = acc_default if acceleration is None else acceleration
    rng = np.random.default_rng(seed)
    refs = [
        bang_bang_reference(duration, ctl.ts, amplitude, acceleration, seed=rng)[1]
        for _ in range(model.n_q)
    ]
    ref = np.column_stack(refs)
    pv = model.parameters()
    if true:
        pv = pv.replace(**dict(true))
    trace = closed_loop_trace(
        model,
        ctl,
        ref,
        p=pv.array,
        position_noise=position_noise if noisy else 0.0,
        seed=rng,
        compile=compile,
    )
    return Example(model, ctl, trace, {n: pv[n] for n in pv.names})
