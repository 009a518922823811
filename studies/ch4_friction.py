"""Study: rig-1 simulation vs "experiment" and the friction fit of thesis 4.4-4.5.

The thesis fitted static 0.003 and kinetic .0023 friction at the rotor shaft of its
SimMechanics model until the simulated 45° step matched the experiment, with a mean
absolute difference of 1.0636° ("less than 2.3 % error on a 45° step"). The thesis calls
the two numbers coefficients; they went into a joint stiction actuator, which takes
torques, so they are read as torques [N m] at the shaft (:mod:`wristdyn.friction._rig1`).

Here the experiment is synthetic and its friction is unknown to the fit:

* **experiment**: rig 1 under the thesis's PID cascade (ZN gains of the model, from
  ``studies/ch3_rig1.py``), with the shaft friction levels perturbed by a seeded random
  factor (not shown to the fit), measurement noise on the pot (2 mV) and tachs (0.05 V)
  and the 12-bit ADC quantisation of both in the loop
  (:class:`~wristdyn.control.sensors.Potentiometer`,
  :class:`~wristdyn.control.sensors.Tachogenerator`);
  the recorded angle is the quantised pot reading;
* **simulation**: the same rig and controller, noise-free, with the thesis's levels;
* **procedure** (thesis 4.5): mean |θ_sim − θ_exp| over the step;
* **fit**: least squares on the trace residual θ_sim(T_s, T_k) − θ_exp (parameters
  ln T_k and ln(T_s − T_k), so T_s > T_k > 0), started from the best point of a batched
  grid and refined by :func:`scipy.optimize.least_squares` with a forward-difference
  Jacobian from one batched run of three parameter sets per iteration; repeated over
  independent noise realisations of the experiment, whose scatter is the honest
  uncertainty (the exact model is nonsmooth in the levels, so σ²(JᵀJ)⁻¹ is not).

Run alone: ``python studies/ch4_friction.py --out results [--short]``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from wristdyn.closed_loop import cascade_controller, rig_plant, sensed_plant, step_reference
from wristdyn.control.sensors import Potentiometer, Tachogenerator
from wristdyn.friction._rig1 import RIG1_KINETIC, RIG1_STATIC
from wristdyn.simulation import ClosedLoop, Controller, SimOptions, measurement_noise
from wristdyn.study import Report, load_study, save_figure
from wristdyn.units import deg2rad, rad2deg

RIG = "tendon_rig_1dof"
STEP_DEG = 45.0
#: the thesis's result (4.5) [deg]
THESIS_MEAN_DIFF = 1.0636
#: seed of the undisclosed "true" friction and of the sensor noise
SEED = 2005
#: length of the compared step response [s] — the step and its settling; later the
#: dead-zone hunting of the PID makes the trace depend chaotically on every detail
HORIZON = 1.5
#: relative forward-difference step of the Jacobian in log space [1]
FD_STEP = 0.05


def true_friction(seed: int = SEED) -> tuple[float, float]:
    """The experiment's (static, kinetic) shaft friction [N m]: the thesis's levels times
    a seeded factor exp(±U(0.3, 0.6)) on the kinetic level, the static/kinetic ratio 1.3
    (thesis 4.5) times exp(U(−0.15, 0.15)), at least 1.05."""
    rng = np.random.default_rng(seed)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    kinetic = RIG1_KINETIC * math.exp(sign * rng.uniform(0.3, 0.6))
    ratio = max(1.05, RIG1_STATIC / RIG1_KINETIC * math.exp(rng.uniform(-0.15, 0.15)))
    return ratio * kinetic, kinetic


def quantised(
    controller: Controller, n_pot: int, pot: Potentiometer, tach: Tachogenerator
) -> Controller:
    """The controller behind the DAQ: the first n_pot measurements [rad] through the pot's
    ADC, the rest [rad/s] through the tach's ADC (quantisation of signal + noise)."""
    ny = controller.step.size1_in(1)
    xc = ca.SX.sym("xc", controller.step.size1_in(0))
    y = ca.SX.sym("y", ny)
    r = ca.SX.sym("r", controller.step.size1_in(2))
    pc = ca.SX.sym("pc", controller.step.size1_in(3))
    yq = ca.vertcat(*[pot.measure(y[i]) if i < n_pot else tach.measure(y[i]) for i in range(ny)])
    x_next, u = controller.step(xc, yq, r, pc)
    step = ca.Function(
        f"{controller.name}_daq",
        [xc, y, r, pc],
        [x_next, u],
        ["xc", "y", "r", "pc"],
        ["xc_next", "u"],
    )
    return Controller(
        step=step,
        states=controller.states,
        references=controller.references,
        params=controller.params,
        ts=controller.ts,
        initial_state=controller.initial_state,
        name=f"{controller.name}_daq",
    )


