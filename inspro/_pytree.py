"""Frozen dataclasses registered as JAX pytrees.

Every field is a pytree leaf (array data), so instances can be passed through ``jit``,
``vmap`` and ``grad``. Unflattening bypasses ``__init__`` / ``__post_init__`` on purpose:
JAX rebuilds these objects with tracers or batched leaves, which the boundary checks
(done by the public functions, on concrete values only) must not see.
"""

from __future__ import annotations

import dataclasses
from typing import TypeVar, dataclass_transform

import jax

T = TypeVar("T")


@dataclass_transform(frozen_default=True)
def pytree_dataclass(cls: type[T]) -> type[T]:
    """Make ``cls`` a frozen dataclass whose fields are all pytree leaves."""
    cls = dataclasses.dataclass(frozen=True)(cls)
    names = tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]

    def flatten_with_keys(obj):
        return [(jax.tree_util.GetAttrKey(n), getattr(obj, n)) for n in names], None

    def flatten(obj):
        return [getattr(obj, n) for n in names], None

    def unflatten(_aux, leaves):
        obj = object.__new__(cls)
        for n, leaf in zip(names, leaves, strict=True):
            object.__setattr__(obj, n, leaf)
        return obj

    jax.tree_util.register_pytree_with_keys(cls, flatten_with_keys, unflatten, flatten)
    return cls
