"""The three coupling analyses of a rig in one place, their per-pair table and the verdict.

:func:`analyse_inertial`, :func:`analyse_transmission` and :func:`analyse_closed_loop`
run the measures of :mod:`~wristdyn.coupling.inertial`,
:mod:`~wristdyn.coupling.transmission` and :mod:`~wristdyn.coupling.servo` with the
settings of :class:`AnalysisSettings`; :func:`pair_table` lines them up per ordered pair
"i → j" (deg of joint j per deg of joint i) and :func:`inertial_verdict` answers the
thesis's claim (5.5) that inertial coupling "is not a factor" below 10 rpm, with numbers.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from wristdyn.coupling.inertial import (
    InertialMaps,
    JointTorqueBudget,
    drive_limited_acceleration,
    free_acceleration_coupling,
    inertial_maps,
    mass_matrix,
    normalized_coupling,
    speed_for_torque,
    speed_sets,
    torque_budget,
)
from wristdyn.coupling.servo import (
    CONTROLLERS,
    INERTIA,
    ClosedLoopRun,
    Experiment,
    Signal,
    coupling_matrix_from_runs,
    simulate_experiments,
)
from wristdyn.coupling.transmission import (
    HysteresisLoop,
    free_play,
    gravity_load,
    hysteresis_loop,
    load_coupling,
    locked_motor_coupling,
    lost_length_laws,
    servoed_coupling,
    with_payload,
)
from wristdyn.coupling.workspace import workspace_grid
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError
from wristdyn.model import RigModel
from wristdyn.simulation import SimOptions
from wristdyn.tendon.analysis import joint_stiffness
from wristdyn.tendon.tendon import TendonParams
from wristdyn.units import deg2rad, rad2deg, rads2rpm, rpm2rads

FloatArray = NDArray[np.float64]

#: thesis 5.5: inertial coupling ignored below this speed [rpm]
THESIS_SPEED_RPM = 10.0
#: thesis 5.7: 10 V no-load joint speeds [deg/s]
THESIS_NO_LOAD_DEG_S = {"X": 58.5, "Z": 58.5, "Y": 16.8}
#: an inertial contribution below this is called negligible [deg/deg]
NEGLIGIBLE = 0.005


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the three analyses (SI).

    grid: points per distal joint of the workspace grid (the base joint is held at 0:
        the wrist's dynamics do not depend on it) [1]
    slack: lost tendon length b of the "with slack" cases [m]
    sweep_amplitude: amplitude of the quasi-static back-and-forth sweeps [rad]
    sweep_points: points per quarter sweep [1]
    step_amplitude: closed-loop step [rad] (thesis 5.6/5.7 benchmark: 45°)
    sine_amplitude, sine_omega: closed-loop sinusoid A [rad], ω [rad/s]
        (thesis 5.7 ran 0.261 rad/s)
    duration: closed-loop run length after the settling time [s] (steps and sines share
        one compiled run)
    settle: closed-loop settling time with every reference at zero, before the command [s]
    controllers: closed-loop controllers (:data:`~wristdyn.coupling.servo.CONTROLLERS`)
    inertia: link-dynamics variants to simulate (:data:`~wristdyn.coupling.servo.INERTIA`)
    decoupled_controllers: the controllers also run with decoupled links (for the
        closed-loop inertial share; None: all)
    n_sub: plant substeps per 1 ms tick [1]
    payloads: payload masses for the sensitivity curves [kg]
    payload_position: payload centre in the hand (X joint) frame [m]
    slack_values: lost lengths for the slack sensitivity [m]
    pretensions: pretensions for the sensitivity curves [N]
    stiffness_factors: tendon stiffness multipliers for the sensitivity [1]
    kappas: proportional servo gains for the servoed static coupling [1]
    """

    grid: int = 25
    slack: float = 0.5e-3
    sweep_amplitude: float = deg2rad(20.0)
    sweep_points: int = 40
    step_amplitude: float = deg2rad(45.0)
    sine_amplitude: float = deg2rad(30.0)
    sine_omega: float = 0.261
    duration: float = 24.1
    settle: float = 1.0
    controllers: tuple[str, ...] = CONTROLLERS
    inertia: tuple[str, ...] = INERTIA
    decoupled_controllers: tuple[str, ...] | None = None
    n_sub: int = 5
    payloads: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.5)
    payload_position: tuple[float, float, float] = (0.0, 0.07, 0.0)
    slack_values: tuple[float, ...] = tuple(np.linspace(0.0, 1.0e-3, 11))
    pretensions: tuple[float, ...] = (0.0, 2.5, 5.0, 10.0)
    stiffness_factors: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
    kappas: tuple[float, ...] = tuple(np.logspace(-1, 3, 17))

    @classmethod
    def short(cls) -> AnalysisSettings:
        """CI settings: coarse grids, 3 s runs (45° step, 5° sine at 2.09 rad/s)."""
        return cls(
            grid=7,
            sweep_points=15,
            sine_amplitude=deg2rad(5.0),
            sine_omega=2.0 * np.pi / 3.0,
            duration=3.0,
            settle=0.5,
            decoupled_controllers=("cascade",),
            payloads=(0.0, 0.3),
            slack_values=(0.0, 0.25e-3, 0.5e-3, 1.0e-3),
            pretensions=(0.0, 5.0),
            stiffness_factors=(0.5, 1.0, 2.0),
            kappas=tuple(np.logspace(-1, 3, 5)),
        )


