"""Calibration of the wrist's drive against the thesis's no-load joint speeds.

Thesis 5.7: at 10 V (the DAQ maximum, thesis 5.6) the unloaded wrist turns at about
58.5 °/s about X and Z and 16.8 °/s about Y. A joint's no-load speed follows from its
motor pair: both motors of the pair at ±10 V, the joint turns at

    ω_j = ω_out,NL(10 V) · r_m / r_j

(ω_out,NL the gearmotor's no-load output speed), so with the motors, gearheads and
capstans fixed the joint pulley radii are the calibration: r_j = ω_out,NL r_m / ω_j.
:func:`no_load_speeds` checks the calibration on the full plant (tendon elasticity,
pretension, gearhead losses, joint friction, gravity) by simulating each axis at 10 V.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from wristdyn.model import load_rig
from wristdyn.plant import Plant
from wristdyn.rigs import SphericalWrist3Dof
from wristdyn.units import deg2rad, rad2deg

#: thesis 5.7: no-load joint speeds at 10 V [deg/s]
THESIS_NO_LOAD_DEG_S = {"X": 58.5, "Z": 58.5, "Y": 16.8}


@dataclass(frozen=True)
class NoLoadRow:
    """One axis: thesis and simulated no-load speed [deg/s] and the pulley radius [m]."""

    joint: str
    thesis_deg_s: float
    model_deg_s: float
    pulley_radius: float

    @property
    def error_percent(self) -> float:
        """100 (model − thesis)/thesis [%]."""
        return 100.0 * (self.model_deg_s - self.thesis_deg_s) / self.thesis_deg_s


def pulley_radius_for(
    params: SphericalWrist3Dof, joint_speed: float, voltage: float = 10.0
) -> float:
    """Joint pulley radius [m] that gives ``joint_speed`` [rad/s] at no load and
    ``voltage`` [V] with the rig's gearmotor and capstan (no tendon or joint losses)."""
    return float(params.gearmotor.no_load_speed(voltage)) * params.motor_pulley_radius / joint_speed


def calibrated_radii(params: SphericalWrist3Dof | None = None) -> dict[str, float]:
    """The pulley radii [m] the thesis's no-load speeds imply, per joint."""
    params = params or SphericalWrist3Dof()
    return {j: pulley_radius_for(params, deg2rad(w)) for j, w in THESIS_NO_LOAD_DEG_S.items()}


def no_load_speeds(
    params: SphericalWrist3Dof | None = None,
    voltage: float = 10.0,
    duration: float = 0.6,
    start: float = -0.3,
) -> list[NoLoadRow]:
    """Simulate each axis of the wrist driven alone at ±``voltage`` [V] (its pair), the
    other motors at 0 V, from rest at ``start`` [rad]; the no-load speed is the mean joint
    speed over the second half of ``duration`` [s]. Integrated with CVODES (rtol 1e-8) on
    the smooth form of the plant (friction tanh width 1e-3 rad/s, far below the speeds).

    Returns one :class:`NoLoadRow` per joint, in thesis order X, Z, Y.
    """
    params = params or SphericalWrist3Dof()
    rig = load_rig("spherical_wrist_3dof")
    # the smooth laws: a variable-step solver cannot step across exact Coulomb jumps
    plant = Plant(rig, params.drive_train(), smooth=True)
    f = plant.ode()
    p = plant.parameters().array
    x = ca.SX.sym("x", plant.nx)
    u = ca.SX.sym("u", plant.m)
    dae = {"x": x, "p": u, "ode": f(x, u, ca.DM(p))}
    grid = np.linspace(0.0, duration, 121)
    sim = ca.integrator("noload", "cvodes", dae, 0.0, grid[1:], {"reltol": 1e-8, "abstol": 1e-10})
    rows = []
    radii = params.pulley_radii()
    for joint in ("X", "Z", "Y"):
        j = plant.joint_names.index(joint)
        q0 = np.zeros(plant.n)
        q0[j] = start
        uu = np.zeros(plant.m)
        uu[plant.tendon_names.index(f"{joint}+")] = voltage
        uu[plant.tendon_names.index(f"{joint}-")] = -voltage
        xs = np.array(sim(x0=plant.initial_state(q0), p=uu)["xf"])
        v = xs[plant.n + j, :]
        half = grid[1:] >= duration / 2
        rows.append(
            NoLoadRow(
                joint, THESIS_NO_LOAD_DEG_S[joint], rad2deg(float(np.mean(v[half]))), radii[joint]
            )
        )
    return rows


def format_no_load_table(rows: list[NoLoadRow]) -> str:
    """Markdown table: axis | thesis | wristdyn | error | pulley radius."""
    lines = [
        "| axis | thesis 5.7 [deg/s] | wristdyn [deg/s] | error [%] | joint pulley r_j [mm] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.joint} | {r.thesis_deg_s:.1f} | {r.model_deg_s:.2f} | "
            f"{r.error_percent:+.2f} | {1000 * r.pulley_radius:.2f} |"
        )
    return "\n".join(lines)
