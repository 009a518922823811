"""Helpers for laws written once for numbers and CasADi symbols."""

from __future__ import annotations

import copy
import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")


def with_fields(obj: T, **fields: Any) -> T:
    """A shallow copy of a frozen parameter dataclass with some fields replaced, without
    re-running its validation.

    Used to put CasADi symbols (decision variables of a fit, entries of a plant's
    parameter vector) into a law whose numeric values were validated when ``obj`` was
    built. obj: a dataclass instance; fields: field name → value or symbol.
    """
    if not dataclasses.is_dataclass(obj):
        raise TypeError(f"with_fields needs a dataclass instance, got {type(obj).__name__}")
    names = {f.name for f in dataclasses.fields(obj)}
    unknown = set(fields) - names
    if unknown:
        raise TypeError(f"{type(obj).__name__} has no field(s) {sorted(unknown)}")
    new = copy.copy(obj)
    for k, v in fields.items():
        object.__setattr__(new, k, v)
    return new
