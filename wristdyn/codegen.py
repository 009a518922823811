"""Compile CasADi Functions to C shared libraries, cached on disk, and call them cheaply.

>>> fd = compile_function(rig.casadi.forward_dynamics)      # gcc once, then from the cache
>>> call = BufferedCall(fd)
>>> call.inputs[0][:] = q; call.inputs[1][:] = v; call.inputs[2][:] = tau
>>> call()                                                   # ~0.1 µs for the 3-DOF wrist
>>> a = call.outputs[0]

Compilation: CasADi's code generator writes the C source of the Function, the compiler
(``gcc`` by default) builds it with ``-O3 -shared -fPIC`` (the optimisation flags are
selectable), and ``casadi.external`` loads it. The library is stored in the cache folder
(``$WRISTDYN_CACHE``, else ``~/.cache/wristdyn``) under

    <function name>_<key>.so,   key = SHA-256(Function.serialize(), compiler, flags, casadi version)

(a Function marked by :func:`with_cache_key` is keyed on its compact description instead
of its serialized form: a chained run holds its tick thousands of times)

so an equal Function built again (in this or another process) is loaded without compiling.
Files appear atomically (written under a temporary name, then renamed), so concurrent
processes can share the cache. If no compiler is found, compilation fails or the library
cannot be loaded, the uncompiled Function is returned with a :class:`CodegenWarning`.

Calling: a CasADi Function called with numpy arguments costs several µs per argument
(``/work/shared/PERFORMANCE-NOTES.md``), the whole cost for models this small.
:class:`BufferedCall` binds float64 numpy arrays once through ``Function.buffer()`` and
then evaluates with no argument conversion.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError

#: compiler command used when none is given
DEFAULT_COMPILER = "gcc"
#: optimisation flags used when none are given (``-shared -fPIC`` are always added)
DEFAULT_FLAGS: tuple[str, ...] = ("-O3",)
#: environment variable naming the cache folder
CACHE_ENV = "WRISTDYN_CACHE"
#: longest time one compilation may take [s]
COMPILE_TIMEOUT = 300.0

_STATS = {"compiles": 0}


class CodegenWarning(UserWarning):
    """Compilation was not possible; the uncompiled Function is used instead."""


def cache_dir() -> Path:
    """Folder of the compiled libraries: ``$WRISTDYN_CACHE`` or ``~/.cache/wristdyn``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "wristdyn"


def compile_count() -> int:
    """How many times this process has run the compiler (cache hits do not count)."""
    return _STATS["compiles"]


def _command(compiler: str, flags: Sequence[str], source: Path, target: Path) -> list[str]:
    return [compiler, *flags, "-shared", "-fPIC", "-o", str(target), str(source), "-lm"]


#: attribute of a casadi.Function holding its compact cache description
_KEY_ATTR = "_wristdyn_cache_description"


def with_cache_key(f: Any, *parts: str) -> Any:
    """f, marked with a compact description that determines it completely, used by
    :func:`function_key` instead of ``f.serialize()`` (which for a long chained run is
    gigabytes and seconds). Returns f itself.

    f: a casadi.Function; parts: strings that together fix f's generated code, e.g. the
    serialized building block and how it is repeated ("run ticks=10000 block=100").
    The caller guarantees that Functions with equal names and parts are equal.
    """
    setattr(f, _KEY_ATTR, "\0".join(("described", f.name(), *parts)))
    return f


def function_key(
    f: Any, compiler: str = DEFAULT_COMPILER, flags: Sequence[str] = DEFAULT_FLAGS
) -> str:
    """Hex SHA-256 of f's serialized form (or of its compact description, see
    :func:`with_cache_key`), the compiler command and flags and the casadi version:
    equal keys mean the same generated library.

    f: a casadi.Function; compiler: compiler command; flags: compiler flags
    """
    described = getattr(f, _KEY_ATTR, None)
    h = hashlib.sha256()
    for part in (
        described if isinstance(described, str) else "serialized\0" + f.serialize(),
        "\0compiler\0" + compiler,
        "\0flags\0" + "\0".join(flags),
        "\0casadi\0" + ca.__version__,
    ):
        h.update(part.encode("utf-8", errors="surrogatepass"))
    return h.hexdigest()


