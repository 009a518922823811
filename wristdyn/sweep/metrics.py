"""What a sweep records per run: metrics computed from the run's trace (and fit).

Each metric expands to one or more result columns, each with an SI unit. With q the
noise-free joint angle (sensor ``pot.<j>``), r the reference and e = r − q [rad]:

==================  =================================  ==========================================
metric              columns [unit]                     value
==================  =================================  ==========================================
``rms_error``       ``rms_error.<j>`` [rad]            sqrt(mean_k e_k²)
``max_error``       ``max_error.<j>`` [rad]            max_k |e_k|
``final_error``     ``final_error.<j>`` [rad]          |e| at the last sample
``coupling``        ``coupling.<j>`` [rad/rad]         for every joint j whose reference is zero:
                                                       max_k |q_j| / max_k |q_d|, d the joint with
                                                       the largest reference amplitude (deg/deg)
``max_voltage``     ``max_voltage`` [V]                max over motors and samples of |u|
``estimate``        ``est.<θ>`` [θ's unit]             identified value (identify scenarios)
``sigma``           ``sigma.<θ>`` [θ's unit]           the 1σ the fit reports
``nominal``         ``nominal.<θ>`` [θ's unit]         θ implied by the simulated plant
``fit_rms``         ``fit_rms.<group>`` [its unit]     rms residual of the fit
==================  =================================  ==========================================
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

if TYPE_CHECKING:
    from wristdyn.sweep.identify import Estimate
    from wristdyn.trace import Trace

Column = tuple[str, str]


@dataclass(frozen=True)
class RunContext:
    """What metrics need to know about the runs of a scenario.

    joints, tendons: names; amplitude: (joint, reference amplitude [rad]) pairs
    fit_columns: the identifier's (parameter, unit) and (fit group, unit) lists
    """

    joints: tuple[str, ...]
    tendons: tuple[str, ...]
    amplitude: tuple[tuple[str, float], ...]
    fit_parameters: tuple[Column, ...] = ()
    fit_groups: tuple[Column, ...] = ()

    @property
    def driven(self) -> str:
        """The joint with the largest reference amplitude."""
        return max(self.amplitude, key=lambda a: abs(a[1]))[0]

    @property
    def held(self) -> tuple[str, ...]:
        """Joints whose reference is zero."""
        moving = {j for j, a in self.amplitude if a != 0.0}
        return tuple(j for j in self.joints if j not in moving)


class Metric(ABC):
    """A recorded quantity: its columns and how a run's trace (and fit) gives them."""

    name: ClassVar[str]
    #: scenario kinds the metric applies to
    scenarios: ClassVar[tuple[str, ...]] = ("closed_loop", "identify")

    @abstractmethod
    def columns(self, ctx: RunContext) -> list[Column]:
        """(column name, SI unit) pairs, in order."""

    @abstractmethod
    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        """One value per column [its unit]."""


def _error(trace: Trace, j: str) -> np.ndarray:
    return np.asarray(trace[f"q_ref.{j}"]) - np.asarray(trace[f"pot.{j}"])


class RmsError(Metric):
    name = "rms_error"

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"rms_error.{j}", "rad") for j in ctx.joints]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        return [float(np.sqrt(np.mean(_error(trace, j) ** 2))) for j in ctx.joints]


class MaxError(Metric):
    name = "max_error"

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"max_error.{j}", "rad") for j in ctx.joints]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        return [float(np.max(np.abs(_error(trace, j)))) for j in ctx.joints]


class FinalError(Metric):
    name = "final_error"

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"final_error.{j}", "rad") for j in ctx.joints]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        return [float(abs(_error(trace, j)[-1])) for j in ctx.joints]


class Coupling(Metric):
    name = "coupling"

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"coupling.{j}", "rad/rad") for j in ctx.held]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        peak = float(np.max(np.abs(trace[f"pot.{ctx.driven}"])))
        out = []
        for j in ctx.held:
            held = float(np.max(np.abs(trace[f"pot.{j}"])))
            out.append(held / peak if peak > 0 else float("nan"))
        return out


class MaxVoltage(Metric):
    name = "max_voltage"

    def columns(self, ctx: RunContext) -> list[Column]:
        return [("max_voltage", "V")]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        return [float(max(np.max(np.abs(trace[f"u.{t}"])) for t in ctx.tendons))]


class _FitMetric(Metric):
    scenarios = ("identify",)
    prefix: ClassVar[str]

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"{self.prefix}.{n}", u) for n, u in ctx.fit_parameters]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        if fit is None:
            return [float("nan")] * len(ctx.fit_parameters)
        return [float(v) for v in getattr(fit, self.name)]


class EstimateMetric(_FitMetric):
    name = "estimate"
    prefix = "est"


class SigmaMetric(_FitMetric):
    name = "sigma"
    prefix = "sigma"


class NominalMetric(_FitMetric):
    name = "nominal"
    prefix = "nominal"


class FitRms(Metric):
    name = "fit_rms"
    scenarios = ("identify",)

    def columns(self, ctx: RunContext) -> list[Column]:
        return [(f"fit_rms.{g}", u) for g, u in ctx.fit_groups]

    def compute(self, ctx: RunContext, trace: Trace, fit: Estimate | None) -> list[float]:
        if fit is None:
            return [float("nan")] * len(ctx.fit_groups)
        return [float(v) for v in fit.fit_rms]


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        RmsError(),
        MaxError(),
        FinalError(),
        Coupling(),
        MaxVoltage(),
        EstimateMetric(),
        SigmaMetric(),
        NominalMetric(),
        FitRms(),
    )
}


def available_metrics(kind: str) -> list[str]:
    """Names of the metrics a scenario kind can record."""
    return [n for n, m in METRICS.items() if kind in m.scenarios]
