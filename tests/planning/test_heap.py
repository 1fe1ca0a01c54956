"""The path kernels' quantised min-heap: pops come out in ``(key, tie)`` order, every entry once,
across growth."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.planning._kernels.heap import _heap_grown, _heap_pop, _heap_push

ENTRY = st.tuples(st.integers(0, 6), st.integers(0, 3))
"""Small key and tie ranges, so equal keys and equal (key, tie) pairs are common."""


def _drain(entries: list[tuple[int, int]], pops_between: int) -> list[int]:
    """Push the entries (cell = their index) into a 2-slot heap that grows as it fills, popping
    one entry after every ``pops_between`` pushes and all of them at the end; the cells popped."""
    heap = np.empty((3, 2), dtype=np.int64)
    size = 0
    out: list[int] = []
    for cell, (key, tie) in enumerate(entries):
        if size == heap.shape[1]:
            heap = _heap_grown(heap, size)
        _heap_push(heap, size, key, tie, cell)
        size += 1
        if pops_between and (cell + 1) % pops_between == 0:
            out.append(_heap_pop(heap, size))
            size -= 1
    while size:
        out.append(_heap_pop(heap, size))
        size -= 1
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(ENTRY, max_size=80))
def test_pops_come_out_sorted_by_key_then_tie(entries: list[tuple[int, int]]) -> None:
    popped = _drain(entries, 0)
    assert sorted(popped) == list(range(len(entries)))  # every entry once, none invented
    order = [entries[c] for c in popped]
    assert order == sorted(entries)


@settings(max_examples=200, deadline=None)
@given(st.lists(ENTRY, max_size=80), st.integers(1, 4))
def test_each_pop_is_a_minimum_of_what_is_queued(entries: list[tuple[int, int]],
                                                 every: int) -> None:
    popped = _drain(entries, every)
    assert sorted(popped) == list(range(len(entries)))
    queued: set[int] = set()
    done: set[int] = set()
    i = 0
    for cell in range(len(entries)):  # replay: the queue's content at each interleaved pop
        queued.add(cell)
        if (cell + 1) % every == 0:
            c = popped[i]
            i += 1
            assert c in queued - done
            assert entries[c] == min(entries[q] for q in queued - done)
            done.add(c)
    rest = [entries[c] for c in popped[i:]]
    assert rest == sorted(rest)
