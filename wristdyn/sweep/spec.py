"""The sweep spec: a TOML file (read with :mod:`tomllib`) naming the rig, the scenario,
the parameters with their grids or distributions, the metrics, the seed and the chunking.

.. code-block:: toml

    [sweep]
    name = "wrist-slack"            # default: the file name
    rig = "spherical_wrist_3dof"    # a name from wristdyn.rigs.RIGS
    seed = 20240611                 # integer >= 0; every run's seed derives from it
    chunk_size = 8                  # runs per task (one compiled batch call)
    samples = 1                     # Monte-Carlo draws per grid point

    [scenario]
    kind = "closed_loop"            # or "identify" (simulate, then identify per run)
    controller = "cascade"          # or "observer"
    duration = { value = 2.0, unit = "s" }
    options = { method = "rk4", n_sub = 10, flags = ["-O3"] }

    [scenario.reference]
    kind = "sine"                   # or "step"
    unit = "deg"                    # unit of the amplitudes
    amplitude = { X = 45.0 }        # joint -> amplitude; other joints hold 0
    omega = { value = 2.0, unit = "rad/s" }

    [scenario.noise]                # measurement noise std per sensor (glob on outputs)
    pot = { value = 0.01, unit = "deg" }
    tach = { value = 0.5, unit = "rpm" }

    [scenario.identify]             # kind = "identify" only; see wristdyn.sweep.identify
    method = "joint_idim"

    [[parameter]]
    name = "slack"                  # column name in the results
    target = "tendon.*.slack"       # plant parameter (glob) or "rig.<field>" (rebuilds)
    unit = "mm"                     # must convert to the target's SI unit (m)
    values = [0.0, 0.05, 0.1]       # or linspace = {start, stop, num}, or distribution
    # distribution = { kind = "uniform", low = 0.0, high = 0.1 }
    # mode = "scale"                # multiply the nominal value (unit "1" or "%")

    [metrics]
    record = ["rms_error", "max_error", "coupling"]

Every number is converted to SI when the spec is read. Every problem raises
:class:`wristdyn.exceptions.SpecError` naming the field (``parameter 'slack'.unit``) and
the offending value, with the valid choices where there is a finite set.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import hashlib
import json
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wristdyn.exceptions import SpecError
from wristdyn.sweep.distributions import Distribution, distribution_from
from wristdyn.sweep.quantities import conversion, number, quantity

SCENARIO_KINDS = ("closed_loop", "identify")
CONTROLLERS = ("cascade", "observer")
REFERENCE_KINDS = ("step", "sine")
MODES = ("set", "scale")
#: columns every result row has; parameter names may not take them
RESERVED = ("run_index", "chunk", "grid_index", "replicate", "seed", "status")
#: plant parameters that may be negative (all others are physically >= 0)
_SIGNED = ("*.offset",)
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.+-]*$")
_TOP = {"sweep", "scenario", "parameter", "metrics"}


@dataclass(frozen=True)
class ParameterSpec:
    """One swept parameter.

    name: its column name; target: the plant parameter name or glob, or ``rig.<field>``
    targets: the plant parameter names it sets (empty for a rig field)
    unit: the spec's unit; si_unit: the target's SI unit; factor: SI per spec unit
    mode: ``"set"`` (value replaces) or ``"scale"`` (value multiplies the nominal) [1]
    grid: the grid values [si_unit] or None; distribution: the distribution or None
    """

    name: str
    target: str
    targets: tuple[str, ...]
    unit: str
    si_unit: str
    factor: float
    mode: str
    grid: tuple[float, ...] | None
    distribution: Distribution | None

    @property
    def build_time(self) -> bool:
        """True for a rig field: each value needs its own plant (and compiled library)."""
        return self.target.startswith("rig.")

    @property
    def rig_field(self) -> str:
        """The rig dataclass field a build-time parameter sets."""
        return self.target.removeprefix("rig.")


@dataclass(frozen=True)
class ReferenceSpec:
    """The reference: ``step`` (q_ref = A from t = 0) or ``sine`` (q_ref = A sin(ω t)).

    amplitude: (joint, A [rad]) pairs; omega: ω [rad/s] (sine only)
    """

    kind: str
    amplitude: tuple[tuple[str, float], ...]
    omega: float = 0.0


@dataclass(frozen=True)
class ScenarioSpec:
    """What one run does.

    kind: ``closed_loop`` or ``identify``; controller: ``cascade`` or ``observer``
    duration: run length [s]; reference: :class:`ReferenceSpec`
    noise: (output name, σ [output SI unit]) for every sensor channel with noise
    method, n_sub: integration scheme and substeps per tick (SimOptions)
    flags: compiler flags of the generated code (e.g. ``["-O1"]`` compiles the wrist's
        batch in ~7 s instead of ~16 s at -O3)
    identify: the identifier's options (``method`` and its own keys), identify only
    """

    kind: str
    controller: str
    duration: float
    reference: ReferenceSpec
    noise: tuple[tuple[str, float], ...]
    method: str
    n_sub: int | None
    flags: tuple[str, ...] = ("-O3",)
    identify: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated sweep spec (module docstring), all values in SI.

    name, rig, seed, chunk_size [runs], samples [draws per grid point]
    scenario: :class:`ScenarioSpec`; parameters: the swept :class:`ParameterSpec` s
    metrics: metric names to record; raw: the spec as read (for the manifest)
    """

    name: str
    rig: str
    seed: int
    chunk_size: int
    samples: int
    scenario: ScenarioSpec
    parameters: tuple[ParameterSpec, ...]
    metrics: tuple[str, ...]
    raw: Mapping[str, Any]

    @property
    def digest(self) -> str:
        """SHA-256 of the spec's canonical JSON: equal digests mean the same sweep."""
        text = json.dumps(self.raw, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a TOML sweep spec file; see :func:`spec_from_dict`.

    path: the .toml file. Raises :class:`SpecError` for unreadable TOML (with the
    parser's line and column) and for every malformed field.
    """
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text())
    except OSError as exc:
        raise SpecError(f"cannot read sweep spec {p}: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{p}: not valid TOML ({exc})") from exc
    return spec_from_dict(raw, default_name=p.stem)


def spec_from_dict(raw: Mapping[str, Any], default_name: str = "sweep") -> SweepSpec:
    """Validate a spec given as a mapping (the parsed TOML); returns a :class:`SweepSpec`.

    raw: the spec tables (module docstring); default_name: name when [sweep] has none
    Raises :class:`SpecError` naming the offending field.
    """
    from wristdyn.rigs import RIGS
    from wristdyn.sweep.metrics import available_metrics

    raw = _plain(raw)
    _keys(raw, _TOP, "spec", required=("sweep", "scenario", "metrics"))
    sw = _table(raw, "sweep", "sweep")
    _keys(sw, {"name", "rig", "seed", "chunk_size", "samples"}, "sweep", required=("rig", "seed"))
    name = sw.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise SpecError(f"sweep.name: expected a non-empty string, got {name!r}")
    rig = sw["rig"]
    if rig not in RIGS:
        raise SpecError(f"sweep.rig: unknown rig {rig!r}; known: {', '.join(RIGS)}")
    seed = _integer(sw["seed"], "sweep.seed", 0)
    chunk = _integer(sw.get("chunk_size", 8), "sweep.chunk_size", 1)
    samples = _integer(sw.get("samples", 1), "sweep.samples", 1)

    plant = _nominal_plant(rig)
    scenario = _scenario(_table(raw, "scenario", "scenario"), plant)
    params = _parameters(raw.get("parameter", []), plant, rig)
    metrics_t = _table(raw, "metrics", "metrics")
    _keys(metrics_t, {"record"}, "metrics", required=("record",))
    rec = metrics_t["record"]
    if not isinstance(rec, list) or not rec or not all(isinstance(m, str) for m in rec):
        raise SpecError(f"metrics.record: expected a non-empty list of metric names, got {rec!r}")
    known = available_metrics(scenario.kind)
    for i, m in enumerate(rec):
        if m not in known:
            raise SpecError(
                f"metrics.record[{i}]: unknown metric {m!r} for a {scenario.kind!r} scenario; "
                f"known: {', '.join(known)}"
            )
    if len(set(rec)) != len(rec):
        raise SpecError(f"metrics.record: metric named twice in {rec!r}")
    return SweepSpec(
        name=name,
        rig=rig,
        seed=seed,
        chunk_size=chunk,
        samples=samples,
        scenario=scenario,
        parameters=params,
        metrics=tuple(rec),
        raw=raw,
    )


# ------------------------------------------------------------------------------ parts


def _nominal_plant(rig: str) -> Any:
    from wristdyn.closed_loop import rig_plant

    return rig_plant(rig)


def _scenario(t: dict[str, Any], plant: Any) -> ScenarioSpec:
    from wristdyn.simulation import SCHEMES

    allowed = {"kind", "controller", "duration", "reference", "noise", "options", "identify"}
    _keys(t, allowed, "scenario", required=("kind", "duration", "reference"))
    kind = t["kind"]
    if kind not in SCENARIO_KINDS:
        raise SpecError(f"scenario.kind: unknown {kind!r}; known: {', '.join(SCENARIO_KINDS)}")
    ctl = t.get("controller", "cascade")
    if ctl not in CONTROLLERS:
        raise SpecError(f"scenario.controller: unknown {ctl!r}; known: {', '.join(CONTROLLERS)}")
    duration = quantity(t["duration"], "s", "scenario.duration")
    if not duration >= 2e-3:
        raise SpecError(f"scenario.duration: must be >= 2 ticks (2 ms), got {duration!r} s")
    ref = _reference(_table(t, "reference", "scenario.reference"), plant)
    noise = _noise(t.get("noise", {}), plant)
    opts = t.get("options", {})
    if not isinstance(opts, dict):
        raise SpecError(f"scenario.options: expected a table, got {opts!r}")
    _keys(opts, {"method", "n_sub", "flags"}, "scenario.options")
    method = opts.get("method", "rk4")
    if method not in SCHEMES:
        raise SpecError(f"scenario.options.method: unknown {method!r}; known: {', '.join(SCHEMES)}")
    n_sub = opts.get("n_sub")
    if n_sub is not None:
        n_sub = _integer(n_sub, "scenario.options.n_sub", 1)
    flags = opts.get("flags", ["-O3"])
    if not isinstance(flags, list) or not all(isinstance(f, str) for f in flags):
        raise SpecError(f"scenario.options.flags: expected a list of compiler flags, got {flags!r}")
    ident: tuple[tuple[str, Any], ...] = ()
    if kind == "identify":
        from wristdyn.sweep.identify import identifier_from

        it = t.get("identify", {"method": "joint_idim"})
        if not isinstance(it, dict):
            raise SpecError(f"scenario.identify: expected a table, got {it!r}")
        identifier_from(it, plant, "scenario.identify")  # validates
        ident = tuple(sorted(it.items()))
    elif "identify" in t:
        raise SpecError("scenario.identify: only for kind = 'identify'")
    return ScenarioSpec(kind, ctl, duration, ref, noise, method, n_sub, tuple(flags), ident)


def _reference(t: dict[str, Any], plant: Any) -> ReferenceSpec:
    _keys(t, {"kind", "unit", "amplitude", "omega"}, "scenario.reference", required=("kind",))
    kind = t["kind"]
    if kind not in REFERENCE_KINDS:
        raise SpecError(
            f"scenario.reference.kind: unknown {kind!r}; known: {', '.join(REFERENCE_KINDS)}"
        )
    factor = conversion(t.get("unit", "rad"), "rad", "scenario.reference.unit")
    amp = t.get("amplitude", {})
    if not isinstance(amp, dict) or not amp:
        raise SpecError(
            f"scenario.reference.amplitude: expected a table joint = amplitude, got {amp!r}; "
            f"joints: {', '.join(plant.joint_names)}"
        )
    pairs = []
    for j, a in amp.items():
        if j not in plant.joint_names:
            raise SpecError(
                f"scenario.reference.amplitude: unknown joint {j!r}; "
                f"joints: {', '.join(plant.joint_names)}"
            )
        pairs.append((j, number(a, f"scenario.reference.amplitude.{j}") * factor))
    omega = 0.0
    if kind == "sine":
        if "omega" not in t:
            raise SpecError("scenario.reference.omega: a sine reference needs omega [rad/s]")
        omega = quantity(t["omega"], "rad/s", "scenario.reference.omega")
        if not omega > 0:
            raise SpecError(f"scenario.reference.omega: must be > 0, got {omega!r} rad/s")
    elif "omega" in t:
        raise SpecError("scenario.reference.omega: only for kind = 'sine'")
    return ReferenceSpec(kind, tuple(pairs), omega)


def _noise(t: object, plant: Any) -> tuple[tuple[str, float], ...]:
    if not isinstance(t, dict):
        raise SpecError(f"scenario.noise: expected a table sensor = std, got {t!r}")
    outputs = _outputs(plant)
    sigma: dict[str, float] = {}
    for pattern, value in t.items():
        where = f"scenario.noise.{pattern}"
        glob = pattern if any(c in pattern for c in "*?[.") else f"{pattern}.*"
        hit = [n for n in outputs if fnmatch.fnmatchcase(n, glob)]
        if not hit:
            raise SpecError(f"{where}: matches no sensor; sensors: {', '.join(outputs)}")
        units = {outputs[n] for n in hit}
        if len(units) != 1:
            raise SpecError(f"{where}: matches sensors of different units {sorted(units)}")
        s = quantity(value, units.pop(), where)
        if s < 0:
            raise SpecError(f"{where}: a standard deviation must be >= 0, got {s!r}")
        for n in hit:
            sigma[n] = s
    return tuple((n, sigma[n]) for n in outputs if n in sigma)


def _outputs(plant: Any) -> dict[str, str]:
    """The sensed plant's outputs (name -> SI unit), as :func:`sensed_plant` lays them."""
    out = {f"pot.{j}": "rad" for j in plant.joint_names}
    out.update({f"tach.{t}": "rad/s" for t in plant.tendon_names})
    return out


def _parameters(items: object, plant: Any, rig: str) -> tuple[ParameterSpec, ...]:
    if not isinstance(items, list):
        raise SpecError(f"parameter: expected an array of tables [[parameter]], got {items!r}")
    out: list[ParameterSpec] = []
    seen_targets: dict[str, str] = {}
    for i, t in enumerate(items):
        if not isinstance(t, dict):
            raise SpecError(f"parameter[{i}]: expected a table, got {t!r}")
        name = t.get("name")
        where = f"parameter[{i}]" if not isinstance(name, str) else f"parameter {name!r}"
        p = _parameter(t, where, plant, rig)
        if p.name in RESERVED or any(q.name == p.name for q in out):
            raise SpecError(f"{where}.name: {p.name!r} is reserved or used twice")
        for tg in p.targets or (p.target,):
            if tg in seen_targets:
                raise SpecError(
                    f"{where}.target: {tg!r} is already set by parameter {seen_targets[tg]!r}"
                )
            seen_targets[tg] = p.name
        out.append(p)
    return tuple(out)


def _parameter(t: dict[str, Any], where: str, plant: Any, rig: str) -> ParameterSpec:
    allowed = {"name", "target", "unit", "mode", "values", "linspace", "distribution"}
    _keys(t, allowed, where, required=("name", "target"))
    name = t["name"]
    if not isinstance(name, str) or not _NAME.match(name):
        raise SpecError(f"{where}.name: expected an identifier-like string, got {name!r}")
    target = t["target"]
    if not isinstance(target, str) or not target:
        raise SpecError(f"{where}.target: expected a parameter name, got {target!r}")
    mode = t.get("mode", "set")
    if mode not in MODES:
        raise SpecError(f"{where}.mode: unknown {mode!r}; known: {', '.join(MODES)}")
    if target.startswith("rig."):
        targets: tuple[str, ...] = ()
        si = _rig_field_unit(rig, target.removeprefix("rig."), f"{where}.target")
        signed = False
    else:
        pv = plant.parameters()
        targets = tuple(n for n in pv.names if fnmatch.fnmatchcase(n, target))
        if not targets:
            raise SpecError(
                f"{where}.target: unknown parameter {target!r} of rig {rig!r}; "
                f"known: {', '.join(pv.names)} (globs like 'tendon.*.slack' allowed), "
                "or rig.<field>"
            )
        units = {pv.unit(n) for n in targets}
        if len(units) != 1:
            raise SpecError(f"{where}.target: {target!r} matches parameters of units {units}")
        si = units.pop()
        signed = all(any(fnmatch.fnmatchcase(n, s) for s in _SIGNED) for n in targets)
    if mode == "scale":
        si_used = "1"
        if targets == ():
            raise SpecError(f"{where}.mode: 'scale' applies to plant parameters, not {target!r}")
    else:
        si_used = si
    unit = t.get("unit", si_used)
    factor = conversion(unit, si_used, f"{where}.unit")
    forms = [k for k in ("values", "linspace", "distribution") if k in t]
    if len(forms) != 1:
        raise SpecError(
            f"{where}: give exactly one of values, linspace, distribution (got {forms or 'none'})"
        )
    grid: tuple[float, ...] | None = None
    dist: Distribution | None = None
    if "values" in t:
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            raise SpecError(f"{where}.values: empty grid; give a non-empty list, got {vals!r}")
        grid = tuple(number(v, f"{where}.values[{k}]") * factor for k, v in enumerate(vals))
    elif "linspace" in t:
        ls = t["linspace"]
        if not isinstance(ls, dict):
            raise SpecError(f"{where}.linspace: expected {{start, stop, num}}, got {ls!r}")
        _keys(ls, {"start", "stop", "num"}, f"{where}.linspace", required=("start", "stop", "num"))
        num = _integer(ls["num"], f"{where}.linspace.num", 1)
        a = number(ls["start"], f"{where}.linspace.start") * factor
        b = number(ls["stop"], f"{where}.linspace.stop") * factor
        grid = tuple(float(v) for v in np.linspace(a, b, num))
    else:
        if target.startswith("rig."):
            raise SpecError(
                f"{where}.distribution: {target!r} is fixed when the plant is built, so a "
                "distribution would need one plant per run; give a grid (values/linspace)"
            )
        dist = distribution_from(t["distribution"], factor, f"{where}.distribution")
    if not signed:
        lo = min(grid) if grid is not None else dist.support()[0]  # type: ignore[union-attr]
        if lo < 0:
            what = "grid value" if grid is not None else "distribution reaches"
            raise SpecError(
                f"{where}: {what} {lo / factor:g} {unit} < 0, but {target!r} must be >= 0 "
                "(truncate a normal with low = 0, or use lognormal/loguniform)"
            )
    return ParameterSpec(name, target, targets, str(unit), si, factor, mode, grid, dist)


def _rig_field_unit(rig: str, field: str, where: str) -> str:
    from wristdyn.rigs import get_rig

    params = get_rig(rig)
    fields = {
        f.name: f
        for f in dataclasses.fields(params)
        if isinstance(getattr(params, f.name), float) and f.metadata.get("unit")
    }
    if field not in fields:
        raise SpecError(
            f"{where}: unknown scalar field {field!r} of rig {rig!r}; known: rig."
            + ", rig.".join(fields)
        )
    return str(fields[field].metadata["unit"])


# ------------------------------------------------------------------------------ helpers


def _plain(raw: Mapping[str, Any]) -> dict[str, Any]:
    """A JSON-able deep copy of the spec (rejects TOML dates, which no field takes)."""
    try:
        return dict(json.loads(json.dumps(raw)))
    except (TypeError, ValueError) as exc:
        raise SpecError(f"spec: holds a value that is not plain data ({exc})") from exc


def _table(t: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    v = t.get(key)
    if not isinstance(v, dict):
        raise SpecError(f"{where}: expected a table [{where}], got {v!r}")
    return v


def _keys(
    t: Mapping[str, Any], allowed: set[str], where: str, required: tuple[str, ...] = ()
) -> None:
    unknown = sorted(set(t) - allowed)
    if unknown:
        raise SpecError(f"{where}: unknown keys {unknown}; allowed: {sorted(allowed)}")
    missing = [k for k in required if k not in t]
    if missing:
        raise SpecError(f"{where}: missing {missing}")


def _integer(v: object, where: str, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise SpecError(f"{where}: expected an integer, got {v!r}")
    if v < minimum:
        raise SpecError(f"{where}: must be >= {minimum}, got {v!r}")
    return int(v)


def parameter_names(spec: SweepSpec) -> list[str]:
    """The swept parameters' column names, in spec order."""
    return [p.name for p in spec.parameters]


__all__ = [
    "ParameterSpec",
    "ReferenceSpec",
    "ScenarioSpec",
    "SweepSpec",
    "load_spec",
    "spec_from_dict",
]
