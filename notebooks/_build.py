"""Write the notebooks of this folder from the cell sources below, without outputs.

Run from anywhere: ``python notebooks/_build.py`` (rewrites the four ``.ipynb`` files next
to this script). The notebooks are committed as written here, with no outputs and no
execution counts; ``tests/test_notebooks.py`` executes them and fails if a committed
notebook holds outputs. Edit a notebook here (or in Jupyter, then clear its outputs).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

# Markdown tables in every notebook (no pandas in the dependencies)
TABLE_HELPER = '''
def table(header, rows, fmt="{:.4g}"):
    """A Markdown table: header (column names), rows (lists of numbers or strings)."""

    def cell(x):
        return fmt.format(x) if isinstance(x, float) else str(x)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(x) for x in r) + " |" for r in rows]
    return Markdown("\\n".join(lines))
'''


def md(text: str) -> nbformat.NotebookNode:
    return new_markdown_cell(textwrap.dedent(text).strip())


def code(text: str) -> nbformat.NotebookNode:
    return new_code_cell(textwrap.dedent(text).strip())


# ============================================================================ 01

NB01 = [
    md(
        """
        # 01 · A tour of the rigs' dynamics

        The two rigs of the thesis as wristdyn builds them: the 1-DOF tendon rig (thesis
        ch. 3-4) and the 3-DOF spherical wrist (ch. 5). This notebook shows

        1. the rigs (joints, limits, link masses);
        2. the joint-space mass matrix M(q) over a pose sweep, and its conditioning;
        3. the gravity torques g(q), checked against the slope of the potential energy;
        4. Pinocchio against CasADi on random states (the two rigid-body back ends);
        5. the drive train: the coupling matrix R and the no-load joint speeds at 10 V;
        6. a pose in the Meshcat viewer, saved as a static HTML page.

        Everything is SI (rad, N m, kg m²); degrees only on plot axes. Nothing is written
        into the repository: files go to a temporary folder.
        """
    ),
    code(
        """
        %matplotlib inline
        import tempfile
        from pathlib import Path

        import matplotlib.pyplot as plt
        import numpy as np
        import pinocchio as pin
        from IPython.display import Markdown, display

        from wristdyn.calibration import no_load_speeds
        from wristdyn.model import load_rig
        from wristdyn.plant import Plant
        from wristdyn.rigs import get_rig
        from wristdyn.units import rad2deg, rads2rpm
        from wristdyn.viewer import RigViewer

        RIGS = ("tendon_rig_1dof", "spherical_wrist_3dof")
        OUT = Path(tempfile.mkdtemp(prefix="wristdyn_nb01_"))
        """
    ),
    code(TABLE_HELPER),
    md(
        """
        ## 1. The rigs

        `load_rig(name)` validates the committed URDF and builds the Pinocchio model and the
        CasADi terms from it; `get_rig(name)` is the parameter dataclass (every field with
        its unit and source) that also builds the drive train.
        """
    ),
    code(
        """
        rigs = {name: load_rig(name) for name in RIGS}
        rows = []
        for name, rig in rigs.items():
            model = rig.model
            for k, joint in enumerate(rig.joint_names):
                jid = model.getJointId(joint)
                rows.append([
                    name if k == 0 else "",
                    rig.kind if k == 0 else "",
                    joint,
                    f"{rad2deg(rig.lower[k]):.0f} … {rad2deg(rig.upper[k]):.0f}",
                    float(model.inertias[jid].mass),
                ])
        table(["rig", "kind", "joint", "limits [deg]", "body mass [kg]"], rows)
        """
    ),
    md(
        """
        ## 2. Mass matrix over a pose sweep

        M(q) from Pinocchio's CRBA (`pin.crba` fills the upper triangle; it is
        symmetrised here). The 1-DOF shaft turns about a fixed axis, so its M is a
        constant. The wrist's M does not depend on the base angle q_Y (turning the whole
        chain about its base axis changes no relative pose), which the first cell checks;
        the sweeps then move Z and X.
        """
    ),
    code(
        """
        def mass_matrix(rig, q):
            data = rig.data()
            M = pin.crba(rig.model, data, np.asarray(q, dtype=float))
            return np.triu(M) + np.triu(M, 1).T


        rig1, wrist = rigs["tendon_rig_1dof"], rigs["spherical_wrist_3dof"]
        q_shaft = np.linspace(rig1.lower[0], rig1.upper[0], 7)
        m_shaft = [mass_matrix(rig1, [q])[0, 0] for q in q_shaft]
        print(f"1-DOF shaft: M = {m_shaft[0]:.5e} kg m², spread over 0-90° "
              f"{np.ptp(m_shaft):.1e} kg m²")

        rng = np.random.default_rng(0)
        worst = 0.0
        for _ in range(20):
            q = rng.uniform(wrist.lower, wrist.upper)
            q_other = q.copy()
            q_other[0] = rng.uniform(wrist.lower[0], wrist.upper[0])
            worst = max(worst, np.max(np.abs(mass_matrix(wrist, q) - mass_matrix(wrist, q_other))))
        print(f"wrist: max |M(q) - M(q with another q_Y)| over 20 random poses: {worst:.1e} kg m²")
        """
    ),
    code(
        """
        names = wrist.joint_names  # (Y, Z, X)
        sweep = np.linspace(-np.pi / 2, np.pi / 2, 61)
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
        for ax, moved in zip(axes, ("Z", "X"), strict=True):
            k = names.index(moved)
            Ms = []
            for a in sweep:
                q = np.zeros(3)
                q[k] = a
                Ms.append(mass_matrix(wrist, q))
            Ms = np.array(Ms)
            for i in range(3):
                for j in range(i, 3):
                    style = "-" if i == j else "--"
                    ax.plot(rad2deg(sweep), 1e3 * Ms[:, i, j], style,
                            label=f"M[{names[i]},{names[j]}]")
            ax.set_xlabel(f"q_{moved} [deg] (other joints at 0)")
            ax.set_title(f"wrist: M(q) along a sweep of {moved}")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("M entry [g m²]")
        axes[1].legend(fontsize=8, ncol=2)
        fig.tight_layout()
        plt.show()
        """
    ),
    code(
        """
        qz = np.linspace(wrist.lower[1], wrist.upper[1], 41)
        qx = np.linspace(wrist.lower[2], wrist.upper[2], 41)
        cond = np.array([[np.linalg.cond(mass_matrix(wrist, [0.0, z, x])) for x in qx] for z in qz])
        fig, ax = plt.subplots(figsize=(5.2, 4))
        im = ax.pcolormesh(rad2deg(qx), rad2deg(qz), cond, shading="auto")
        fig.colorbar(im, ax=ax, label="cond M(q) [1]")
        ax.set_xlabel("q_X [deg]")
        ax.set_ylabel("q_Z [deg]")
        ax.set_title("wrist: condition number of M over the Z-X box")
        fig.tight_layout()
        plt.show()
        print(f"cond M over the grid: {cond.min():.3f} … {cond.max():.3f}")
        """
    ),
    md(
        """
        ## 3. Gravity torques

        g(q) is the generalized gravity of Pinocchio (`computeGeneralizedGravity`), i.e.
        the torque the joints must supply to hold the pose. It is the gradient of the
        potential energy V(q) of the moving links, so a central difference of the CasADi
        `potential_energy` is an independent check of it.
        """
    ),
    code(
        """
        def gravity(rig, q):
            q = np.asarray(q, dtype=float)
            return np.array(pin.computeGeneralizedGravity(rig.model, rig.data(), q))


        def gravity_from_energy(rig, q, h=1e-6):
            V = rig.casadi.potential_energy
            g = np.zeros(rig.nq)
            for k in range(rig.nq):
                dq = np.zeros(rig.nq)
                dq[k] = h
                g[k] = (float(V(q + dq)) - float(V(q - dq))) / (2 * h)
            return g


        worst = {}
        for name, rig in rigs.items():
            rng = np.random.default_rng(1)
            errs = []
            for _ in range(50):
                q = rng.uniform(rig.lower, rig.upper)
                errs.append(np.max(np.abs(gravity(rig, q) - gravity_from_energy(rig, q))))
            worst[name] = max(errs)
        table(["rig", "max abs(g − dV/dq) over 50 random poses [N m]"],
              [[n, f"{e:.1e}"] for n, e in worst.items()])
        """
    ),
    code(
        """
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
        qs = np.linspace(rig1.lower[0], rig1.upper[0], 91)
        axes[0].plot(rad2deg(qs), [1e3 * gravity(rig1, [q])[0] for q in qs])
        axes[0].set_xlabel("q_shaft [deg]")
        axes[0].set_ylabel("g [mN m]")
        axes[0].set_title("1-DOF rig: gravity torque")
        axes[0].grid(alpha=0.3)
        G = np.array([[gravity(wrist, [0.0, z, x]) for x in qx] for z in qz])
        for ax, joint in zip(axes[1:], ("Z", "X"), strict=True):
            k = names.index(joint)
            lim = 1e3 * np.max(np.abs(G[:, :, k]))
            im = ax.pcolormesh(rad2deg(qx), rad2deg(qz), 1e3 * G[:, :, k], shading="auto",
                               cmap="RdBu_r", vmin=-lim, vmax=lim)
            fig.colorbar(im, ax=ax, label=f"g_{joint} [mN m]")
            ax.set_xlabel("q_X [deg]")
            ax.set_ylabel("q_Z [deg]")
            ax.set_title(f"wrist: gravity torque on {joint}")
        fig.tight_layout()
        plt.show()
        print(f"wrist: max |g_Y| over the grid {np.max(np.abs(G[:, :, 0])):.1e} N m "
              "(Y is vertical: gravity exerts no torque about it)")
        """
    ),
    md(
        """
        ## 4. Pinocchio against CasADi

        The same URDF feeds Pinocchio (exact rigid-body algorithms) and the CasADi terms
        (adam-robotics; symbolic, code-generatable, used in the plant ODE). On random states
        within the joint limits the two agree to round-off: relative differences of the
        mass matrix, the bias b = C(q, v) v + g(q), the gravity and the forward dynamics.
        """
    ),
    code(
        """
        def rel(a, b):
            a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
            return float(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1e-300))


        rows = []
        for name, rig in rigs.items():
            data, cas = rig.data(), rig.casadi
            rng = np.random.default_rng(2)
            e = {"M": 0.0, "b": 0.0, "g": 0.0, "forward dynamics": 0.0}
            for _ in range(100):
                q = rng.uniform(rig.lower, rig.upper)
                v = rng.uniform(-3.0, 3.0, rig.nq)
                tau = rng.uniform(-0.05, 0.05, rig.nq)
                e["M"] = max(e["M"], rel(mass_matrix(rig, q), cas.mass_matrix(q)))
                e["b"] = max(e["b"], rel(pin.rnea(rig.model, data, q, v, 0 * v), cas.bias(q, v)))
                e["g"] = max(e["g"], rel(gravity(rig, q), cas.gravity(q)))
                e["forward dynamics"] = max(
                    e["forward dynamics"],
                    rel(pin.aba(rig.model, data, q, v, tau), cas.forward_dynamics(q, v, tau)),
                )
            rows.append([name, *(f"{x:.1e}" for x in e.values())])
        table(["rig (100 random states)", *(f"max rel. diff {k}" for k in e)], rows)
        """
    ),
    md(
        """
        ## 5. The drive train

        Each tendon t is pulled by its own gearmotor; the coupling matrix R [m/rad] gives
        the tendon stretch e = R q − r_m θ_m − e0. A joint's own antagonistic pair has
        entries ±r_j (its pulley radius); the wrist's distal tendons also cross the
        proximal axes over idlers (the small entries left of the diagonal block), which is
        the routing's kinematic coupling.
        """
    ),
    code(
        """
        drives = {name: get_rig(name).drive_train() for name in RIGS}
        for name, drive in drives.items():
            cm = drive.coupling
            rows = [[t, cm.drives[k], *(1e3 * cm.R[k]), 1e3 * drive.r_m[k]]
                    for k, t in enumerate(cm.tendon_names)]
            display(Markdown(f"**{name}**: coupling matrix R [mm/rad], motors "
                             f"{drive.motors[0].name}"))
            display(table(["tendon", "drives", *(f"R[·,{j}]" for j in cm.joint_names),
                           "r_m [mm]"], rows, fmt="{:.2f}"))
        """
    ),
    md(
        """
        No-load joint speed at 10 V (the DAQ maximum, thesis 5.6): with both motors of a
        joint's pair at ±10 V the joint turns at ω_j = ω_out,NL(10 V) · r_m / r_j, the
        gearmotor's no-load output speed through the capstan-to-pulley ratio (closed form,
        no tendon or joint losses). For the wrist, `wristdyn.calibration.no_load_speeds`
        also simulates the full plant (tendon elasticity, pretension, gearhead losses,
        joint friction, gravity); the thesis (5.7) measured 58.5 °/s about X and Z and
        16.8 °/s about Y. Note that 58.5 °/s is 9.75 rpm: the thesis's "inertial coupling
        is not a factor below 10 rpm" (5.5) is about the wrist's top speed
        (notebook 03).
        """
    ),
    code(
        """
        simulated = {r.joint: r for r in no_load_speeds()}
        rows = []
        for name, drive in drives.items():
            cm = drive.coupling
            for j, joint in enumerate(cm.joint_names):
                t = cm.pairs()[joint][0]
                k = cm.tendon_index(t)
                gm = drive.motors[k]
                w = float(gm.no_load_speed(gm.voltage_limit)) * drive.r_m[k] / abs(cm.R[k, j])
                sim = simulated.get(joint) if name == "spherical_wrist_3dof" else None
                rows.append([
                    name, joint, f"{gm.ratio:.1f}", float(rad2deg(w)), float(rads2rpm(w)),
                    "—" if sim is None else f"{sim.model_deg_s:.2f}",
                    "—" if sim is None else f"{sim.thesis_deg_s:.1f}",
                ])
        table(["rig", "joint", "gear ratio", "closed form [deg/s]", "closed form [rpm]",
               "full plant, simulated [deg/s]", "thesis 5.7 [deg/s]"], rows, fmt="{:.2f}")
        """
    ),
    md(
        """
        The plant itself (`wristdyn.plant.Plant`) is the ODE ẋ = f(x, u, p) of the links,
        tendons and motors; its state and parameter layouts carry names and units:
        """
    ),
    code(
        """
        for name in RIGS:
            plant = Plant(rigs[name], drives[name])
            p = plant.parameters()
            print(f"{name}: {plant.nx} states ({', '.join(plant.state_names[:4])}, …), "
                  f"{plant.m} inputs [V], {len(p)} parameters, e.g. "
                  f"{p.names[0]} = {p.array[0]:.3g} {p.units[0]}")
        """
    ),
    md(
        """
        ## 6. A pose in the viewer

        `RigViewer` draws the URDF visuals, the joint axes, AXIS_xyz and the tendons
        coloured by tension. With `WRISTDYN_NO_VIEWER=1` (as in CI) it runs offline: no
        Meshcat server, but the scene is built and `save_html` writes a self-contained page
        (open it in a browser). Without that variable it starts a live Meshcat server and
        `viewer.url` is the page to open.
        """
    ),
    code(
        """
        viewer = RigViewer("spherical_wrist_3dof")
        state = viewer.show_pose({"Y": 0.4, "Z": -0.3, "X": 0.6})
        page = viewer.save_html(OUT / "wrist_pose.html")
        print(f"viewer live: {viewer.live} (url {viewer.url})")
        print(f"tendons drawn: {', '.join(viewer.tendon_names)}")
        print(f"static page: {page} ({page.stat().st_size / 1e6:.2f} MB)")
        viewer.close()
        """
    ),
]

# ============================================================================ 02

NB02 = [
    md(
        """
        # 02 · Friction identification on a synthetic closed-loop trace

        A 1-DOF drive with known inertia and friction (Coulomb + viscous + offset) follows
        random point-to-point moves under a cascade controller (position P, velocity PI,
        ±3 N m). The recorded trace has what a real one has: white position noise and a
        16-bit encoder quantisation in the feedback (the controller sees them) and noise
        on the recorded torque. Two identifications, each with its standard deviations σ:

        * **IDIM-LS** — the inverse dynamic model y = J a + r(v; θ) is linear in the
          parameters; filtered position, central differences, parallel filtering and
          decimation, then least squares;
        * **closed-loop output error** — the model and the known controller are simulated
          together from the recorded reference, and θ minimises the weighted error of the
          simulated position and command against the measured ones (Levenberg–Marquardt,
          exact sensitivities).

        Both are validated on a second trace (another seed: other moves, other noise);
        the last table compares the recovered parameters with the truth. (The open-loop
        output-error fit, `fit_output_error`, multiple shooting with IPOPT, is not run
        here: it takes longer than this notebook's budget.)
        """
    ),
    code(
        """
        %matplotlib inline
        import matplotlib.pyplot as plt
        from IPython.display import Markdown, display

        from wristdyn.identification import fit_closed_loop, fit_idim
        from wristdyn.identification.synthetic import drive_example
        """
    ),
    code(TABLE_HELPER),
    md(
        """
        ## 1. The experiment

        `drive_example(noisy=True)`: position noise σ = 1e-5 rad and a 2π/2¹⁶ rad encoder
        step in the feedback, a 4-tap moving average before the velocity loop; here also
        10 mN m of white noise on the recorded torque. 10 s at 1 kHz, seeds 1 (fit) and
        2 (validation).
        """
    ),
    code(
        """
        SETTINGS = dict(friction="coulomb-viscous", duration=10.0, noisy=True, force_noise=0.01)
        fit_ex = drive_example(**SETTINGS, seed=1)
        val_ex = drive_example(**SETTINGS, seed=2)
        model, controller, trace, true = fit_ex.model, fit_ex.controller, fit_ex.trace, fit_ex.true
        units = dict(zip(model.parameters().names, model.parameters().units, strict=True))
        meta = trace.meta
        display(table(["parameter", "true value", "unit"],
                      [[n, v, units[n]] for n, v in true.items()]))
        print(f"{len(trace)} samples at {1e3 * trace.dt:g} ms; position noise "
              f"{meta['position_noise']:g} rad, encoder step {meta['resolution']:.3g} rad, "
              f"torque noise {meta['force_noise']:g} N m")
        print(f"channels: {', '.join(trace.channel_names)}")
        """
    ),
    code(
        """
        t = trace.time
        fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
        axes[0].plot(t, trace["reference"], label="reference")
        axes[0].plot(t, trace["position"], label="measured position", lw=0.8)
        axes[0].set_ylabel("q [rad]")
        axes[0].legend(loc="upper right")
        axes[1].plot(t, trace["true_velocity"], lw=0.8)
        axes[1].set_ylabel("true v [rad/s]")
        axes[2].plot(t, trace["input"], lw=0.5)
        axes[2].set_ylabel("recorded torque [N m]")
        axes[2].set_xlabel("t [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.tight_layout()
        plt.show()

        fig, ax = plt.subplots(figsize=(11, 2.6))
        sel = slice(2000, 2200)
        ax.step(t[sel], 1e6 * (trace["position"] - trace["true_position"])[sel], where="post")
        ax.set_ylabel("measured − true [µrad]")
        ax.set_xlabel("t [s]")
        ax.set_title("what the sensor adds: noise and quantisation (0.2 s)")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        plt.show()
        """
    ),
    md(
        """
        ## 2. IDIM-LS

        Defaults: position cut-off 10 × the motion bandwidth, decimation matched to it,
        the input taken as the mean of the two zero-order-hold samples around t_k.
        """
    ),
    code(
        """
        idim = fit_idim(trace, model, validate=val_ex.trace)
        print(idim.table(true))
        pf, par = idim.options["position_filter"], idim.options["parallel_filter"]
        print(f"position filter {pf['cutoff_hz']:.1f} Hz (order {pf['order']}), parallel filter "
              f"{par['cutoff_hz']:.1f} Hz and decimation by {par['decimation']}")
        """
    ),
    md(
        """
        ## 3. Closed-loop output error

        Started 40 % below the truth on every parameter; the channel weights are
        re-estimated from the residuals after the first convergence, so σ uses each
        channel's own noise level.
        """
    ),
    code(
        """
        start = {name: 0.6 * value for name, value in true.items()}
        cloe = fit_closed_loop(trace, model, controller, initial=start, validate=val_ex.trace)
        print(cloe.table(true))
        """
    ),
    md(
        """
        ## 4. Validation on the second trace

        The identified models replayed on the validation trace: the closed-loop model
        under the same controller from the validation reference (position and command),
        and the IDIM inverse model on the validation motion (torque). Relative errors are
        100·‖measured − model‖/‖measured‖.
        """
    ),
    code(
        """
        rows = []
        for res in (idim, cloe):
            for ch in res.relative_errors:
                rows.append([res.method, ch, res.relative_errors[ch],
                             res.validation_errors.get(ch, float("nan"))])
        table(["method", "channel", "fit trace [%]", "validation trace [%]"], rows)
        """
    ),
    code(
        """
        v = cloe.validation
        tv = v.time
        fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex="col")
        channels = ((0, "position", "position [rad]", 1e3, "mrad"),
                    (1, "force", "command torque [N m]", 1.0, "N m"))
        for col, ch, ylabel, scale, unit in channels:
            meas, sim = v.measured[ch][:, 0], v.model[ch][:, 0]
            axes[0, col].plot(tv, meas, lw=0.8, label="measured")
            axes[0, col].plot(tv, sim, "--", lw=0.8, label="simulated (closed-loop fit)")
            axes[0, col].set_ylabel(ylabel)
            axes[0, col].legend(loc="upper right", fontsize=8)
            axes[1, col].plot(tv, scale * (meas - sim), lw=0.5)
            axes[1, col].set_ylabel(f"residual [{unit}]")
            axes[1, col].set_xlabel("t [s]")
            for ax in axes[:, col]:
                ax.grid(alpha=0.3)
        axes[0, 0].set_title("validation trace: position")
        axes[0, 1].set_title("validation trace: command torque")
        fig.tight_layout()
        plt.show()
        """
    ),
    code(
        """
        w = idim.validation
        meas, mod = w.measured["force"][:, 0], w.model["force"][:, 0]
        fig, axes = plt.subplots(1, 2, figsize=(12, 3.4))
        axes[0].plot(w.time, meas, lw=0.8, label="measured (filtered, decimated)")
        axes[0].plot(w.time, mod, "--", lw=0.8, label="IDIM model J a + r(v)")
        axes[0].set_xlabel("t [s]")
        axes[0].set_ylabel("torque [N m]")
        axes[0].legend(fontsize=8)
        axes[0].set_title("validation trace: IDIM inverse model")
        axes[1].hist(1e3 * (meas - mod), bins=60)
        axes[1].set_xlabel("residual [mN m]")
        axes[1].set_title("IDIM residuals on the validation trace")
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.tight_layout()
        plt.show()
        """
    ),
    md(
        """
        ## 5. Recovered against true

        z = (value − true)/σ: for an unbiased estimate with a correct σ it is a standard
        normal draw, so |z| beyond ~3 flags a bias (or an optimistic σ).
        """
    ),
    code(
        """
        rows = []
        for name, value in true.items():
            row = [name, value]
            for res in (idim, cloe):
                est, s = res[name], res.sigma_of(name)
                row += [f"{est:.5g} ± {s:.2g}", f"{100 * (est - value) / value:+.3f}",
                        f"{(est - value) / s:+.2f}"]
            rows.append([*row, units[name]])
        table(["parameter", "true",
               "IDIM-LS", "error [%]", "z",
               "closed-loop OE", "error [%]", "z", "unit"], rows, fmt="{:.5g}")
        """
    ),
    code(
        """
        print(f"IDIM-LS: {idim.wall_time:.2f} s, condition number {idim.condition_number:.3g}")
        print(f"closed-loop OE: {cloe.wall_time:.2f} s, {cloe.iterations} iterations, "
              f"condition number {cloe.condition_number:.3g}, status {cloe.status}")
        corr = cloe.correlation()
        names = list(cloe.parameters.names)
        display(Markdown("Correlation of the closed-loop estimates:"))
        table(["", *names], [[n, *corr[i]] for i, n in enumerate(names)], fmt="{:+.3f}")
        """
    ),
]

# ============================================================================ 03

NB03 = [
    md(
        """
        # 03 · Cross-coupling maps of the wrist

        Thesis 5.5 defines cross-coupling as the rotation of one joint caused by the
        rotation of another (deg/deg), names two causes — tendon slack (backlash, "a major
        concern") and inertia — and sets inertia aside: it "is not a factor" below 10 rpm.
        This notebook measures both with `wristdyn.coupling` and answers the claim:

        1. inertial coupling from M(q) over the workspace (mass-metric cosine, the
           acceleration a free joint picks up), and the velocity-product torques at 10 rpm
           next to the friction and motor torques that hold the joints;
        2. transmission coupling from the routing (locked motors, servoed axes) and how
           tendon slack opens it into hysteresis loops;
        3. closed-loop runs with and without the links' inertial coupling, taut and slack,
           and the verdict.

        Convention: C[j, i] = deg of the responding joint j per deg of the moved joint i;
        the pair "i → j".
        """
    ),
    code(
        """
        %matplotlib inline
        import dataclasses

        import matplotlib.pyplot as plt
        import numpy as np
        from IPython.display import Markdown, display

        from wristdyn.coupling import free_play, hysteresis_loop, lost_length_laws
        from wristdyn.coupling.report import (
            AnalysisSettings,
            analyse_closed_loop,
            analyse_inertial,
            analyse_transmission,
            inertial_verdict,
            markdown_pair_table,
            pair_table,
            perturbation_spreads,
            summary_columns,
        )
        from wristdyn.model import load_rig
        from wristdyn.rigs import get_rig
        from wristdyn.units import rad2deg

        rig = load_rig("spherical_wrist_3dof")
        drive = get_rig("spherical_wrist_3dof").drive_train()
        names = rig.joint_names  # (Y, Z, X): Y the base turntable, X the hand
        # CI-sized settings (coarse sweeps, 3 s closed-loop runs) with a finer inertial grid
        SHORT = AnalysisSettings.short()
        settings = dataclasses.replace(SHORT, grid=25)
        """
    ),
    md(
        """
        ## 1. Inertial coupling over the workspace

        On a grid over (q_Z, q_X) with q_Y = 0 (the dynamics do not depend on q_Y):
        the normalised coupling N_ji = M_ji/√(M_jj M_ii) and the free-joint acceleration
        coupling A_ji = (M⁻¹)_ji/(M⁻¹)_ii — how far joint j, left free, follows an
        acceleration of joint i — for the links alone and with the motors' inertia
        reflected through rigid tendons.
        """
    ),
    code(
        """
        inertial = analyse_inertial(rig, drive, settings)
        maps = inertial.maps
        grid = maps.grid
        qz, qx = rad2deg(grid.axes[1]), rad2deg(grid.axes[2])
        pairs = [(i, j) for i in range(3) for j in range(3) if i != j]
        fig, axes = plt.subplots(2, 6, figsize=(18, 6), sharex=True, sharey=True,
                                 layout="constrained")
        for row, (what, label) in enumerate(((maps.free_acceleration, "A (links, j free)"),
                                             (maps.normalized, "N = M_ji/√(M_jj M_ii)"))):
            for col, (i, j) in enumerate(pairs):
                ax = axes[row, col]
                values = grid.reshape(what[:, j, i])[0]
                im = ax.pcolormesh(qx, qz, values, shading="auto", cmap="RdBu_r",
                                   vmin=-1, vmax=1)
                ax.set_title(f"{label}\\n{names[i]} → {names[j]}", fontsize=9)
                if row == 1:
                    ax.set_xlabel("q_X [deg]")
                if col == 0:
                    ax.set_ylabel("q_Z [deg]")
        fig.colorbar(im, ax=axes, shrink=0.8, label="A [deg/deg], N [1]")
        plt.show()
        """
    ),
    code(
        """
        cols = summary_columns(inertial, None, None)["inertial"]
        display(Markdown(markdown_pair_table(pair_table(names, cols))))
        """
    ),
    md(
        """
        What holds the joints: per joint, the worst velocity-product (centrifugal and
        Coriolis) torque over the workspace with every joint at up to 10 rpm, the worst
        inertial reaction at the drive-limited accelerations, and the friction and stall
        torque of the joint's motor pair referred to the joint.
        """
    ),
    code(
        """
        rows = []
        for b in inertial.budget:
            rows.append([
                b.joint, 1e3 * b.velocity["thesis_10rpm"], 1e3 * b.velocity["no_load"],
                1e3 * b.reaction, 1e3 * b.joint_friction, 1e3 * b.motor_friction,
                b.motor_torque, rad2deg(b.deflection(b.velocity["thesis_10rpm"])),
            ])
        table_md = [
            "| joint | C(q,v)v at 10 rpm [mN m] | at no-load speed [mN m] | reaction [mN m] "
            "| bearing friction [mN m] | motor-pair friction [mN m] | stall torque [N m] "
            "| deflection at 10 rpm [deg] |",
            "|---|---|---|---|---|---|---|---|",
        ]
        table_md += ["| " + " | ".join(f"{x:.3g}" if isinstance(x, float) else x for x in r)
                     + " |" for r in rows]
        display(Markdown("\\n".join(table_md)))
        """
    ),
    md(
        """
        ## 2. Transmission coupling and slack

        With taut tendons and the motors locked, a distal tendon crossing a proximal axis
        over an idler of radius a must keep its length, so moving Y by its pair turns Z by
        −a_Y/r_Z (closed form, from the routing alone). A proportional servo of gain κ on
        the other joints divides it by 1 + κ; integral action (κ = ∞) removes it.
        """
    ),
    code(
        """
        transmission = analyse_transmission(rig, drive, SHORT)
        R = drive.coupling.R
        cm = drive.coupling
        zp = cm.tendon_index("Z+")
        closed_form = -R[zp, 0] / R[zp, 1]
        print(f"Y → Z, motors locked: {transmission.locked[1, 0]:+.4f} deg/deg; "
              f"closed form −a_Y/r_Z = {closed_form:+.4f}")
        display(Markdown(markdown_pair_table(
            pair_table(names, summary_columns(None, transmission, None)["transmission"]))))
        """
    ),
    md(
        """
        A tendon pretensioned to T0 that then loses a length b (creep, a slipped anchor)
        is taut at home only while b < T0/k. Beyond that, its pair leaves the joint free
        over w = 2 (b − T0/k)/r_j: sweeping Y back and forth with the motors locked, Z
        follows with the routing's slope but lags by that band — a hysteresis loop w wide.
        """
    ),
    code(
        """
        laws0 = drive.tendons
        T0 = -laws0[0].k * (laws0[0].e0 + laws0[0].s)
        k_t = laws0[0].k
        print(f"tendons: k = {k_t:.3g} N/m, pretension T0 = {T0:g} N, taut up to b = "
              f"{1e3 * T0 / k_t:.3f} mm of lost length")
        fig, axes = plt.subplots(1, 2, figsize=(12, 4))
        for b in (0.0, 0.25e-3, 0.5e-3, 1.0e-3):
            laws = lost_length_laws(laws0, b)
            loop = hysteresis_loop(cm, laws, drive.r_m, "Y", SHORT.sweep_amplitude,
                                   n=SHORT.sweep_points)
            axes[0].plot(rad2deg(loop.path), rad2deg(loop.q[:, 1]), label=f"b = {1e3 * b:g} mm")
        axes[0].set_xlabel("q_Y (swept, motors locked) [deg]")
        axes[0].set_ylabel("q_Z [deg]")
        axes[0].set_title("Y → Z with slack: quasi-static sweeps")
        axes[0].legend(fontsize=8)
        curve = transmission.sensitivity["slack"]
        for label, values in curve.series.items():
            style = "o-" if "loop width" in label else "k--"
            axes[1].plot(1e3 * curve.values, rad2deg(values), style, label=label, ms=4)
        b_fine = np.linspace(0.0, 1.0e-3, 41)
        w_fine = [free_play(cm, lost_length_laws(laws0, b), drive.r_m, "Z") for b in b_fine]
        axes[1].plot(1e3 * b_fine, rad2deg(np.array(w_fine)), color="0.6", lw=3, alpha=0.4,
                     label="Z free play, nominal T0 (closed form)")
        axes[1].set_xlabel("lost length b [mm]")
        axes[1].set_ylabel("width [deg]")
        axes[1].set_title("loop width and free play against slack")
        axes[1].legend(fontsize=7)
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.tight_layout()
        plt.show()
        """
    ),
    md(
        """
        ## 3. Closed loop and the verdict

        Each axis in turn gets a step and a sine, the other axes held at zero, under each
        controller (`cascade`: the joint cascade with the routing's motor-speed
        references; `cascade_independent`: one loop per pair, blind to the routing;
        `observer`: the per-joint observer), taut and with 0.5 mm slack. The first table
        is the net coupling (less the motion the same loop makes with every reference at
        zero, e.g. a slack limit cycle). The cascade also runs with the links' inertial
        coupling removed ("decoupled": q̈_j = (τ_j − g_j(q))/M_jj(q), no off-diagonal
        inertia, no velocity products); full − decoupled is the inertial share of the
        closed-loop coupling. With slack the loop can be chaotic, so the largest share is
        rerun with the command perturbed by 1e-9 … 1e-4: a share within that spread is not
        the links' doing. (CI-sized runs: 0.5 s settling, then 3 s; 45° steps, 5° sines at
        2.09 rad/s; `AnalysisSettings()` gives the full ones.)
        """
    ),
    code(
        """
        closed = analyse_closed_loop(rig, drive, settings)
        cl = summary_columns(inertial, None, closed)
        display(Markdown(markdown_pair_table(pair_table(names, cl["closed_loop"]))))
        share = {k: v for k, v in cl["inertial"].items() if k.startswith("closed-loop share")}
        display(Markdown("Inertial share of the closed-loop coupling |C_full − C_decoupled|:"))
        display(Markdown(markdown_pair_table(pair_table(names, share))))
        """
    ),
    code(
        """
        spreads = perturbation_spreads(rig, drive, closed, settings)
        for check in spreads.values():
            print(f"{check.controller}, {check.signal}, {check.pair}: inertial share "
                  f"{check.share:.3g} deg/deg, spread under perturbation {check.spread:.3g} "
                  f"deg/deg -> {'robust' if check.robust else 'within the chaotic spread'}")
        verdict = inertial_verdict(inertial, closed, settings.slack, spreads)
        Markdown(verdict.text())
        """
    ),
]

# ============================================================================ 04

STUDIES = ("calibration", "ch2_observer", "ch3_rig1", "ch4_friction", "ch5_wrist", "coupling")
TITLES = {
    "calibration": "the wrist's 10 V no-load speeds (thesis 5.7)",
    "ch2_observer": "the MS150 observer bench (thesis ch. 2)",
    "ch3_rig1": "rig 1: PID vs observer, slack, Routh/ZN (thesis ch. 3)",
    "ch4_friction": "friction identification of rig 1 (thesis ch. 4)",
    "ch5_wrist": "the 3-DOF wrist: open loop, PID vs observer, sinusoids (thesis ch. 5)",
    "coupling": "cross-coupling of the wrist (thesis 5.5)",
}

NB04 = [
    md(
        """
        # 04 · Thesis reproduction: the studies in short mode

        Each study in `studies/` re-creates a part of the thesis and writes
        `metrics.json` and `summary.md` — a table `metric | thesis | wristdyn | note` —
        with its figures. Here every study runs in short (CI) mode into a temporary
        folder (`wristdyn.study.run_study`, atomic result folders) and its table is shown.
        A study that is not in `studies/` yet is reported as such. The full runs:
        `wristdyn study <name> --out results`.
        """
    ),
    code(
        """
        import tempfile
        import time
        from pathlib import Path

        from IPython.display import Image, Markdown, display

        from wristdyn.study import available_studies, run_study

        OUT = Path(tempfile.mkdtemp(prefix="wristdyn_nb04_"))
        AVAILABLE = available_studies()
        RUNTIMES = {}
        print(f"studies in studies/: {', '.join(AVAILABLE)}")
        print(f"results go to {OUT}")


        def show(name, figures=1):
            \"\"\"Run one study (short mode) and display its summary and first figures.\"\"\"
            if name not in AVAILABLE:
                display(Markdown(f"*Study `{name}` is not in `studies/` yet.*"))
                return
            t0 = time.perf_counter()
            run_study(name, OUT, short=True, log=lambda line: None)
            RUNTIMES[name] = time.perf_counter() - t0
            folder = OUT / name
            display(Markdown((folder / "summary.md").read_text()))
            for png in sorted(folder.glob("*.png"))[:figures]:
                display(Image(filename=str(png), width=640))
            print(f"{name}: {RUNTIMES[name]:.1f} s; files: "
                  f"{', '.join(sorted(p.name for p in folder.iterdir()))}")
        """
    ),
]
for _name in STUDIES:
    NB04 += [
        md(f"## `{_name}` — {TITLES[_name]}"),
        code(f'show("{_name}")'),
    ]
NB04 += [
    md(
        """
        ## Run times

        Other studies in `studies/` (not thesis reproductions, e.g. design sweeps) are not
        run here.
        """
    ),
    code(
        """
        others = [s for s in AVAILABLE if s not in RUNTIMES]
        for name, seconds in RUNTIMES.items():
            print(f"{name:14s} {seconds:6.1f} s")
        print(f"{'total':14s} {sum(RUNTIMES.values()):6.1f} s")
        print(f"not run here: {', '.join(others) or 'none'}")
        """
    ),
]

NOTEBOOKS = {
    "01_rig_dynamics_tour.ipynb": NB01,
    "02_friction_identification.ipynb": NB02,
    "03_coupling_maps.ipynb": NB03,
    "04_thesis_reproduction.ipynb": NB04,
}


def build(folder: Path = HERE) -> list[Path]:
    """Write every notebook into ``folder``; returns the paths."""
    out = []
    for name, cells in NOTEBOOKS.items():
        nb = new_notebook(cells=cells)
        nb.metadata["kernelspec"] = {
            "name": "python3",
            "display_name": "Python 3 (ipykernel)",
            "language": "python",
        }
        nb.metadata["language_info"] = {"name": "python"}
        stem = name.split("_")[0]
        for k, c in enumerate(nb.cells):
            c.id = f"nb{stem}-{k:02d}"  # stable ids: rebuilding changes nothing
        path = folder / name
        nbformat.write(nb, str(path))
        out.append(path)
    return out


if __name__ == "__main__":
    for p in build():
        print(f"wrote {p}")
