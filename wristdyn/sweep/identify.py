"""The identification seam of ``identify`` scenarios: simulate a run, then fit a model
to its trace and record the estimates with the 1σ each fit reports.

An :class:`Identifier` turns one simulated trace into an :class:`Estimate`. Identifiers
are looked up by the spec's ``[scenario.identify] method`` in :data:`IDENTIFIERS`;
:func:`register_identifier` adds one (the IDIM-LS and output-error fits of
:mod:`wristdyn.identification` plug in here through a small adapter).

``idim_ls`` (:class:`DriveIdimLS`) hands each joint to the IDIM-LS of
:mod:`wristdyn.identification.idim` (when that module is present). Built in, and the
default: ``joint_idim`` (:class:`JointIdimLS`), the inverse-dynamics least-squares fit of each
joint's effective friction on the thesis's 2-state joint model (thesis 2.3, 3.8, 5.7;
α, β and J_eq from :func:`wristdyn.closed_loop.joint_motor_model`)::

    J_eq q̈ = J_eq (β u_j − α q̇) − F_c sgn(q̇) − F_v q̇
    ⇒  y = J_eq (β u_j − α q̇ − q̈) = [sgn(q̇), q̇] · [F_c, F_v]ᵀ

with u_j the pair voltage (each own motor's voltage times the sign of its coupling entry,
averaged) [V], q the measured pot angle [rad]. Both q and u_j pass the same zero-phase
Butterworth low-pass (``cutoff`` [Hz], ``order``), q̇ and q̈ are central differences, the
rows at the ends (one cutoff period) and with |q̇| < ``min_speed`` [rad/s] are dropped and
the rest decimated by ``decimate``. The fit is ordinary least squares,
θ̂ = (AᵀA)⁻¹Aᵀy, with the textbook covariance σ̂²(AᵀA)⁻¹, σ̂² = ‖y − Aθ̂‖²/(n − 2) — which
assumes independent residuals; the uncertainty_calibration study checks that claim.

The plant's own friction seen at the joint in this model (``nominal``), with η and N the
gearhead efficiency and ratio and ρ = r_m/|R_tj| of each own motor t (motoring)::

    F_c = F_c,joint + Σ_t η N T_c,t / ρ,      F_v = F_v,joint + Σ_t η N² b_t / ρ²
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import SpecError
from wristdyn.sweep.quantities import quantity

if TYPE_CHECKING:
    from wristdyn.params import NamedVector
    from wristdyn.plant import Plant
    from wristdyn.trace import Trace

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Estimate:
    """What one fit reports.

    names, units: the identified parameters; estimate, sigma: values and 1σ [units]
    nominal: the values the simulated plant implies (NaN where none) [units]
    groups, fit_rms: rms residual per fit group (e.g. per joint) [group units]
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    estimate: FloatArray
    sigma: FloatArray
    nominal: FloatArray
    fit_rms: FloatArray


class Identifier(ABC):
    """Fits a model to one simulated trace."""

    name: ClassVar[str]
    #: trace groups the fit reads (added to the simulation log)
    needs: ClassVar[tuple[str, ...]] = ("measurements", "inputs")

    @classmethod
    @abstractmethod
    def from_options(cls, options: Mapping[str, Any], plant: Plant, where: str) -> Identifier:
        """Build from the spec's ``[scenario.identify]`` table (``method`` removed);
        raises :class:`SpecError` naming ``where.<key>``."""

    @abstractmethod
    def parameters(self) -> list[tuple[str, str]]:
        """(name, SI unit) of every identified parameter, in order."""

    @abstractmethod
    def groups(self) -> list[tuple[str, str]]:
        """(fit group, SI unit of its residual)."""

    @abstractmethod
    def identify(self, trace: Trace, plant: Plant, p: NamedVector) -> Estimate:
        """Fit the trace of a run of ``plant`` with parameters ``p`` [SI]."""