# ======================================================================== inertial


@dataclass(frozen=True)
class InertialResult:
    """Inertial coupling of a rig.

    maps: the workspace maps (speed sets "thesis_10rpm", "no_load", "limit")
    budget: per joint, inertial torques against friction and motor torque
    accelerations: drive-limited joint accelerations used for the reactions [rad/s²]
    payload_free: {payload [kg]: max free-acceleration coupling (n, n)} [1]
    payload_normalized: {payload [kg]: max normalised mass coupling (n, n)} [1]
    """

    maps: InertialMaps
    budget: tuple[JointTorqueBudget, ...]
    accelerations: FloatArray
    payload_free: Mapping[float, FloatArray]
    payload_normalized: Mapping[float, FloatArray]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint order."""
        return self.maps.joint_names


def analyse_inertial(
    rig: RigModel, drive: DriveTrain, settings: AnalysisSettings | None = None
) -> InertialResult:
    """Inertial maps over the workspace, the torque budget and the payload sensitivity.

    rig, drive: the loaded rig and its drive train
    settings: grid size and payloads (default :class:`AnalysisSettings`)
    """
    st = settings or AnalysisSettings()
    names = rig.joint_names
    first = names[0]
    grid = workspace_grid(rig, st.grid, margin=0.0, fixed={first: 0.0})
    limit = np.asarray(rig.model.velocityLimit, dtype=float)
    sets = {
        "thesis_10rpm": {j: rpm2rads(THESIS_SPEED_RPM) for j in names},
        "no_load": {
            j: deg2rad(THESIS_NO_LOAD_DEG_S.get(j, THESIS_NO_LOAD_DEG_S["X"])) for j in names
        },
        "limit": {j: float(limit[k]) for k, j in enumerate(names)},
    }
    maps = inertial_maps(rig.model, grid, speed_sets(names, sets), drive)
    mmax = maps.peak(maps.mass)
    acc = drive_limited_acceleration(drive, mmax)
    k_taut = np.array([_taut_stiffness(law) for law in drive.tendons])
    budget = torque_budget(maps, drive, acc, joint_stiffness(drive.coupling, k_taut))
    pf: dict[float, FloatArray] = {}
    pn: dict[float, FloatArray] = {}
    for m in st.payloads:
        model = with_payload(rig.model, names[-1], m, st.payload_position)
        data = model.createData()
        free = np.zeros((len(names),) * 2)
        norm = np.zeros_like(free)
        for q in grid.points:
            M = mass_matrix(model, data, q)
            free = np.maximum(free, np.abs(free_acceleration_coupling(M)))
            norm = np.maximum(norm, np.abs(normalized_coupling(M)))
        pf[float(m)] = free
        pn[float(m)] = norm
    return InertialResult(maps, tuple(budget), acc, pf, pn)


def _taut_stiffness(law: object) -> float:
    if isinstance(law, TendonParams):
        return law.k
    tendon = getattr(law, "tendon", None)
    if isinstance(tendon, TendonParams):
        return tendon.k
    raise ParameterError(f"unsupported tension law {type(law).__name__}")


# ======================================================================== transmission


@dataclass(frozen=True)
class SensitivityCurve:
    """A coupling measure against one parameter.

    parameter: what was varied (name and unit, e.g. "slack [m]")
    values: the parameter values [unit of parameter]
    series: {label: measure per value} (widths [rad], slopes [rad/rad])
    """

    parameter: str
    values: FloatArray
    series: Mapping[str, FloatArray]


@dataclass(frozen=True)
class TransmissionResult:
    """Transmission coupling of a rig.

    locked: locked-motor coupling, joint i driven by its pair (n, n) [rad/rad]
    load: locked-motor coupling, joint i loaded by a torque (n, n) [rad/rad]
    servoed: {κ: coupling with the other joints under a proportional servo} [rad/rad]
    free_play: free play of each joint's pair with the study's slack [rad]
    loops: {"<moved>" or "<moved>+g": hysteresis loop} (+g: gravity load)
    sensitivity: {"slack", "pretension", "stiffness", "payload": SensitivityCurve}
    slack: lost length of the loops [m]; pretension: home pretension [N]
    """

    locked: FloatArray
    load: FloatArray
    servoed: Mapping[float, FloatArray]
    free_play: Mapping[str, float]
    loops: Mapping[str, HysteresisLoop]
    sensitivity: Mapping[str, SensitivityCurve]
    slack: float
    pretension: float


def _pretension(law: TendonParams) -> float:
    return -law.k * (law.e0 + law.s)


def _pairs_downstream(names: Sequence[str]) -> list[tuple[str, str]]:
    """Ordered (moved, responder) pairs with the responder distal to the moved joint."""
    return [(names[i], names[j]) for i in range(len(names)) for j in range(i + 1, len(names))]


def analyse_transmission(
    rig: RigModel, drive: DriveTrain, settings: AnalysisSettings | None = None
) -> TransmissionResult:
    """Locked-motor, load and servoed coupling; slack loops; sensitivity curves.

    rig: the rig (its Pinocchio model gives the gravity and payload loads)
    drive: the drive train (nominal tendons: stiffness, pretension)
    settings: slack, sweep and sensitivity settings
    """
    st = settings or AnalysisSettings()
    cm, r_m = drive.coupling, drive.r_m
    names = cm.joint_names
    laws0 = tuple(drive.tendons)
    if not all(isinstance(t, TendonParams) for t in laws0):
        raise ParameterError("analyse_transmission: needs TendonParams tendons")
    base = laws0[0]
    assert isinstance(base, TendonParams)
    t0 = _pretension(base)
    k0 = base.k
    locked = locked_motor_coupling(cm, r_m)
    load = load_coupling(cm, laws0, r_m)
    servoed = {float(kap): servoed_coupling(cm, r_m, kap) for kap in (*st.kappas, np.inf)}
    laws_b = lost_length_laws(laws0, st.slack)
    fp = {j: free_play(cm, laws_b, r_m, j) for j in names}
    grav = gravity_load(rig.model)
    loops: dict[str, HysteresisLoop] = {}
    for moved in names[:-1]:
        loops[moved] = hysteresis_loop(
            cm, laws_b, r_m, moved, st.sweep_amplitude, n=st.sweep_points
        )
        loops[f"{moved}+g"] = hysteresis_loop(
            cm, laws_b, r_m, moved, st.sweep_amplitude, n=st.sweep_points, load=grav
        )
    pairs = _pairs_downstream(names)
    # the gravity-loaded curves: the first and the last neighbour pair (Y → Z, Z → X)
    loaded_pairs = [pairs[0]] + ([pairs[-1]] if len(pairs) > 1 else [])
    sens: dict[str, SensitivityCurve] = {}
    # slack: loop width (no load) for each pretension, closed form and sweep
    sv = np.asarray(st.slack_values, dtype=float)
    ser: dict[str, FloatArray] = {}
    moved, resp = pairs[0]
    for T in st.pretensions:
        widths = []
        for b in sv:
            laws = lost_length_laws(laws0, b, pretension=T)
            lp = hysteresis_loop(cm, laws, r_m, moved, st.sweep_amplitude, n=st.sweep_points)
            widths.append(lp.width(resp))
        ser[f"{moved}->{resp} loop width, T0 = {T:g} N"] = np.array(widths)
        ser[f"{resp} free play (closed form), T0 = {T:g} N"] = np.array(
            [free_play(cm, lost_length_laws(laws0, b, pretension=T), r_m, resp) for b in sv]
        )
    sens["slack"] = SensitivityCurve("slack b [m]", sv, ser)
    # pretension at the study's slack: free play per joint
    tv = np.linspace(0.0, 2.0 * max(st.pretensions), 9)
    sens["pretension"] = SensitivityCurve(
        "pretension T0 [N]",
        tv,
        {
            f"{j} free play": np.array(
                [free_play(cm, lost_length_laws(laws0, st.slack, pretension=T), r_m, j) for T in tv]
            )
            for j in names
        },
    )
    # stiffness: gravity-loaded slopes with taut tendons (payload 0 and the largest), and
    # the free play a lost length leaves at each stiffness (the pretension stretch T0/k
    # shrinks as k grows)
    kv = k0 * np.asarray(st.stiffness_factors, dtype=float)
    ser = {}
    for m in (0.0, max(st.payloads)):
        load_m = gravity_load(with_payload(rig.model, names[-1], m, st.payload_position))
        for mv, rs in loaded_pairs:
            slopes = []
            for k in kv:
                laws = lost_length_laws(laws0, 0.0, pretension=t0, stiffness=k)
                lp = hysteresis_loop(
                    cm, laws, r_m, mv, st.sweep_amplitude, n=st.sweep_points, load=load_m
                )
                slopes.append(lp.slope(rs))
            ser[f"{mv}->{rs} slope (taut), payload {m:g} kg"] = np.array(slopes)
    for j in names:
        ser[f"{j} free play at b = {1e3 * st.slack:g} mm"] = np.array(
            [
                free_play(cm, lost_length_laws(laws0, st.slack, pretension=t0, stiffness=k), r_m, j)
                for k in kv
            ]
        )
    sens["stiffness"] = SensitivityCurve("tendon stiffness k [N/m]", kv, ser)
    # payload: gravity-loaded loop widths with slack, slopes with taut tendons
    pv = np.asarray(st.payloads, dtype=float)
    ser = {}
    laws_taut = lost_length_laws(laws0, 0.0)
    for mv, rs in loaded_pairs:
        widths, slopes = [], []
        for m in pv:
            load_m = gravity_load(with_payload(rig.model, names[-1], m, st.payload_position))
            lp = hysteresis_loop(
                cm, laws_b, r_m, mv, st.sweep_amplitude, n=st.sweep_points, load=load_m
            )
            widths.append(lp.width(rs))
            lt = hysteresis_loop(
                cm, laws_taut, r_m, mv, st.sweep_amplitude, n=st.sweep_points, load=load_m
            )
            slopes.append(lt.slope(rs))
        ser[f"{mv}->{rs} loop width (slack)"] = np.array(widths)
        ser[f"{mv}->{rs} slope (taut)"] = np.array(slopes)
    sens["payload"] = SensitivityCurve("payload [kg]", pv, ser)
    return TransmissionResult(locked, load, servoed, fp, loops, sens, st.slack, t0)


# ======================================================================== closed loop


@dataclass(frozen=True)
class ClosedLoopResult:
    """Closed-loop coupling runs and matrices.

    runs: every run
    matrices: {(controller, inertia, signal, slack [m]): C (n, n) [deg/deg]}
    residuals: the same keys, end residuals [deg/deg]
    joint_names: joint order
    baseline: {(controller, inertia, slack [m]): range of each joint with every reference
        at zero (self-excited motion, e.g. a slack limit cycle) [rad], shape (n,)}
    """

    runs: tuple[ClosedLoopRun, ...]
    matrices: Mapping[tuple[str, str, str, float], FloatArray]
    residuals: Mapping[tuple[str, str, str, float], FloatArray]
    joint_names: tuple[str, ...]
    baseline: Mapping[tuple[str, str, float], FloatArray] = field(default_factory=dict)

    def net(self, key: tuple[str, str, str, float]) -> FloatArray:
        """C_net[j, i] = max(0, range_j − range_j,hold)/range_i [deg/deg]: the coupling less
        the self-excited motion of the same loop with every reference at zero (a lower
        bound of the motion the command causes). key: (controller, inertia, signal, slack).
        """
        ctl, inertia, _sig, b = key
        base = self.baseline.get((ctl, inertia, b))
        C = np.array(self.matrices[key], dtype=float)
        if base is None:
            return C
        names = self.joint_names
        out = C.copy()
        for r in self.runs:
            e = r.experiment
            if (r.controller, r.inertia, e.signal, e.slack) != key:
                continue
            i = names.index(e.moved)
            span_i = r.span(e.moved)
            for j, name in enumerate(names):
                if j != i and span_i > 0:
                    out[j, i] = max(0.0, r.span(name) - float(base[j])) / span_i
        return out

    def inertial_contribution(self, controller: str, signal: str, slack: float) -> FloatArray:
        """|C_full − C_decoupled| [deg/deg] (NaN if a variant was not simulated)."""
        a = self.matrices.get((controller, "full", signal, slack))
        b = self.matrices.get((controller, "decoupled", signal, slack))
        if a is None or b is None:
            return np.full((len(self.joint_names),) * 2, np.nan)
        return np.asarray(np.abs(a - b), dtype=float)


def analyse_closed_loop(
    rig: RigModel, drive: DriveTrain, settings: AnalysisSettings | None = None
) -> ClosedLoopResult:
    """Step and sine on each axis, others held at zero, with and without slack, for every
    controller and link-dynamics variant of ``settings``."""
    st = settings or AnalysisSettings()
    names = rig.joint_names
    signals: tuple[tuple[Signal, float, float], ...] = (
        ("step", st.step_amplitude, 0.0),
        ("sine", st.sine_amplitude, st.sine_omega),
    )
    exps = [
        Experiment(j, sig, amp, omega, b, st.settle)
        for b in (0.0, st.slack)
        for j in names
        for sig, amp, omega in signals
    ]
    exps += [Experiment(names[0], "hold", 0.0, 0.0, b, st.settle) for b in (0.0, st.slack)]
    opts = SimOptions(method="rk4", n_sub=st.n_sub, log=("states",))
    runs: list[ClosedLoopRun] = []
    mats: dict[tuple[str, str, str, float], FloatArray] = {}
    resid: dict[tuple[str, str, str, float], FloatArray] = {}
    base: dict[tuple[str, str, float], FloatArray] = {}
    for ctl, inertia in itertools.product(st.controllers, st.inertia):
        if (
            inertia == "decoupled"
            and st.decoupled_controllers is not None
            and ctl not in st.decoupled_controllers
        ):
            continue
        rr = simulate_experiments(
            rig, drive, exps, ctl, st.settle + st.duration, inertia, options=opts
        )
        runs += rr
        for r in rr:
            if r.experiment.signal == "hold":
                base[(ctl, inertia, float(r.experiment.slack))] = np.array(
                    [r.span(j) for j in names]
                )
        for b in (0.0, st.slack):
            for sig in ("step", "sine"):
                sel = [r for r in rr if r.experiment.slack == b and r.experiment.signal == sig]
                key = (ctl, inertia, sig, float(b))
                mats[key] = coupling_matrix_from_runs(sel, names)
                resid[key] = coupling_matrix_from_runs(sel, names, residual=True)
    return ClosedLoopResult(tuple(runs), mats, resid, tuple(names), base)


# ======================================================================== table & verdict


@dataclass(frozen=True)
class PairRow:
    """One ordered pair "moved → responder" and its couplings [deg/deg].

    values: {column label: coupling [deg/deg] (NaN: not computed)}
    """

    moved: str
    responder: str
    values: Mapping[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """ "i → j"."""
        return f"{self.moved} → {self.responder}"


def pair_table(
    joint_names: Sequence[str],
    columns: Mapping[str, FloatArray],
) -> list[PairRow]:
    """Rows per ordered pair i → j from coupling matrices C[j, i] [deg/deg].

    columns: {label: C (n, n)}
    """
    rows = []
    for i, mi in enumerate(joint_names):
        for j, mj in enumerate(joint_names):
            if i == j:
                continue
            rows.append(PairRow(mi, mj, {k: float(C[j, i]) for k, C in columns.items()}))
    return rows


def markdown_pair_table(
    rows: Sequence[PairRow], percent: bool = False, fmt: str = ".4f", unit: str | None = None
) -> str:
    """A markdown table: pair | one column per label (deg/deg, or % when ``percent``).

    unit: unit label of the values (default "deg/deg" or "%")
    """
    if not rows:
        return ""
    labels = list(rows[0].values)
    unit = unit or ("%" if percent else "deg/deg")
    head = "| pair (i → j) | " + " | ".join(f"{lab} [{unit}]" for lab in labels) + " |"
    sep = "|---|" + "---|" * len(labels)
    body = []
    for r in rows:
        cells = []
        for lab in labels:
            v = r.values[lab]
            cells.append("—" if not np.isfinite(v) else format(100 * v if percent else v, fmt))
        body.append(f"| {r.label} | " + " | ".join(cells) + " |")
    return "\n".join([head, sep, *body])


@dataclass(frozen=True)
class Verdict:
    """The answer to thesis 5.5's "inertial coupling is not a factor below 10 rpm".

    holds_taut: the claim holds with taut (pretensioned) tendons
    holds_slack: the claim holds with the study's slack
    lines: the numbers behind it, one sentence each
    """

    holds_taut: bool
    holds_slack: bool
    lines: tuple[str, ...]

    def text(self) -> str:
        """The verdict as a paragraph."""
        head = (
            "**Verdict on thesis 5.5** — 'inertial coupling is not a factor below 10 rpm': "
            + ("holds" if self.holds_taut else "does not hold")
            + " with taut tendons; "
            + ("holds" if self.holds_slack else "does not hold")
            + " once the tendons have slack."
        )
        return "\n".join([head, "", *[f"- {s}" for s in self.lines]])


@dataclass(frozen=True)
class ShareCheck:
    """Is a closed-loop inertial share the links' dynamics or chaos? (one controller)

    controller, signal: the run; pair: "i → j" of the largest share with slack
    share: |c_full − c_decoupled| [deg/deg]
    spread: range of c_full over relative perturbations of the command [deg/deg]
    perturbations: the relative perturbations [1]; couplings: c_full per perturbation
    """

    controller: str
    signal: str
    pair: str
    share: float
    spread: float
    perturbations: tuple[float, ...]
    couplings: tuple[float, ...]

    @property
    def robust(self) -> bool:
        """The share exceeds three times the perturbation spread."""
        return self.share > 3.0 * self.spread


def perturbation_spreads(
    rig: RigModel,
    drive: DriveTrain,
    closed: ClosedLoopResult,
    settings: AnalysisSettings | None = None,
) -> dict[str, ShareCheck]:
    """For each controller run with decoupled links: rerun its largest slack inertial
    share with the command perturbed by relative 1e-9 … 1e-4 (one batch of the analysis's
    size, so its compiled run is reused) and measure the spread of the coupling."""
    st = settings or AnalysisSettings()
    names = closed.joint_names
    out: dict[str, ShareCheck] = {}
    opts = SimOptions(method="rk4", n_sub=st.n_sub, log=("states",))
    n_sets = 2 * len(names) * 2 + 2
    pert = (0.0, *(float(p) for p in np.logspace(-9, -4, n_sets - 1)))
    for ctl in st.controllers:
        best: tuple[float, str, int, int] | None = None
        for sig in ("step", "sine"):
            d = closed.inertial_contribution(ctl, sig, float(st.slack))
            if np.all(np.isnan(d)):
                continue
            d = np.where(np.eye(len(names), dtype=bool), 0.0, np.nan_to_num(d))
            jj, ii = np.unravel_index(int(np.argmax(d)), d.shape)
            if best is None or d[jj, ii] > best[0]:
                best = (float(d[jj, ii]), sig, int(ii), int(jj))
        if best is None:
            continue
        share, sig, i, j = best
        amp, omega = (
            (st.step_amplitude, 0.0) if sig == "step" else (st.sine_amplitude, st.sine_omega)
        )
        signal: Signal = "step" if sig == "step" else "sine"
        exps = [
            Experiment(names[i], signal, amp * (1 + p), omega, float(st.slack), st.settle)
            for p in pert
        ]
        runs = simulate_experiments(
            rig, drive, exps, ctl, st.settle + st.duration, "full", options=opts
        )
        vals = tuple(r.coupling(names[j]) for r in runs)
        out[ctl] = ShareCheck(
            ctl, sig, f"{names[i]} → {names[j]}", share, float(np.ptp(vals)), pert, vals
        )
    return out


def inertial_verdict(
    inertial: InertialResult,
    closed: ClosedLoopResult | None,
    slack: float,
    spreads: Mapping[str, ShareCheck] | None = None,
) -> Verdict:
    """Compare the inertial torques with what holds the joints, and the closed-loop
    inertial contribution (full − decoupled links) with and without slack.

    With closed-loop runs the claim holds when every controller's inertial contribution
    stays below :data:`NEGLIGIBLE` deg/deg, or (with ``spreads`` from
    :func:`perturbation_spreads`) when a larger one is within the chaotic spread of the
    same run. Without closed-loop runs it is judged on torques: taut tendons hold a
    joint through its motor pair, so the worst velocity-product and reaction torques must
    stay below 1 % of the pair's friction at the joint; a joint in its slack band is held
    only by its bearing, so they must stay below the bearing friction.
    """
    lines = []
    w10 = rpm2rads(THESIS_SPEED_RPM)
    torque_taut, torque_slack = True, True
    for b in inertial.budget:
        tv = b.velocity["thesis_10rpm"]
        worst = max(tv, b.reaction)
        torque_taut &= worst < 0.01 * b.motor_friction
        torque_slack &= worst < b.joint_friction
        lines.append(
            f"joint {b.joint}: worst velocity-product torque at 10 rpm {1e3 * tv:.3g} mN m, "
            f"inertial reaction at the drive-limited accelerations {1e3 * b.reaction:.3g} mN m; "
            f"joint bearing friction {1e3 * b.joint_friction:.3g} mN m, motor-pair friction "
            f"at the joint {1e3 * b.motor_friction:.3g} mN m, motor-pair stall torque "
            f"{b.motor_torque:.3g} N m (velocity products = "
            f"{100 * tv / b.motor_friction:.2g} % of the motor friction, "
            f"{tv / b.joint_friction:.2g}x the bearing friction; they reach the bearing "
            f"friction at {rads2rpm(speed_for_torque(w10, tv, b.joint_friction)):.3g} rpm); "
            f"on the locked tendons they deflect the joint by "
            f"{rad2deg(b.deflection(worst)):.2g} deg"
        )
    fm = InertialMaps.peak(inertial.maps.free_acceleration)
    np.fill_diagonal(fm, 0.0)
    j, i = np.unravel_index(int(np.argmax(fm)), fm.shape)
    names = inertial.joint_names
    q_worst = rad2deg(1.0) * inertial.maps.argpeak(inertial.maps.free_acceleration, int(j), int(i))
    lines.append(
        f"an unheld (free) joint would follow another's acceleration by up to "
        f"{fm[j, i]:.3g} deg/deg ({names[i]} → {names[j]}, links alone, at q = "
        f"{np.round(q_worst, 1).tolist()} deg); the motors' reflected inertia dilutes this "
        f"to {_offdiag_peak(inertial.maps.free_acceleration_drive):.3g} when they are "
        "dragged along (that part is the routing's kinematic coupling, not the links')"
    )
    holds_taut, holds_slack = torque_taut, torque_slack
    if closed is not None:
        controllers = sorted({k[0] for k in closed.matrices})
        for b_val, tag in ((0.0, "taut"), (slack, "slack")):
            ok_all = True
            for ctl in controllers:
                worst, where = 0.0, ""
                for sig in ("step", "sine"):
                    d = closed.inertial_contribution(ctl, sig, b_val)
                    if np.all(np.isnan(d)):
                        continue
                    dd = np.where(np.eye(len(names), dtype=bool), 0.0, np.nan_to_num(d))
                    jj, ii = np.unravel_index(int(np.argmax(dd)), dd.shape)
                    if dd[jj, ii] >= worst:
                        worst = float(dd[jj, ii])
                        where = f"{names[ii]} → {names[jj]}, {sig}"
                if not where:
                    continue
                ok = worst < NEGLIGIBLE
                note = ""
                chk = (spreads or {}).get(ctl) if tag == "slack" else None
                if not ok and chk is not None:
                    if chk.robust:
                        note = (
                            f"; robust: the run spreads by only {chk.spread:.2g} deg/deg "
                            "under 1e-9…1e-4 perturbations of its command"
                        )
                    else:
                        ok = True
                        note = (
                            f"; but the run itself spreads by {chk.spread:.2g} deg/deg under "
                            "1e-9…1e-4 perturbations of its command (a chaotic slack limit "
                            "cycle), so this share is not attributable to the inertia"
                        )
                ok_all &= ok
                lines.append(
                    f"closed loop ({ctl}), {tag} tendons"
                    + (f" (lost length {1e3 * slack:g} mm)" if tag == "slack" else "")
                    + f": the links' inertia changes the coupling by at most {worst:.3g} "
                    f"deg/deg ({100 * worst:.2g} %, {where}) — "
                    + ("negligible" if worst < NEGLIGIBLE else "not negligible")
                    + f" (threshold {NEGLIGIBLE:g} deg/deg){note}"
                )
            if tag == "taut":
                holds_taut = ok_all
            else:
                holds_slack = ok_all
    return Verdict(bool(holds_taut), bool(holds_slack), tuple(lines))


def _offdiag_peak(values: FloatArray) -> float:
    p = InertialMaps.peak(values)
    np.fill_diagonal(p, 0.0)
    return float(np.max(p))


def held_coupling(inertial: InertialResult, omega: float) -> FloatArray:
    """C[j, i] = max_q |M_ji| ω² / K_q,jj [deg/deg]: joint j held by its locked-motor
    tendons while joint i oscillates at ω [rad/s] (reaction M_ji q̈_i, q̈_i = −ω² q_i,
    on the joint stiffness K_q,jj [N m/rad]); zero on the diagonal."""
    Mp = InertialMaps.peak(inertial.maps.mass)
    K = np.array([b.tendon_stiffness for b in inertial.budget])
    C = Mp * omega**2 / K[:, None]
    np.fill_diagonal(C, 1.0)
    return np.asarray(C, dtype=float)


def summary_columns(
    inertial: InertialResult | None,
    transmission: TransmissionResult | None,
    closed: ClosedLoopResult | None,
    omega: float = 0.261,
) -> dict[str, dict[str, FloatArray]]:
    """The coupling matrices of the three tables {"inertial"|"transmission"|"closed_loop":
    {column label: C (n, n) [deg/deg]}}.

    omega: frequency of the "j held" inertial column [rad/s]
    """
    out: dict[str, dict[str, FloatArray]] = {}
    if inertial is not None:
        m = inertial.maps
        out["inertial"] = {
            "links, j free (max over workspace)": m.peak(m.free_acceleration),
            "normalised M_ji/√(M_jj M_ii) (max)": m.peak(m.normalized),
            "links + motors, j free (max)": m.peak(m.free_acceleration_drive),
            f"j held by locked tendons, i at {omega:.3g} rad/s": held_coupling(inertial, omega),
        }
        if closed is not None:
            for b in sorted({k[3] for k in closed.matrices}):
                for ctl in sorted({k[0] for k in closed.matrices}):
                    d = np.fmax(
                        closed.inertial_contribution(ctl, "step", b),
                        closed.inertial_contribution(ctl, "sine", b),
                    )
                    if not np.all(np.isnan(d)):
                        tag = "taut" if b == 0 else f"slack {1e3 * b:g} mm"
                        out["inertial"][f"closed-loop share, {ctl}, {tag}"] = d
    if transmission is not None:
        t = transmission
        tr: dict[str, FloatArray] = {
            "motors locked, i by its pair": t.locked,
            "motors locked, i loaded": t.load,
            "others servoed, κ = 10": t.servoed.get(10.0, _nearest(t.servoed, 10.0)),
            "others servoed, κ = ∞": t.servoed[float("inf")],
        }
        out["transmission"] = tr
    if closed is not None:
        cl: dict[str, FloatArray] = {}
        for key in closed.matrices:
            ctl, inertia, sig, b = key
            if inertia != "full":
                continue
            tag = "taut" if b == 0 else f"slack {1e3 * b:g} mm"
            cl[f"{ctl} {sig} {tag}"] = closed.net(key)
        out["closed_loop"] = cl
    return out


def _nearest(d: Mapping[float, FloatArray], key: float) -> FloatArray:
    finite = [k for k in d if np.isfinite(k)]
    return d[min(finite, key=lambda k: abs(np.log(k / key)))]


def loop_width_matrix(t: TransmissionResult, names: Sequence[str]) -> FloatArray:
    """Hysteresis loop widths [rad] of the no-load sweeps, W[j, i] (NaN where not swept)."""
    n = len(names)
    W = np.full((n, n), np.nan)
    for i, mv in enumerate(names):
        lp = t.loops.get(mv)
        if lp is None:
            continue
        for j, rs in enumerate(names):
            if j != i:
                W[j, i] = lp.width(rs)
    return W