def friction_set(joint: str, static: float, kinetic: float) -> dict[str, float]:
    """Plant parameter override for the shaft friction levels [N m]."""
    return {f"joint.{joint}.static": static, f"joint.{joint}.coulomb": kinetic}


def to_levels(x: np.ndarray) -> tuple[float, float]:
    """(static, kinetic) [N m] from x = (ln T_k, ln(T_s − T_k))."""
    k = math.exp(float(x[0]))
    return k + math.exp(float(x[1])), k


def from_levels(static: float, kinetic: float) -> np.ndarray:
    """x = (ln T_k, ln(T_s − T_k)) from the levels [N m] (T_s > T_k > 0)."""
    return np.array([math.log(kinetic), math.log(static - kinetic)])


def fit_trial(
    sim_loop: ClosedLoop,
    x0: np.ndarray,
    ref: np.ndarray,
    joint: str,
    q_exp: np.ndarray,
    starts: list[tuple[float, float]],
    q_starts: list[np.ndarray],
    max_nfev: int,
) -> dict[str, Any]:
    """Least-squares fit of (static, kinetic) [N m] to one experiment trace [deg].

    starts, q_starts: candidate levels and their simulated traces [deg] (the grid and the
    thesis's levels); the fit starts from the one with the smallest squared residual.
    Returns the fitted levels, the residual of the fit [deg] and the number of batched
    calls (3 runs each: the point and its two forward differences).
    """
    sse = [float(np.sum((q - q_exp) ** 2)) for q in q_starts]
    best = int(np.argmin(sse))
    cache: dict[tuple[float, ...], tuple[np.ndarray, np.ndarray]] = {}

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(np.round(x, 12))
        if key not in cache:
            xs = [x, x + np.array([FD_STEP, 0.0]), x + np.array([0.0, FD_STEP])]
            trs = sim_loop.simulate_batch(x0, ref, [friction_set(joint, *to_levels(v)) for v in xs])
            res = [rad2deg(tr[f"q.{joint}"]) - q_exp for tr in trs]
            jac = np.column_stack([(res[1] - res[0]) / FD_STEP, (res[2] - res[0]) / FD_STEP])
            cache[key] = (res[0], jac)
        return cache[key]

    sol = least_squares(
        lambda x: evaluate(x)[0],
        from_levels(*starts[best]),
        jac=lambda x: evaluate(x)[1],
        method="trf",
        bounds=(np.log([1e-5, 1e-6]), np.log([0.1, 0.1])),
        max_nfev=max_nfev,
    )
    static, kinetic = to_levels(sol.x)
    residual = evaluate(sol.x)[0]
    return {
        "static": static,
        "kinetic": kinetic,
        "residual": residual,
        "batches": len(cache),
        "start": starts[best],
    }


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Experiments vs nominal simulation, batched grid + least-squares fit of the two
    levels, repeated over independent noise realisations."""
    import matplotlib.pyplot as plt

    out = Path(out)
    rep = Report("Rig-1 simulation vs experiment and the shaft friction fit (thesis 4.4-4.5)")
    ch3 = load_study("ch3_rig1")
    pl = rig_plant(RIG)
    joint = pl.joint_names[0]
    sp = sensed_plant(pl)
    ctl = cascade_controller(pl, ch3.zn_cascade(pl))
    pot, tach = Potentiometer(), Tachogenerator()
    opts = SimOptions(n_sub=10)
    ref = step_reference(pl, {joint: deg2rad(STEP_DEG)}, HORIZON)
    k = len(ref)
    x0 = pl.initial_state()
    n_trials = 3 if short else 6
    max_nfev = 6 if short else 15

    # ---- the experiments: one rig (undisclosed friction), independent sensor noise
    s_true, k_true = true_friction()
    sigma = {f"pot.{joint}": pot.noise_sigma / pot.gain}
    sigma.update({f"tach.{t}": tach.noise_sigma / tach.gain for t in pl.tendon_names})
    noise = np.stack([measurement_noise(sp, k, sigma, seed=SEED + 1 + i) for i in range(n_trials)])
    t0 = time.perf_counter()
    exp_loop = ClosedLoop(sp, quantised(ctl, pl.n, pot, tach), opts)
    exp_trs = exp_loop.simulate_batch(
        x0, ref, [friction_set(joint, s_true, k_true)] * n_trials, noise=noise
    )
    q_exps = [
        rad2deg(np.asarray(pot.measure(tr[f"pot.{joint}_meas"]), dtype=float)) for tr in exp_trs
    ]
    print(
        f"[ch4_friction] {n_trials} experiments (noise, ADC, undisclosed friction): "
        f"{time.perf_counter() - t0:.1f} s"
    )

    # ---- batched grid (noise-free model), the thesis's and the true levels appended
    sim_loop = ClosedLoop(sp, ctl, opts)
    k_scales = np.geomspace(0.4, 2.5, 5 if short else 9)
    ratios = (1.05, 1.3, 1.7) if short else (1.05, 1.2, 1.4, 1.7)
    grid = [(r * RIG1_KINETIC * f, RIG1_KINETIC * f) for f in k_scales for r in ratios]
    levels = [*grid, (RIG1_STATIC, RIG1_KINETIC), (s_true, k_true)]
    t0 = time.perf_counter()
    runs = sim_loop.simulate_batch(x0, ref, [friction_set(joint, *lv) for lv in levels])
    print(f"[ch4_friction] grid: {len(runs)} runs in {time.perf_counter() - t0:.1f} s")
    q_runs = [rad2deg(tr[f"q.{joint}"]) for tr in runs]
    q_nom, q_true = q_runs[-2], q_runs[-1]

    # ---- per experiment: thesis procedure and the fit
    trials = []
    for i, q_exp in enumerate(q_exps):
        t0 = time.perf_counter()
        fit = fit_trial(sim_loop, x0, ref, joint, q_exp, levels[:-1], q_runs[:-1], max_nfev)
        trial = {
            "mad_nominal": float(np.mean(np.abs(q_nom - q_exp))),
            "mad_true": float(np.mean(np.abs(q_true - q_exp))),
            "mad_fit": float(np.mean(np.abs(fit["residual"]))),
            "static_fit": fit["static"],
            "kinetic_fit": fit["kinetic"],
            "batches": fit["batches"],
        }
        trials.append(trial)
        if i == 0:
            q_fit0 = fit["residual"] + q_exp
        print(
            f"[ch4_friction] experiment {i}: fit in {time.perf_counter() - t0:.1f} s "
            f"({fit['batches']} batches of 3); mean |diff| thesis {trial['mad_nominal']:.4f}, "
            f"fitted {trial['mad_fit']:.4f}, true {trial['mad_true']:.4f} deg; static "
            f"{fit['static']:.4g}, kinetic {fit['kinetic']:.4g} N m"
        )

    def mean(key: str) -> float:
        return float(np.mean([tr[key] for tr in trials]))

    def spread(key: str) -> float:
        return float(np.std([tr[key] for tr in trials], ddof=1))

    # ---- identifiability under the model's default (velocity-loop dominated) cascade
    t0 = time.perf_counter()
    dflt = ClosedLoop(sp, cascade_controller(pl), opts).simulate_batch(
        x0,
        ref,
        [
            friction_set(joint, RIG1_STATIC, RIG1_KINETIC),
            friction_set(joint, 2 * RIG1_STATIC, 2 * RIG1_KINETIC),
        ],
    )
    d_default = float(np.mean(np.abs(rad2deg(dflt[1][f"q.{joint}"] - dflt[0][f"q.{joint}"]))))
    print(f"[ch4_friction] default-cascade sensitivity: {time.perf_counter() - t0:.1f} s")
    tau_motors = sum(gm.gearbox.efficiency * gm.ratio * gm.motor.coulomb for gm in pl.drive.motors)

    above = sum(tr["kinetic_fit"] > k_true for tr in trials)
    # ---- table
    mad_nominal, mad_fit, mad_true = mean("mad_nominal"), mean("mad_fit"), mean("mad_true")
    rep.add(
        "mean_diff_nominal",
        mad_nominal,
        THESIS_MEAN_DIFF,
        f"deg; mean abs(θ_sim − θ_exp) over the {HORIZON:g} s of the 45° step, thesis levels; "
        f"mean of {n_trials} experiments",
        label="mean difference, thesis friction [deg]",
    )
    rep.add(
        "mean_diff_nominal_percent",
        100 * mad_nominal / STEP_DEG,
        100 * THESIS_MEAN_DIFF / STEP_DEG,
        "% of 45°; the thesis writes 'less than 2.3 %', but 1.0636/45 = 2.36 %",
        label="mean difference, % of the step",
    )
    rep.add(
        "mean_diff_fitted",
        mad_fit,
        None,
        "deg; simulation with each experiment's fitted levels",
        label="mean difference, fitted friction [deg]",
    )
    rep.add(
        "mean_diff_true",
        mad_true,
        None,
        "deg; noise-free simulation with the TRUE levels vs the experiments: sensor noise, "
        "quantisation and the stick-slip history they change",
        label="mean difference, true friction [deg]",
    )
    rep.add(
        "static_nominal",
        RIG1_STATIC,
        0.003,
        "N m at the shaft (the thesis's 'coefficient' read as a torque)",
        label="static friction, thesis [N m]",
    )
    rep.add(
        "kinetic_nominal",
        RIG1_KINETIC,
        0.0023,
        "N m at the shaft",
        label="kinetic friction, thesis [N m]",
    )
    rep.add(
        "static_true",
        s_true,
        None,
        f"N m; the experiments' rig, seeded ({SEED}), hidden from the fit",
        label="static friction, true [N m]",
    )
    rep.add(
        "kinetic_true",
        k_true,
        None,
        f"N m; the experiments' rig, seeded ({SEED}), hidden from the fit",
        label="kinetic friction, true [N m]",
    )
    rep.add(
        "static_fit_mean",
        mean("static_fit"),
        None,
        f"N m; mean ± {spread('static_fit'):.2g} (std over {n_trials} experiments)",
        label="static friction, fitted [N m]",
    )
    rep.add(
        "kinetic_fit_mean",
        mean("kinetic_fit"),
        None,
        f"N m; mean ± {spread('kinetic_fit'):.2g} (std over {n_trials} experiments)",
        label="kinetic friction, fitted [N m]",
    )
    rep.add(
        "grid_runs",
        len(runs),
        None,
        "closed-loop runs in one batched call",
        label="grid size (+ thesis, true)",
    )
    rep.add(
        "lsq_batches",
        int(sum(tr["batches"] for tr in trials)),
        None,
        "batched calls of 3 runs (residual + forward differences), all experiments",
        label="least-squares batches",
    )
    rep.add(
        "sensitivity_default_cascade",
        d_default,
        None,
        "deg; mean abs(Δθ) between the thesis levels and twice them under the model's default "
        "cascade (PI velocity loops, slow position integral)",
        label="2x friction, default cascade: mean abs(Δθ) [deg]",
    )
    rep.add(
        "sensitivity_zn_cascade",
        float(np.mean(np.abs(q_true - q_nom))),
        None,
        "deg; mean abs(Δθ) between thesis and true levels under the ZN cascade (noise-free)",
        label="true vs thesis friction, ZN cascade: mean abs(Δθ) [deg]",
    )
    rep.add(
        "pot_lsb_deg",
        rad2deg(pot.adc.lsb / pot.gain),
        None,
        "deg; one ADC step of the pot reading",
        label="pot quantisation step [deg]",
    )
    rep.add(
        "gearmotor_friction_at_shaft",
        tau_motors,
        None,
        "N m; Σ η N T_c of the two gearmotors (catalogue friction through the 65.5:1 boxes)",
        label="gearmotor Coulomb friction at the shaft [N m]",
    )
    rep.metrics["trials"] = trials
    rep.paragraph(
        "**Procedure.** As in thesis 4.5 the simulation and the experiment are compared by the "
        "mean absolute angle difference over the 45° step. With the thesis's levels it is "
        f"{mad_nominal:.3f}° (mean of {n_trials} experiments); the least-squares fit brings it "
        f"to {mad_fit:.3f}°. The thesis's 1.0636° is {THESIS_MEAN_DIFF / mad_nominal:.0f}x "
        "what friction, noise and quantisation leave here: its mismatch must have come mostly "
        "from elsewhere (motor spread, slack, the velocity-driver tendon model of 4.4)."
    )
    rep.paragraph(
        "**Identifiability.** The fit lowers the difference but does not recover the friction: "
        f"the true levels ({s_true:.4g}, {k_true:.4g} N m) give {mad_true:.3f}°, worse than "
        f"the fitted ones, and {above} of {n_trials} fitted kinetic levels lie above the true "
        "one (the noise-free model explains the noise-driven hunting by extra friction: a "
        "biased output-error fit). After "
        "the step the ZN loop hunts in the ±0.25° dead zone; the friction shifts the phase of "
        "that stick-slip cycle, and so does the sensor noise, so the trace difference measures "
        "the noise as much as the friction. Physically the shaft friction (3 mN m) is about "
        f"1/{tau_motors / RIG1_STATIC:.0f} of the friction the two gearmotors bring to the "
        f"shaft ({tau_motors:.2f} N m): under the model's default cascade, whose velocity loops "
        f"hold the motor speeds, doubling it moves the trace by {d_default:.4f}°, below one pot "
        "quantisation step. A 45° step cannot identify the thesis's friction levels; a "
        "dedicated test (slow constant-speed sweeps with the motor currents measured) would."
    )

    # ---- figures
    t = exp_trs[0].time
    q_exp = q_exps[0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(t, q_exp, "k", lw=0.8, label="experiment 0 (pot, ADC)")
    a1.plot(t, q_nom, label="simulation, thesis friction")
    a1.plot(t, q_fit0, "--", label="simulation, fitted friction")
    a1.set_ylabel("shaft angle [deg]")
    a1.legend()
    for q, lab, ls in ((q_nom, "thesis", "-"), (q_fit0, "fitted", "-"), (q_true, "true", ":")):
        d = np.abs(q - q_exp)
        a2.plot(t, d, ls, label=f"{lab} friction (mean {np.mean(d):.3f}°)")
    a2.set_xlabel("time [s]")
    a2.set_ylabel("abs(simulation − experiment) [deg]")
    a2.legend(fontsize=8)
    save_figure(fig, out / "sim_vs_experiment.png")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    g = np.array(grid)
    mad0 = [float(np.mean(np.abs(q - q_exp))) for q in q_runs[: len(grid)]]
    sc = ax.scatter(1e3 * g[:, 1], 1e3 * g[:, 0], c=mad0, cmap="viridis", s=60)
    fig.colorbar(sc, label="mean abs difference, experiment 0 [deg]")
    ax.plot(1e3 * RIG1_KINETIC, 1e3 * RIG1_STATIC, "rs", label="thesis")
    ax.plot(1e3 * k_true, 1e3 * s_true, "w*", ms=12, mec="k", label="true")
    ax.plot(
        [1e3 * tr["kinetic_fit"] for tr in trials],
        [1e3 * tr["static_fit"] for tr in trials],
        "r+",
        ms=10,
        label="fitted (each experiment)",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("kinetic friction [mN m]")
    ax.set_ylabel("static friction [mN m]")
    ax.legend(fontsize=8)
    save_figure(fig, out / "friction_landscape.png")
    return rep.write(out)


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
