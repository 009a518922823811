"""Tension laws of one tendon: an elastic cable with slack, and the cable with a TSAS.

Stretch e [m] and stretch rate ė [m/s] come from the coupling algebra
(:mod:`wristdyn.tendon.coupling`). A tendon pulls, never pushes (T ≥ 0).

Cable with slack (:class:`TendonParams`), exact law (simulation):

    T(e, ė) = max(0, k (e − s) + c ė)   if e > s
    T(e, ė) = 0                         if e ≤ s      (slack deadband, exactly zero)

k [N/m] = EA/L, c [N s/m] material damping, s [m] slack (backlash, s ≥ 0). Inside the
deadband the joint and the motor move freely against each other; beyond it the tension
rises with slope k. Damping can never make the tension negative: a tendon that
shortens fast while taut goes to T = 0 (it cannot push), it does not pull back. The
damping term jumps in when the tendon snaps taut with ė > 0 (an impact).

Stored energy, consistent with the exact law (∂V/∂e = T(e, 0)):

    V(e) = ½ k max(0, e − s)²                                     [J]

and the dissipated power T ė − dV/dt is c ė² while taut and unclipped, −k (e − s) ė ≥ 0
while clipped, 0 when slack: never negative.

Smooth law (gradient-based fitting), width w [m] (force width k w [N]):

    T_w(e, ė) = σ((e − s)/w) · k w · softplus((k (e − s) + c ė)/(k w))

with σ the logistic function. For |e − s| ≥ n w and |k (e − s) + c ė| ≥ n k w it differs
from the exact law by at most (|k (e − s) + c ė| + 2 k w) e^(−n); it is never negative.

Both laws use the same code on numpy floats/arrays and on CasADi SX/MX
(:mod:`wristdyn.symbolic`).

Cable with a tendon slack absorbing system (:class:`TSASTendon`, thesis 3.7): see its
docstring.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive, sourced
from wristdyn.symbolic import entries, ops, sigmoid, softplus, vertcat

_A = "assumption"

#: effective Young's modulus of a braided Dyneema (UHMWPE) line on its nominal circular
#: cross-section [Pa] — assumption: fibre modulus ≈ 110 GPa × ≈ 0.6 fill × braid-angle
#: loss; measure with a pull test before trusting it.
DYNEEMA_BRAID_MODULUS = 40e9

#: effective Young's modulus of a 7×19 stainless steel wire rope on its nominal circular
#: cross-section [Pa] — assumption: ≈ 100 GPa on the metallic area × ≈ 0.55 metallic fill.
STEEL_7X19_MODULUS = 55e9


class TensionLaw(ABC):
    """Base of tendon tension laws T(e, ė) ≥ 0 with a stored energy V(e)."""

    @abstractmethod
    def tension(self, e: Any, e_dot: Any = 0.0) -> Any:
        """Exact tension [N] from stretch e [m] and stretch rate e_dot [m/s]."""

    @abstractmethod
    def tension_smooth(self, e: Any, e_dot: Any = 0.0, width: float | None = None) -> Any:
        """Smooth tension [N] for fitting; width [m] (None: the law's own)."""

    @abstractmethod
    def energy(self, e: Any) -> Any:
        """Stored elastic energy V(e) [J] with ∂V/∂e = tension(e, 0)."""

    @abstractmethod
    def stiffness(self, e: Any) -> Any:
        """Local stiffness ∂T/∂e at ė = 0 [N/m] (piecewise constant, exact law)."""

    @abstractmethod
    def stretch_offset(self) -> float:
        """The offset e0 [m] of this tendon in e = R q − r_m θ_m − e0."""


@dataclass(frozen=True)
class TendonParams(TensionLaw):
    """An elastic, damped, tension-only cable with a slack deadband.

    k: axial stiffness EA/L [N/m], > 0
    c: damping [N s/m], ≥ 0
    s: slack (backlash deadband) [m], ≥ 0
    e0: stretch offset [m] in e = R q − r_m θ_m − e0; the home stretch is −e0, so
        e0 < −s pretensions the tendon at home (:meth:`with_pretension`)
    width: width of the smooth law [m], > 0

    Laws: see :mod:`wristdyn.tendon.tendon`.
    """

    k: float = sourced(
        2.6e4, "N/m", f"{_A}: braided Dyneema d 0.5 mm, E_eff 40 GPa, free length 0.3 m, EA/L"
    )
    c: float = sourced(20.0, "N s/m", f"{_A}: loss factor 0.05 at 10 Hz, c = 0.05 k/(2 pi 10)")
    s: float = sourced(
        0.0, "m", f"{_A}: both ends anchored on pulleys (thesis 3.7); residual slack not given"
    )
    e0: float = sourced(0.0, "m", f"{_A}: no pretension until set by with_pretension")
    width: float = sourced(1e-5, "m", f"{_A}: smooth-law width, 10 um, << typical stretch")

    def __post_init__(self) -> None:
        require_positive("TendonParams", k=self.k, width=self.width)
        require_nonnegative("TendonParams", c=self.c, s=self.s)
        if not math.isfinite(self.e0):
            raise ParameterError(f"TendonParams: e0 must be finite, got {self.e0!r}")

    @classmethod
    def from_cable(
        cls,
        youngs_modulus: float,
        diameter: float,
        free_length: float,
        c: float = 0.0,
        s: float = 0.0,
        e0: float = 0.0,
        width: float = 1e-5,
    ) -> TendonParams:
        """A cable of circular nominal section: k = E π d²/4 / L.

        youngs_modulus: effective modulus E on the nominal section [Pa] (e.g.
            :data:`DYNEEMA_BRAID_MODULUS`, :data:`STEEL_7X19_MODULUS`)
        diameter: nominal cable diameter d [m]
        free_length: free (unsupported, stretching) length L between anchors [m]
        c: damping [N s/m]; s: slack [m]; e0: stretch offset [m]; width: smooth width [m]
        """
        require_positive(
            "TendonParams.from_cable",
            youngs_modulus=youngs_modulus,
            diameter=diameter,
            free_length=free_length,
        )
        k = youngs_modulus * math.pi * diameter**2 / 4.0 / free_length
        return cls(k=k, c=c, s=s, e0=e0, width=width)

    def with_pretension(self, tension: float) -> TendonParams:
        """A copy whose static tension at home (e = −e0, ė = 0) is ``tension`` [N].

        Sets e0 = −(s + T0/k). tension: home pretension T0 [N], ≥ 0.
        """
        require_nonnegative("TendonParams.with_pretension", tension=tension)
        return dataclasses.replace(self, e0=-(self.s + tension / self.k))

    def with_pretension_stretch(self, tension: float) -> TendonParams:
        """A copy pretensioned by the stretch T0/k, ignoring slack: e0 = −T0/k.

        The home tension is then k·max(0, T0/k − s): slack eats into the pretension, as a
        rig's lost tendon length does (whereas :meth:`with_pretension` takes the slack up
        and always gives T0). tension: pretension T0 of the bare cable [N], ≥ 0.
        """
        require_nonnegative("TendonParams.with_pretension_stretch", tension=tension)
        return dataclasses.replace(self, e0=-tension / self.k)

    def stretch_offset(self) -> float:
        """The offset e0 [m]."""
        return self.e0

    def tension(self, e: Any, e_dot: Any = 0.0) -> Any:
        """Exact law T = max(0, k (e − s) + c ė) if e > s, else 0.

        e: stretch [m]; e_dot: stretch rate [m/s] (numpy or CasADi)
        Returns T [N].
        """
        o = ops(e, e_dot)
        d = e - self.s
        return o.where(d > 0, o.fmax(self.k * d + self.c * e_dot, 0.0), 0.0)

    def tension_smooth(self, e: Any, e_dot: Any = 0.0, width: float | None = None) -> Any:
        """Smooth law T_w = σ((e − s)/w) · k w · softplus((k (e − s) + c ė)/(k w)).

        e: stretch [m]; e_dot: stretch rate [m/s]; width: w [m] (None: ``self.width``)
        Returns T_w [N] > 0.
        """
        w = self.width if width is None else width
        require_positive("TendonParams.tension_smooth", width=w)
        d = e - self.s
        wf = self.k * w
        return sigmoid(d / w) * wf * softplus((self.k * d + self.c * e_dot) / wf)

    def energy(self, e: Any) -> Any:
        """V(e) = ½ k max(0, e − s)² [J]. e: stretch [m]."""
        o = ops(e)
        d = o.fmax(e - self.s, 0.0)
        return 0.5 * self.k * d * d

    def stiffness(self, e: Any) -> Any:
        """∂T/∂e at ė = 0: k if e > s else 0 [N/m]. e: stretch [m]."""
        o = ops(e)
        return o.where(e - self.s > 0, self.k, 0.0)


@dataclass(frozen=True)
class TSASTendon(TensionLaw):
    """A cable in series with a spring tendon-slack absorber (TSAS, thesis 3.7).

    The absorber is a spring-loaded idler that deflects the tendon and so takes up
    u ∈ [0, u_max] of its path length. Referred to the tendon (u = g·x for a spring
    travel x, g ≈ 2 for a 180° wrap), it is a spring of stiffness k_s = k_spring/g²
    with preload F_p = F_p,spring/g against its extension stop (u = u_max) and a rigid
    stop at u = 0. It is massless (quasi-static): its force equals the tendon tension.

    With x = e − s (stretch beyond the cable's slack) the cable stretch is x + u, and
    the absorber sits where its force balances the cable:

        A (absorber on its extension stop, T ≤ F_p):  T = k (x + u_max), u = u_max
        B (absorber moving):   T = (F_p + k_s (u_max + x)) k/(k + k_s)  (series slope)
        C (absorber on its rigid stop, T ≥ F_p + k_s u_max):  T = k x,  u = 0

    i.e. T_el(x) = max(0, max(k x, min(k (x + u_max), L_B(x)))), continuous and
    piecewise linear: zero for x ≤ −u_max (the absorber has used up its travel), so the
    deadband shrinks from s to s − u_max, and soft (series stiffness) over the absorber
    travel. Stored energy (cable + absorber spring, zero with the absorber on its
    extension stop and the cable slack):

        V(x) = ½ k max(0, x + u)² + F_p (u_max − u) + ½ k_s (u_max − u)²,
        u = clip(T_el/k − x, 0, u_max),

    which the absorber's position minimises, so ∂V/∂e = T_el. The cable's damping acts
    in parallel while the combination is taut (x > −u_max):
    T = max(0, T_el + c ė), the same clipping as :class:`TendonParams`; the absorber
    itself is undamped.

    tendon: the cable (k, c, s, e0, width)
    k_s: absorber stiffness referred to the tendon path [N/m], > 0
    preload: absorber preload F_p referred to the tendon [N], ≥ 0
    take_up: path length u_max the absorber can take up [m], ≥ 0 (0: bare cable)
    """

    tendon: TendonParams = dataclasses.field(default_factory=TendonParams)
    k_s: float = sourced(
        500.0, "N/m", f"{_A}: 2 kN/m frame spring deflecting the tendon, path gain 2 (thesis 3.7)"
    )
    preload: float = sourced(1.0, "N", f"{_A}: 2 N spring preload at the arm, path gain 2")
    take_up: float = sourced(0.005, "m", f"{_A}: 2.5 mm spring travel, path gain 2")

    def __post_init__(self) -> None:
        require_positive("TSASTendon", k_s=self.k_s)
        require_nonnegative("TSASTendon", preload=self.preload, take_up=self.take_up)

    def stretch_offset(self) -> float:
        """The cable's offset e0 [m]."""
        return self.tendon.e0

    def _lines(self, x: Any) -> tuple[Any, Any, Any]:
        k, ks, um, fp = self.tendon.k, self.k_s, self.take_up, self.preload
        line_a = k * (x + um)
        line_b = (fp + ks * (um + x)) * (k / (k + ks))
        line_c = k * x
        return line_a, line_b, line_c

    def elastic_tension(self, e: Any) -> Any:
        """T_el(e) [N], the quasi-static tension of the series combination. e: [m]."""
        o = ops(e)
        x = e - self.tendon.s
        a, b, c = self._lines(x)
        return o.fmax(0.0, o.fmax(c, o.fmin(a, b)))

    def tension(self, e: Any, e_dot: Any = 0.0) -> Any:
        """Exact law T = max(0, T_el(e) + c ė) if e − s > −u_max, else 0.

        e: stretch [m]; e_dot: stretch rate [m/s]. Returns T [N].
        """
        o = ops(e, e_dot)
        x = e - self.tendon.s
        a, b, c = self._lines(x)
        t_el = o.fmax(0.0, o.fmax(c, o.fmin(a, b)))
        return o.where(x + self.take_up > 0, o.fmax(t_el + self.tendon.c * e_dot, 0.0), 0.0)

    def tension_smooth(self, e: Any, e_dot: Any = 0.0, width: float | None = None) -> Any:
        """Smooth law: the max/min of the exact law replaced by softplus blends.

        With force width w_F = k w: smax(a, b) = b + w_F softplus((a − b)/w_F),
        smin(a, b) = −smax(−a, −b), and
        T_w = σ((x + u_max)/w) · w_F softplus((smax(k x, smin(L_A, L_B)) + c ė)/w_F).
        e: stretch [m]; e_dot: stretch rate [m/s]; width: w [m] (None: cable's width)
        Returns T_w [N] > 0. Where x is n widths w from every kink (x = −u_max,
        F_p/k − u_max, (F_p + k_s u_max)/k) and T is 0 or ≥ n w_F, |T_w − T| is of the
        order (T + w_F) e^(−n); near a kink the two differ by up to ≈ w_F.
        """
        w = self.tendon.width if width is None else width
        require_positive("TSASTendon.tension_smooth", width=w)
        wf = self.tendon.k * w
        x = e - self.tendon.s
        a, b, c = self._lines(x)

        def smax(p: Any, q: Any) -> Any:
            return q + wf * softplus((p - q) / wf)

        inner = smax(c, -smax(-a, -b))
        gate = sigmoid((x + self.take_up) / w)
        return gate * wf * softplus((inner + self.tendon.c * e_dot) / wf)

    def absorber_take_up(self, e: Any) -> Any:
        """Path length u [m] the absorber takes up at stretch e [m] (quasi-static)."""
        o = ops(e)
        x = e - self.tendon.s
        t_el = self.elastic_tension(e)
        return o.fmin(o.fmax(t_el / self.tendon.k - x, 0.0), self.take_up)

    def energy(self, e: Any) -> Any:
        """V(e) [J], cable plus absorber spring, see the class docstring. e: [m]."""
        o = ops(e)
        x = e - self.tendon.s
        u = self.absorber_take_up(e)
        cable = o.fmax(x + u, 0.0)
        comp = self.take_up - u
        return (
            0.5 * self.tendon.k * cable * cable + self.preload * comp + 0.5 * self.k_s * comp * comp
        )

    def stiffness(self, e: Any) -> Any:
        """∂T_el/∂e [N/m]: 0 slack, k in A and C, k k_s/(k + k_s) in B. e: [m]."""
        o = ops(e)
        k = self.tendon.k
        x = e - self.tendon.s
        a, b, c = self._lines(x)
        series = k * self.k_s / (k + self.k_s)
        in_b = (b < a) * (b > c)
        return o.where(x + self.take_up > 0, o.where(in_b, series, k), 0.0)


def tensions(laws: Sequence[TensionLaw], e: Any, e_dot: Any = None, smooth: bool = False) -> Any:
    """Tension of every tendon, T_i = laws[i].tension(e_i, ė_i).

    laws: one law per tendon
    e: stretches [m], shape (m,) or CasADi m×1
    e_dot: stretch rates [m/s] (None: zero)
    smooth: use the smooth laws
    Returns T [N], shape (m,) or CasADi m×1.
    """
    m = len(laws)
    e_i = entries(e, m, what="e")
    ed_i = [0.0] * m if e_dot is None else entries(e_dot, m, what="e_dot")
    f = [(law.tension_smooth if smooth else law.tension) for law in laws]
    return vertcat(*[f[i](e_i[i], ed_i[i]) for i in range(m)])


def total_energy(laws: Sequence[TensionLaw], e: Any) -> Any:
    """Σ_i V_i(e_i) [J] over the tendons. e: stretches [m], shape (m,) or CasADi m×1."""
    total: Any = 0.0
    for i, law in enumerate(laws):
        total = total + law.energy(e[i])
    return total


def offsets(laws: Sequence[TensionLaw]) -> np.ndarray:
    """The stretch offsets e0 [m] of the tendons, shape (m,)."""
    return np.array([law.stretch_offset() for law in laws], dtype=float)