class JointIdimLS(Identifier):
    """Per-joint IDIM-LS of the effective Coulomb and viscous friction (module doc).

    joints: the joints to fit; cutoff: low-pass cutoff [Hz]; order: filter order
    decimate: keep every n-th row [1]; min_speed: smallest |q̇| kept [rad/s]
    """

    name = "joint_idim"

    def __init__(
        self,
        plant: Plant,
        joints: tuple[str, ...],
        cutoff: float = 15.0,
        order: int = 4,
        decimate: int = 5,
        min_speed: float = 0.05,
    ) -> None:
        from wristdyn.closed_loop import joint_motor_model

        self.joints = joints
        self.cutoff = cutoff
        self.order = order
        self.decimate = decimate
        self.min_speed = min_speed
        drive = plant.drive
        R = drive.coupling.R
        self._own: dict[str, list[tuple[str, float, float]]] = {}
        self._model = {j: joint_motor_model(plant, j) for j in joints}
        for j in joints:
            jj = plant.joint_names.index(j)
            own = []
            for t, d in enumerate(drive.coupling.drives or ()):
                if d == j:
                    rho = drive.r_m[t] / abs(R[t, jj])
                    own.append((plant.tendon_names[t], float(np.sign(R[t, jj])), float(rho)))
            if len(own) < 2:
                raise SpecError(f"joint_idim: joint {j!r} has no antagonistic pair of its own")
            self._own[j] = own

    @classmethod
    def from_options(cls, options: Mapping[str, Any], plant: Plant, where: str) -> JointIdimLS:
        allowed = {"joints", "cutoff", "order", "decimate", "min_speed"}
        unknown = sorted(set(options) - allowed)
        if unknown:
            raise SpecError(f"{where}: unknown keys {unknown} for 'joint_idim'; allowed: {allowed}")
        joints = options.get("joints", list(plant.joint_names))
        if not isinstance(joints, list) or not joints:
            raise SpecError(f"{where}.joints: expected a non-empty list, got {joints!r}")
        for j in joints:
            if j not in plant.joint_names:
                raise SpecError(
                    f"{where}.joints: unknown joint {j!r}; joints: {', '.join(plant.joint_names)}"
                )
        cutoff = quantity(options.get("cutoff", 15.0), "Hz", f"{where}.cutoff")
        if not 0 < cutoff < 500.0:
            raise SpecError(f"{where}.cutoff: must be in (0, 500) Hz at 1 kHz, got {cutoff!r}")
        order = options.get("order", 4)
        decimate = options.get("decimate", 5)
        for key, v in (("order", order), ("decimate", decimate)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise SpecError(f"{where}.{key}: expected an integer >= 1, got {v!r}")
        min_speed = quantity(options.get("min_speed", 0.05), "rad/s", f"{where}.min_speed")
        if min_speed < 0:
            raise SpecError(f"{where}.min_speed: must be >= 0, got {min_speed!r}")
        return cls(plant, tuple(joints), cutoff, int(order), int(decimate), min_speed)

    def parameters(self) -> list[tuple[str, str]]:
        out = []
        for j in self.joints:
            out += [(f"{j}.coulomb", "N m"), (f"{j}.viscous", "N m s/rad")]
        return out

    def groups(self) -> list[tuple[str, str]]:
        return [(j, "N m") for j in self.joints]

    def nominal(self, plant: Plant, p: NamedVector) -> FloatArray:
        """The effective friction the plant implies (module docstring) [N m, N m s/rad]."""
        out = []
        for j in self.joints:
            fc = p[f"joint.{j}.coulomb"]
            fv = p[f"joint.{j}.viscous"]
            for t, _, rho in self._own[j]:
                gm = plant.drive.motors[plant.tendon_names.index(t)]
                eta, n = gm.gearbox.efficiency, gm.ratio
                fc += eta * n * p[f"motor.{t}.coulomb"] / rho
                fv += eta * n**2 * p[f"motor.{t}.viscous"] / rho**2
            out += [fc, fv]
        return np.array(out)

    def regression(self, trace: Trace, joint: str) -> tuple[FloatArray, FloatArray]:
        """The IDIM rows of one joint: (A (n, 2) [1, rad/s], y (n,) [N m])."""
        from scipy import signal

        dt = trace.dt
        q = np.asarray(trace[f"pot.{joint}_meas"])
        u = np.mean([s * np.asarray(trace[f"u.{t}"]) for t, s, _ in self._own[joint]], axis=0)
        b, a = signal.butter(self.order, self.cutoff * 2.0 * dt)
        qf = signal.filtfilt(b, a, q)
        uf = signal.filtfilt(b, a, u)
        qd = np.gradient(qf, dt)
        qdd = np.gradient(qd, dt)
        mdl = self._model[joint]
        y = mdl.inertia * (mdl.beta * uf - mdl.alpha * qd - qdd)
        edge = max(2, round(1.0 / (self.cutoff * dt)))
        keep = np.zeros(q.size, dtype=bool)
        keep[edge : q.size - edge] = True
        keep &= np.abs(qd) >= self.min_speed
        idx = np.flatnonzero(keep)[:: self.decimate]
        A = np.column_stack([np.sign(qd[idx]), qd[idx]])
        return A, y[idx]

    def identify(self, trace: Trace, plant: Plant, p: NamedVector) -> Estimate:
        est, sig, rms = [], [], []
        for j in self.joints:
            A, y = self.regression(trace, j)
            n = y.size
            if n <= 2:
                est += [np.nan, np.nan]
                sig += [np.nan, np.nan]
                rms.append(np.nan)
                continue
            theta, *_ = np.linalg.lstsq(A, y, rcond=None)
            r = y - A @ theta
            s2 = float(r @ r) / (n - 2)
            cov = s2 * np.linalg.inv(A.T @ A)
            est += list(theta)
            sig += list(np.sqrt(np.diag(cov)))
            rms.append(float(np.sqrt(np.mean(r**2))))
        names, units = zip(*self.parameters(), strict=True)
        return Estimate(
            names=tuple(names),
            units=tuple(units),
            estimate=np.array(est),
            sigma=np.array(sig),
            nominal=self.nominal(plant, p),
            fit_rms=np.array(rms),
        )


def _identification() -> tuple[Any, Any]:
    """The modules of wristdyn.identification the adapter uses, imported at run time (the
    seam: this package does not depend on them being present)."""
    import importlib

    return (
        importlib.import_module("wristdyn.identification.idim"),
        importlib.import_module("wristdyn.identification.models"),
    )


class DriveIdimLS(JointIdimLS):
    """Adapter to :func:`wristdyn.identification.idim.fit_idim` (Gautier's IDIM-LS with
    parallel filtering and decimation): each joint as a 1-DOF drive of inertia J_eq driven
    by the pair's stall torque u_τ = J_eq β u_j [N m], the back-emf damping folded into the
    viscous term and taken out after the fit::

        J_eq q̈ = u_τ − (α J_eq + F_v) q̇ − F_c sgn(q̇)

    Options: ``joints``, ``position_cutoff`` [Hz] (default 15 Hz, as ``joint_idim``:
    fit_idim's own default, 10x the motion bandwidth estimated from the data, lands near
    the Nyquist frequency on noisy pot data) and ``decimation`` (fit_idim's default).
    Needs :mod:`wristdyn.identification.idim`; a spec naming ``idim_ls`` without it gets
    a :class:`SpecError`.
    """

    name = "idim_ls"

    def __init__(
        self,
        plant: Plant,
        joints: tuple[str, ...],
        position_cutoff: float = 15.0,
        decimation: int | None = None,
    ) -> None:
        super().__init__(plant, joints)
        self.position_cutoff = position_cutoff
        self.decimation = decimation

    @classmethod
    def from_options(cls, options: Mapping[str, Any], plant: Plant, where: str) -> DriveIdimLS:
        try:
            _identification()
        except ImportError as exc:
            raise SpecError(
                f"{where}.method: 'idim_ls' needs wristdyn.identification.idim ({exc}); "
                "use 'joint_idim'"
            ) from None
        allowed = {"joints", "position_cutoff", "decimation"}
        unknown = sorted(set(options) - allowed)
        if unknown:
            raise SpecError(f"{where}: unknown keys {unknown} for 'idim_ls'; allowed: {allowed}")
        base = JointIdimLS.from_options(
            {k: v for k, v in options.items() if k == "joints"}, plant, where
        )
        cutoff = 15.0
        if "position_cutoff" in options:
            cutoff = quantity(options["position_cutoff"], "Hz", f"{where}.position_cutoff")
        dec = options.get("decimation")
        if dec is not None and (isinstance(dec, bool) or not isinstance(dec, int) or dec < 1):
            raise SpecError(f"{where}.decimation: expected an integer >= 1, got {dec!r}")
        return cls(plant, base.joints, cutoff, dec)

    def identify(self, trace: Trace, plant: Plant, p: NamedVector) -> Estimate:
        from wristdyn.friction import CoulombViscous
        from wristdyn.trace import Trace as TraceCls

        idim, models = _identification()
        fit_idim, DriveModel = idim.fit_idim, models.DriveModel

        est, sig, rms = [], [], []
        for j in self.joints:
            mdl = self._model[j]
            u = np.mean([s * np.asarray(trace[f"u.{t}"]) for t, s, _ in self._own[j]], axis=0)
            drive_trace = TraceCls(
                trace.time,
                {"position": trace[f"pot.{j}_meas"], "input": mdl.inertia * mdl.beta * u},
                {"position": "rad", "input": "N m"},
                f"{trace.source} (joint {j} as a drive)",
            )
            model = DriveModel(
                friction=CoulombViscous(viscous=0.0, coulomb=0.0, offset=0.0),
                inertia=mdl.inertia,
                smooth=False,
            )
            res = fit_idim(
                drive_trace,
                model,
                free=["viscous", "coulomb"],
                fixed={"inertia": mdl.inertia, "offset": 0.0},
                position_cutoff=self.position_cutoff,
                decimation=self.decimation,
            )
            est += [res["coulomb"], res["viscous"] - mdl.alpha * mdl.inertia]
            sig += [res.sigma_of("coulomb"), res.sigma_of("viscous")]
            rms.append(float(np.sqrt(res.residual_variance)))
        names, units = zip(*self.parameters(), strict=True)
        return Estimate(
            names=tuple(names),
            units=tuple(units),
            estimate=np.array(est),
            sigma=np.array(sig),
            nominal=self.nominal(plant, p),
            fit_rms=np.array(rms),
        )


#: identifier name (spec ``[scenario.identify] method``) -> class
IDENTIFIERS: dict[str, type[Identifier]] = {
    JointIdimLS.name: JointIdimLS,
    DriveIdimLS.name: DriveIdimLS,
}


def register_identifier(cls: type[Identifier]) -> type[Identifier]:
    """Add an identifier under ``cls.name`` (usable as a class decorator)."""
    IDENTIFIERS[cls.name] = cls
    return cls


def identifier_from(table: Mapping[str, Any], plant: Plant, where: str) -> Identifier:
    """The identifier a ``[scenario.identify]`` table names (``method``, default
    ``joint_idim``), built from its other keys; raises :class:`SpecError`."""
    method = table.get("method", "joint_idim")
    if method not in IDENTIFIERS:
        raise SpecError(
            f"{where}.method: unknown identifier {method!r}; known: {', '.join(IDENTIFIERS)}"
        )
    opts = {k: v for k, v in table.items() if k != "method"}
    return IDENTIFIERS[method].from_options(opts, plant, where)


__all__ = [
    "IDENTIFIERS",
    "DriveIdimLS",
    "Estimate",
    "Identifier",
    "JointIdimLS",
    "identifier_from",
    "register_identifier",
]
