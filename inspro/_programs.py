"""Traced programs kept on disk between processes (``jax.export``), for the command line.

JAX's persistent compilation cache skips XLA's compile on a command's second run, but not
the tracing and lowering that come before it (its key is the lowered program): on the 1 h
car's ``inspro aided`` that is ~1.5 s of a 5 s run. Here a large program is traced once,
exported (StableHLO, serialised) into a folder, and a later process deserialises it and
calls it, so it neither traces nor lowers it again. Off unless :func:`keep_in` names a
folder (the CLI names one beside its compilation cache); the Python API never uses it.

A program is keyed by its name, its static part (a repr), the structure, shapes and dtypes
of its inputs, and a digest of inspro's own source files and the JAX and jaxlib versions,
so an edited module or an upgrade never runs a stale program; a file that cannot be read
back is traced again and rewritten (written whole or not at all).
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable
from pathlib import Path

import jax
import jax.numpy as jnp

__all__ = ["call", "call_jitted", "keep_in"]

_FOLDER: Path | None = None
_LOADED: dict = {}


def keep_in(folder) -> None:
    """Keep traced programs in ``folder`` (created on first use); None turns it off."""
    global _FOLDER
    _FOLDER = None if folder is None else Path(folder)


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    import jaxlib

    h = hashlib.sha256(f"{jax.__version__} {jaxlib.__version__}".encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def call(name: str, fn: Callable, static: str, args: tuple, fallback: Callable):
    """``fn(*args)`` through a kept program (traced once, ever, for this code and these
    input shapes); ``fallback()`` (the caller's own jit) when no folder is set or ``args``
    hold tracers (a kept program is not differentiable). ``static``: the repr of what ``fn``
    closes over (part of the key)."""
    leaves = jax.tree.leaves(args)
    if _FOLDER is None or any(isinstance(x, jax.core.Tracer) for x in leaves):
        return fallback()  # off, or inside a trace (a derivative): the caller's own jit
    try:
        program = _kept(name, fn, static, args)
    except Exception as err:  # the keeping never costs a run: say so, run it as usual
        import warnings

        warnings.warn(
            f"inspro: the traced program {name!r} could not be kept ({err})", stacklevel=2
        )
        return fallback()
    return program.call(*leaves)


def call_jitted(name: str, fn: Callable, jitted: Callable, args: tuple, **static):
    """:func:`call` of ``fn(*args, **static)``, whose jit ``jitted`` takes ``static`` as
    its static keyword arguments: keyed by their repr (integers, tuples and NamedTuples,
    spelt exactly), ``jitted(*args, **static)`` when not kept."""
    return call(
        name, functools.partial(fn, **static), repr(static), args, lambda: jitted(*args, **static)
    )


def _kept(name: str, fn: Callable, static: str, args: tuple):
    """The exported program of ``fn`` for these inputs: this process's, the folder's, or
    traced now and written there."""
    from ._io import write_atomic

    folder = _FOLDER
    assert folder is not None  # call() checked

    leaves, tree = jax.tree.flatten(args)
    avals = [jax.ShapeDtypeStruct(jnp.shape(x), jnp.result_type(x)) for x in leaves]
    text = f"{name}|{static}|{tree}|{[(a.shape, str(a.dtype)) for a in avals]}|{_code_digest()}"
    key = hashlib.sha256(text.encode()).hexdigest()[:40]
    program = _LOADED.get(key)
    if program is None:
        path = folder / f"{name}-{key}.jaxexport"
        try:
            program = jax.export.deserialize(bytearray(path.read_bytes()))
        except Exception:  # absent, truncated or from another version: trace it again
            program = None
        if program is None:

            def flat(*xs):
                return fn(*jax.tree.unflatten(tree, xs))

            program = jax.export.export(jax.jit(flat))(*avals)
            data = program.serialize()
            try:
                folder.mkdir(parents=True, exist_ok=True)
                write_atomic(path, lambda tmp: Path(tmp).write_bytes(data))
            except OSError:  # an unwritable cache: run without keeping it
                pass
        _LOADED[key] = program
    return program
