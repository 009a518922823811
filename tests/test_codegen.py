"""Compiled (codegen + gcc) CasADi Functions vs the uncompiled ones; cache; fallback; buffer."""

from __future__ import annotations

import shutil

import casadi as ca
import numpy as np
import pytest

from wristdyn import codegen
from wristdyn.codegen import BufferedCall, CodegenWarning, compile_function, library_path
from wristdyn.exceptions import ParameterError
from wristdyn.model import load_rig

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")


@pytest.fixture(scope="module")
def terms():
    return load_rig("spherical_wrist_3dof").casadi


@pytest.fixture(scope="module")
def compiled_fd(terms, tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    return compile_function(terms.forward_dynamics, cache=cache), cache


def _states(seed, count=200):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, 3), rng.uniform(-10, 10, 3), rng.uniform(-2, 2, 3)


@needs_gcc
def test_compiled_matches_uncompiled(terms, compiled_fd):
    fd, _ = compiled_fd
    assert fd is not terms.forward_dynamics and fd.name() == "forward_dynamics"
    worst = 0.0
    for q, v, tau in _states(1):
        a_ref = np.asarray(terms.forward_dynamics(q, v, tau)).ravel()
        a = np.asarray(fd(q, v, tau)).ravel()
        worst = max(worst, np.abs(a - a_ref).max() / max(np.abs(a_ref).max(), 1e-6))
    assert worst < 1e-12  # relative to max|v̇|


@needs_gcc
def test_second_call_hits_the_cache(terms, compiled_fd):
    _, cache = compiled_fd
    lib = library_path(terms.forward_dynamics, cache=cache)
    assert lib.exists()
    files = sorted(p.name for p in cache.iterdir())
    mtime = lib.stat().st_mtime_ns
    before = codegen.compile_count()
    # an equal Function rebuilt from its serialized form has the same key
    again = ca.Function.deserialize(terms.forward_dynamics.serialize())
    fd2 = compile_function(again, cache=cache)
    assert codegen.compile_count() == before
    assert sorted(p.name for p in cache.iterdir()) == files
    assert lib.stat().st_mtime_ns == mtime
    q, v, tau = np.array([0.3, -0.2, 0.1]), np.array([1.0, 2.0, -3.0]), np.array([0.1, 0, 0])
    np.testing.assert_array_equal(np.asarray(fd2(q, v, tau)), np.asarray(compiled_fd[0](q, v, tau)))


@needs_gcc
def test_key_depends_on_function_and_flags(terms, tmp_path):
    fd = terms.forward_dynamics
    assert library_path(fd, cache=tmp_path) != library_path(fd, flags=("-O1",), cache=tmp_path)
    assert library_path(fd, cache=tmp_path) != library_path(terms.bias, cache=tmp_path)
    before = codegen.compile_count()
    compile_function(terms.gravity, flags=("-O1",), cache=tmp_path)
    assert codegen.compile_count() == before + 1
    assert library_path(terms.gravity, flags=("-O1",), cache=tmp_path).exists()


def test_cache_key_of_a_described_function(terms, monkeypatch):
    """A Function marked by with_cache_key is keyed on its description: equal name and
    parts give equal keys, other parts another key, never its serialized form's key."""
    fd, bias = terms.forward_dynamics, terms.bias
    plain = codegen.function_key(fd)
    marked = codegen.with_cache_key(ca.Function(fd), "block A", "repeat 10")
    assert codegen.function_key(ca.Function(fd)) == plain  # a copy without a mark
    same = codegen.with_cache_key(ca.Function(fd), "block A", "repeat 10")
    other = codegen.with_cache_key(ca.Function(fd), "block A", "repeat 11")
    other_name = codegen.with_cache_key(bias, "block A", "repeat 10")

    def no_serialize(self):
        raise AssertionError("serialized")

    monkeypatch.setattr(ca.Function, "serialize", no_serialize)
    k = codegen.function_key(marked)
    assert k == codegen.function_key(same) and k != plain
    assert len({k, codegen.function_key(other), codegen.function_key(other_name)}) == 3
    assert codegen.function_key(marked, flags=("-O1",)) != k


def test_cache_folder_from_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(codegen.CACHE_ENV, str(tmp_path / "c"))
    assert codegen.cache_dir() == tmp_path / "c"
    monkeypatch.delenv(codegen.CACHE_ENV)
    assert codegen.cache_dir().parts[-2:] == (".cache", "wristdyn")


def test_fallback_without_compiler(terms, tmp_path):
    f = terms.forward_dynamics
    with pytest.warns(CodegenWarning, match="not found"):
        out = compile_function(f, compiler="wristdyn-no-such-cc", cache=tmp_path)
    assert out is f
    assert not any(tmp_path.iterdir())


@pytest.mark.skipif(shutil.which("false") is None, reason="no `false` command")
def test_fallback_when_compilation_fails(terms, tmp_path):
    f = terms.gravity
    with pytest.warns(CodegenWarning, match="exited with 1"):
        out = compile_function(f, compiler="false", cache=tmp_path)
    assert out is f
    assert not library_path(f, compiler="false", cache=tmp_path).exists()
    assert not any(p.suffix == ".so" for p in tmp_path.rglob("*"))


@needs_gcc
def test_buffered_call_matches_plain_call(terms, compiled_fd):
    fd, _ = compiled_fd
    call = BufferedCall(fd)
    q_in, v_in, tau_in = call.inputs
    for q, v, tau in _states(2, count=50):
        q_in[:], v_in[:], tau_in[:] = q, v, tau
        call()
        assert call.status == 0
        a_ref = np.asarray(terms.forward_dynamics(q, v, tau)).ravel()
        np.testing.assert_allclose(
            call.outputs[0], a_ref, rtol=1e-12, atol=1e-12 * np.abs(a_ref).max()
        )


def test_buffered_matrix_output_is_column_major(terms):
    """M(q) through the buffer, read as a Fortran view, equals the plain call's matrix.
    The wrist's M is symmetric, so test with a non-symmetric function as well."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("outer", [x], [ca.vertcat(ca.horzcat(x[0], 2 * x[0]), ca.horzcat(x[1], 3.0))])
    out = np.zeros((2, 2), order="F")
    call = BufferedCall(f, outputs=[out])
    call.inputs[0][:] = [5.0, 7.0]
    call()
    np.testing.assert_array_equal(out, [[5.0, 10.0], [7.0, 3.0]])
    np.testing.assert_array_equal(call.output_matrix(0), out)
    m_call = BufferedCall(terms.mass_matrix)
    m_call.inputs[0][:] = [0.3, -0.4, 0.5]
    m_call()
    np.testing.assert_allclose(
        m_call.output_matrix(0), np.asarray(terms.mass_matrix([0.3, -0.4, 0.5])), rtol=1e-14
    )


def test_buffered_call_rejects_bad_arrays(terms):
    f = terms.mass_matrix
    with pytest.raises(ParameterError, match="Fortran"):
        BufferedCall(f, outputs=[np.zeros((3, 3))])  # C order
    with pytest.raises(ParameterError, match="float64"):
        BufferedCall(f, inputs=[np.zeros(3, dtype=np.float32)])
    with pytest.raises(ParameterError, match="needs 3"):
        BufferedCall(f, inputs=[np.zeros(4)])
    with pytest.raises(ParameterError, match="strided"):
        BufferedCall(f, inputs=[np.zeros(6)[::2]])
    with pytest.raises(ParameterError, match="1 / 1"):
        BufferedCall(f, inputs=[np.zeros(3), np.zeros(3)])