def library_path(
    f: Any,
    *,
    compiler: str = DEFAULT_COMPILER,
    flags: Sequence[str] = DEFAULT_FLAGS,
    cache: str | Path | None = None,
) -> Path:
    """Where the compiled library of f lives (whether or not it exists yet).

    f: a casadi.Function; compiler, flags: as for :func:`compile_function`;
    cache: cache folder (default :func:`cache_dir`)
    """
    folder = Path(cache).expanduser() if cache is not None else cache_dir()
    return folder / f"{f.name()}_{function_key(f, compiler, flags)[:24]}.so"


def _fallback(f: Any, reason: str) -> Any:
    warnings.warn(
        f"codegen: {reason}; using the uncompiled CasADi Function {f.name()!r}",
        CodegenWarning,
        stacklevel=3,
    )
    return f


def _same_signature(a: Any, b: Any) -> bool:
    if (a.n_in(), a.n_out()) != (b.n_in(), b.n_out()):
        return False
    ins = all(a.sparsity_in(i) == b.sparsity_in(i) for i in range(a.n_in()))
    outs = all(a.sparsity_out(i) == b.sparsity_out(i) for i in range(a.n_out()))
    return ins and outs


def compile_function(
    f: Any,
    *,
    compiler: str = DEFAULT_COMPILER,
    flags: Sequence[str] = DEFAULT_FLAGS,
    cache: str | Path | None = None,
) -> Any:
    """Compiled version of a CasADi Function (C code generation + compiler), cached on disk.

    f: a casadi.Function (SX or MX, code-generatable)
    compiler: compiler command ("gcc", "cc", "clang" or a path)
    flags: extra compiler flags, e.g. ("-O3",) or ("-O2", "-march=native"); part of the key
    cache: cache folder (default ``$WRISTDYN_CACHE`` or ``~/.cache/wristdyn``)
    Returns a casadi.Function with the same inputs and outputs (loaded by
    ``casadi.external(f.name(), library)``), or f itself with a :class:`CodegenWarning`
    when the compiler is missing, fails, or the library does not load.
    """
    flags = tuple(flags)
    lib = library_path(f, compiler=compiler, flags=flags, cache=cache)
    if not lib.exists():
        if shutil.which(compiler) is None:
            return _fallback(f, f"compiler {compiler!r} not found")
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return _fallback(f, f"cannot create the cache folder {lib.parent} ({exc})")
        error = _build(f, compiler, flags, lib)
        if error:
            return _fallback(f, error)
    try:
        compiled = ca.external(f.name(), str(lib))
    except RuntimeError as exc:
        return _fallback(f, f"cannot load {lib} ({str(exc).strip().splitlines()[-1]})")
    if not _same_signature(f, compiled):  # pragma: no cover - a foreign file under our name
        return _fallback(f, f"{lib} does not have the signature of {f.name()!r}")
    return compiled


def _build(f: Any, compiler: str, flags: tuple[str, ...], lib: Path) -> str:
    """Generate C for f and compile it to ``lib`` atomically. Returns "" or the error."""
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix=".build-") as tmp:
        gen = ca.CodeGenerator(f"{lib.stem}.c", {"with_header": False})
        gen.add(f)
        source = Path(gen.generate(str(Path(tmp)) + os.sep))
        target = Path(tmp) / lib.name
        cmd = _command(compiler, flags, source, target)
        _STATS["compiles"] += 1
        try:
            proc = subprocess.run(
                cmd, capture_output=True, text=True, timeout=COMPILE_TIMEOUT, check=False
            )
        except (OSError, subprocess.SubprocessError) as exc:
            return f"running {' '.join(cmd)} failed ({exc})"
        if proc.returncode != 0 or not target.exists():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:] or ["(no output)"]
            return f"{' '.join(cmd)} exited with {proc.returncode}: {' | '.join(tail)}"
        os.replace(target, lib)
    return ""


