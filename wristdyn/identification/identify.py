"""The identification entry point: one call from a trace (file or object) to a result, and
the atomic writing of a result folder.

>>> result = identify("run1.csv", method="closed-loop", model="drive",
...                   channels={"time": "t", "position": "q", "input": "u", "reference": "r"},
...                   units={"position": "deg"}, controller=controller_from_toml("ctl.toml"))
>>> write_results(result, "results/run1")      # identification.json + figures, atomically

Errors: a bad trace (NaN, non-increasing time, irregular sampling, a missing channel, a
wrong unit) raises :class:`~wristdyn.exceptions.TraceError`; a bad option
:class:`~wristdyn.exceptions.SpecError`; a fit that does not converge
:class:`~wristdyn.exceptions.ConvergenceError` with the solver status. Nothing is written
before the fit has succeeded, and :func:`write_results` replaces the files of an earlier
result only once every new file is complete.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from wristdyn.exceptions import SpecError
from wristdyn.identification.closed_loop import fit_closed_loop
from wristdyn.identification.controller import CascadeController
from wristdyn.identification.idim import fit_idim
from wristdyn.identification.models import IdentificationModel, make_model
from wristdyn.identification.output_error import fit_output_error
from wristdyn.identification.result import IdentificationResult
from wristdyn.trace import Trace, load_trace
from wristdyn.urdf_writer import write_atomic

#: identification methods by name
METHODS = ("idim-ls", "output-error", "closed-loop")

#: file name of the result summary in a result folder
RESULT_FILE = "identification.json"


def _as_trace(
    trace: Trace | str | os.PathLike[str],
    channels: Mapping[str, str | Sequence[str]] | None,
    scales: Mapping[str, float | str] | None,
    units: Mapping[str, str] | None,
) -> Trace:
    if isinstance(trace, Trace):
        return trace
    return load_trace(trace, channels, scales=scales, units=units)


def identify(
    trace: Trace | str | os.PathLike[str],
    *,
    method: str,
    model: IdentificationModel | str = "drive",
    friction: str = "coulomb-viscous",
    controller: CascadeController | None = None,
    validate: Trace | str | os.PathLike[str] | None = None,
    channels: Mapping[str, str | Sequence[str]] | None = None,
    scales: Mapping[str, float | str] | None = None,
    units: Mapping[str, str] | None = None,
    free: Sequence[str] | None = None,
    initial: Mapping[str, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    model_options: Mapping[str, Any] | None = None,
    options: Mapping[str, Any] | None = None,
    progress: TextIO | None = None,
) -> IdentificationResult:
    """Identify a model from a trace.

    trace: a :class:`Trace` or a file (.csv, .mat, .parquet) read by
        :func:`~wristdyn.trace.load_trace` with ``channels``, ``scales``, ``units``
    method: ``"idim-ls"``, ``"output-error"`` or ``"closed-loop"``
    model: an :class:`IdentificationModel` or a name for :func:`make_model`
        (``"drive"``, ``"prismatic-drive"``, a rig name)
    friction: friction variant of a drive model named by string
    controller: the controller of a closed-loop trace (required for ``"closed-loop"``)
    validate: a second trace (or file, read with the same channel map) for cross-validation
    free, initial, fixed: fitted names, start values and held values [SI]
    model_options: extra arguments of :func:`make_model` (``inertia`` [kg m² or kg],
        ``eps`` [rad/s or m/s], friction values) when ``model`` is a name
    options: method-specific keyword arguments (e.g. ``position_cutoff`` [Hz],
        ``decimation`` for IDIM; ``interval``, ``max_iter`` for output-error)
    progress: stream for iteration lines (None: silent)
    Returns the :class:`IdentificationResult` (units SI).
    """
    if method not in METHODS:
        raise SpecError(f"unknown method {method!r}; choices: {', '.join(METHODS)}")
    tr = _as_trace(trace, channels, scales, units)
    val = None if validate is None else _as_trace(validate, channels, scales, units)
    mdl = (
        model
        if isinstance(model, IdentificationModel)
        else make_model(model, friction, **dict(model_options or {}))
    )
    opts = dict(options or {})
    common: dict[str, Any] = {"free": free, "initial": initial, "fixed": fixed, "validate": val}
    try:
        if method == "idim-ls":
            result = fit_idim(tr, mdl, progress=progress, **common, **opts)
        elif method == "output-error":
            result = fit_output_error(tr, mdl, progress=progress, **common, **opts)
        else:
            if controller is None:
                raise SpecError(
                    "method 'closed-loop' needs the controller the trace was recorded under "
                    "(controller=..., CLI --controller FILE.toml or the inline gain options)"
                )
            result = fit_closed_loop(tr, mdl, controller, progress=progress, **common, **opts)
    except TypeError as exc:
        if "unexpected keyword" in str(exc):
            raise SpecError(f"method {method!r}: {exc}") from None
        raise
    return result


def write_results(
    result: IdentificationResult,
    out_dir: str | os.PathLike[str],
    *,
    figures: bool = True,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``identification.json`` (and ``fit.png``, ``validation.png``) into out_dir.

    All files are first written into a temporary folder next to out_dir, then moved into
    out_dir one by one with ``os.replace`` (figures first, the JSON last), so a failure at
    any point leaves the earlier result files intact and no half-written file behind.
    extra: additional top-level JSON entries (e.g. the command line)
    Returns the path of the JSON file.
    """
    import json

    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        names: list[str] = []
        data = result.to_dict()
        if figures:
            from wristdyn.identification.plots import comparison_figure

            if result.fit is not None:
                comparison_figure(
                    result.fit,
                    f"{result.method} {result.model}: fit ({result.fit.source})",
                    tmp / "fit.png",
                )
                names.append("fit.png")
            if result.validation is not None:
                comparison_figure(
                    result.validation,
                    f"{result.method} {result.model}: validation ({result.validation.source})",
                    tmp / "validation.png",
                )
                names.append("validation.png")
        data["figures"] = names
        if extra:
            data.update(dict(extra))
        write_atomic(tmp / RESULT_FILE, json.dumps(data, indent=2) + "\n")
        out.mkdir(parents=True, exist_ok=True)
        for n in [*names, RESULT_FILE]:
            os.replace(tmp / n, out / n)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out / RESULT_FILE
