"""A small helper for LeafSystems: one cached Python value computed from the context."""

from __future__ import annotations

from collections.abc import Callable

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import CacheEntry, Context, LeafSystem, ValueProducer


def declare_cached(
    system: LeafSystem, description: str, compute: Callable[[Context], object], prerequisites
) -> CacheEntry:
    """Declare a cache entry holding ``compute(context)``; Drake recomputes it when a prerequisite changes.

    Several output ports (and update events) that need the same computation
    evaluate the entry instead of repeating it.
    """

    def calc(context: Context, value: AbstractValue) -> None:
        value.set_value(compute(context))

    return system.DeclareCacheEntry(
        description,
        ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=calc),
        prerequisites_of_calc=set(prerequisites),
    )