class BufferedCall:
    """Evaluate a CasADi Function on numpy arrays bound once (``Function.buffer()``).

    f: a casadi.Function (compiled or not; the gain is large when compiled)
    inputs: optional arrays to bind for the inputs, else zero arrays are made; each is
        float64 holding the nonzeros of the input in column-major order: a contiguous
        1-D array of length ``f.nnz_in(i)``, or a Fortran-ordered 2-D array of a dense input
        (bound through its flat view). Writing into a bound array changes the next call's
        input; rebinding a new array object is not possible after construction.
    outputs: optional arrays for the outputs, same rules (``f.nnz_out(i)``)

    After ``call()``, ``call.outputs[i]`` holds output i's nonzeros (column-major);
    :meth:`output_matrix` gives a dense output as a (rows, cols) view. ``call.evaluate`` is
    the bare trigger (a few tens of ns cheaper than ``call()`` in tight loops).
    Units are those of the wrapped Function.
    """

    def __init__(
        self,
        f: Any,
        inputs: Sequence[NDArray[np.float64]] | None = None,
        outputs: Sequence[NDArray[np.float64]] | None = None,
    ) -> None:
        self.function = f
        n_in, n_out = int(f.n_in()), int(f.n_out())
        ins = list(inputs) if inputs is not None else [np.zeros(f.nnz_in(i)) for i in range(n_in)]
        outs = (
            list(outputs) if outputs is not None else [np.zeros(f.nnz_out(i)) for i in range(n_out)]
        )
        if len(ins) != n_in or len(outs) != n_out:
            raise ParameterError(
                f"{f.name()}: got {len(ins)} inputs / {len(outs)} outputs to bind, "
                f"the Function has {n_in} / {n_out}"
            )
        self.inputs: tuple[NDArray[np.float64], ...] = tuple(
            _flat_view(a, int(f.nnz_in(i)), f"{f.name()} input {f.name_in(i)!r}")
            for i, a in enumerate(ins)
        )
        self.outputs: tuple[NDArray[np.float64], ...] = tuple(
            _flat_view(a, int(f.nnz_out(i)), f"{f.name()} output {f.name_out(i)!r}")
            for i, a in enumerate(outs)
        )
        self._buffer, self.evaluate = f.buffer()
        for i, a in enumerate(self.inputs):
            self._buffer.set_arg(i, a.data)
        for i, a in enumerate(self.outputs):
            self._buffer.set_res(i, a.data)

    def __call__(self) -> None:
        """Evaluate the Function on the bound inputs into the bound outputs."""
        self.evaluate()

    @property
    def status(self) -> int:
        """Return code of the last evaluation (0: success)."""
        return int(self._buffer.ret())

    def output_matrix(self, i: int) -> NDArray[np.float64]:
        """Output i as a dense (rows, cols) view of its bound array (dense outputs only)."""
        sp = self.function.sparsity_out(i)
        if not sp.is_dense():
            raise ParameterError(f"{self.function.name()} output {i} is sparse; use outputs[{i}]")
        return self.outputs[i].reshape((sp.size1(), sp.size2()), order="F")


def _flat_view(a: NDArray[np.float64], nnz: int, what: str) -> NDArray[np.float64]:
    """The 1-D column-major view of a bindable array, or ParameterError saying why not."""
    if not isinstance(a, np.ndarray) or a.dtype != np.float64:
        raise ParameterError(f"{what}: need a float64 numpy array, got {type(a).__name__}")
    if a.ndim > 1 and not a.flags.f_contiguous:
        raise ParameterError(
            f"{what}: a {a.ndim}-D array must be Fortran-ordered (column-major), "
            f"e.g. np.zeros(shape, order='F')"
        )
    flat = a.reshape(-1, order="F")
    if not (flat.flags.c_contiguous and np.shares_memory(flat, a)) or not a.flags.writeable:
        raise ParameterError(f"{what}: need a contiguous writeable array (not a strided view)")
    if flat.size != nnz:
        raise ParameterError(f"{what}: array holds {flat.size} values, the Function needs {nnz}")
    return flat
