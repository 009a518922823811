"""Studies: registry, atomic result folders and the thesis-vs-wristdyn table.

A study is a module ``studies/<name>.py`` with a function ``run(out: Path, short: bool)
-> dict`` that writes its figures and tables into ``out`` (a fresh, empty folder) and
returns its metrics. :func:`run_study` gives it a temporary folder next to the final
one and renames it into place only when the study returns, so a failed or interrupted
study leaves the previous results intact. Every study writes ``metrics.json`` and
``summary.md`` (a table ``metric | thesis | wristdyn | note``) through :class:`Report`.

Plots and viewers stay off in CI: matplotlib runs on the Agg backend.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from wristdyn.exceptions import UnknownNameError, WristdynError

#: folder of the study scripts (next to the package in a checkout)
STUDY_DIR = Path(__file__).resolve().parent.parent / "studies"


def available_studies() -> list[str]:
    """Names of the studies in :data:`STUDY_DIR`, in run order (file name order)."""
    if not STUDY_DIR.is_dir():
        return []
    return sorted(p.stem for p in STUDY_DIR.glob("*.py") if not p.stem.startswith("_"))


def load_study(name: str) -> ModuleType:
    """Import ``studies/<name>.py``; raises :class:`UnknownNameError` listing the studies."""
    path = STUDY_DIR / f"{name}.py"
    if not path.is_file():
        raise UnknownNameError(
            f"unknown study {name!r}; known studies: {', '.join(available_studies()) or 'none'}"
        )
    spec = importlib.util.spec_from_file_location(f"wristdyn_study_{name}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    if not callable(getattr(module, "run", None)):
        raise WristdynError(f"study {path} has no run(out, short) function")
    return module


def run_study(
    name: str, out: Path, short: bool = False, log: Callable[[str], None] = print
) -> dict[str, Any]:
    """Run one study into ``out/<name>`` atomically; returns its metrics.

    name: study name; out: results folder [path]; short: CI mode (fewer, shorter runs)
    log: progress sink (one line per step)
    """
    import matplotlib

    matplotlib.use("Agg")
    module = load_study(name)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    final = out / name
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=out))
    t0 = time.perf_counter()
    log(f"[{name}] running{' (short)' if short else ''} …")
    try:
        metrics = module.run(tmp, short)
        if not (tmp / "metrics.json").exists():
            raise WristdynError(f"study {name!r} wrote no metrics.json")
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if final.exists():
        old = out / f".{name}.old.{os.getpid()}"
        os.replace(final, old)
    os.replace(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    log(f"[{name}] done in {time.perf_counter() - t0:.1f} s → {final}")
    return dict(metrics)


def study_main(file: str, doc: str | None = None) -> None:
    """Command line of one study script: ``python studies/<name>.py [--out DIR] [--short]``.

    file: the script's ``__file__``; doc: its docstring (the --help text)
    """
    import argparse

    ap = argparse.ArgumentParser(description=(doc or "").split("\n")[0])
    ap.add_argument("--out", default="results", help="results folder (default: results)")
    ap.add_argument("--short", action="store_true", help="CI mode: fewer, shorter runs")
    args = ap.parse_args()
    run_study(Path(file).stem, Path(args.out), args.short)


def save_figure(fig: Any, path: Path, dpi: int = 120) -> None:
    """Lay out a matplotlib figure tightly, write it to ``path`` (format from the suffix)
    at ``dpi`` [dots per inch] and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


@dataclass
class Report:
    """Collects a study's metrics and its ``metric | thesis | wristdyn | note`` rows.

    title: heading of summary.md
    """

    title: str
    rows: list[tuple[str, str, str, str]] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)
    text: list[str] = field(default_factory=list)

    def add(
        self,
        key: str,
        value: Any,
        thesis: Any = None,
        note: str = "",
        label: str | None = None,
        fmt: str = ".4g",
    ) -> None:
        """Record a metric and a table row.

        key: metric name in metrics.json; value: wristdyn's value; thesis: the thesis's
        value (None: not given); note: unit, source or the explanation of a difference;
        label: row label (default key); fmt: number format
        """
        self.metrics[key] = _jsonable(value)
        if thesis is not None:
            self.metrics[f"{key}__thesis"] = _jsonable(thesis)
        self.rows.append((label or key, _fmt(thesis, fmt), _fmt(value, fmt), note))

    def add_reference_rows(self, prefix: str) -> int:
        """Add the rows of :func:`wristdyn.control.reference_values.reference_rows` whose
        name starts with ``prefix`` (e.g. ``"ch2"``) as metrics ``ref_01``, ``ref_02``, …
        (thesis value, recomputed value, unit; source; note). Returns how many."""
        from wristdyn.control.reference_values import reference_rows

        n_ref = 0
        for row in reference_rows():
            if not row.name.startswith(prefix):
                continue
            n_ref += 1
            self.add(
                f"ref_{n_ref:02d}",
                row.recomputed,
                row.thesis,
                f"{row.unit}; {row.source}; {row.note}".rstrip("; ").replace("|", "\\|"),
                label=row.name,
            )
        return n_ref

    def paragraph(self, text: str) -> None:
        """A paragraph of summary.md after the table (findings, inconsistencies)."""
        self.text.append(text)

    def markdown(self) -> str:
        """summary.md text."""
        lines = [
            f"# {self.title}",
            "",
            "| metric | thesis | wristdyn | note |",
            "|---|---|---|---|",
        ]
        lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in self.rows]
        return "\n".join([*lines, "", *[t + "\n" for t in self.text]])

    def write(self, out: Path) -> dict[str, Any]:
        """Write metrics.json and summary.md into ``out``; returns the metrics."""
        (Path(out) / "metrics.json").write_text(json.dumps(self.metrics, indent=2) + "\n")
        (Path(out) / "summary.md").write_text(self.markdown())
        return self.metrics


def _fmt(v: Any, fmt: str) -> str:
    if v is None:
        return "—"
    if isinstance(v, float | int) and not isinstance(v, bool):
        return "—" if isinstance(v, float) and math.isnan(v) else format(v, fmt)
    return str(v)


def _jsonable(v: Any) -> Any:
    try:
        import numpy as np

        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, np.ndarray):
            return v.tolist()
    except ImportError:  # pragma: no cover
        pass
    return v
