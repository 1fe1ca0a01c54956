"""numba kernels of :mod:`teamsearch.planning.paths`: A*, jump point search and Dijkstra.

Private: the public, validated API is in :mod:`teamsearch.planning.paths`. Every kernel works on
C-order flattened ``[row, col]`` grids (cell ``v = row * cols + col``). The searches write into a
caller's workspace (``g``, ``parent``, ``mark``, ``order``) validated by generation stamps, so it
is never cleared and its pages stay mapped; they never write to the grids they search.

Graph (the Moving AI rules): 8-connected moves, straight step 1, diagonal step √2, and no corner
cutting: a diagonal step is legal only if both orthogonally adjacent cells are enterable. With a
cost grid ``c`` the weight of the step ``u → v`` is ``|u v| · (c[u] + c[v]) / 2``.

Queues: :func:`search` (A*, and Dijkstra with huge multipliers) and :func:`search_jps` use a
binary min-heap of int64 ``(key, tie, cell)`` entries (a ``(3, capacity)`` array, one row per
field) with lazy deletion (a cell may be pushed again when its tentative distance improves;
stale entries are skipped because the cell is closed).
Keys are quantised (:data:`KEY_QUANTUM`) so equal distances tie exactly, and A* breaks ``f``
ties toward the smaller heuristic (the deeper node). :func:`dijkstra_buckets` uses a ring of
unit-width buckets instead.

One file per job: :mod:`.heap` (what the kernels share), :mod:`.astar`, :mod:`.jps`,
:mod:`.dijkstra` and :mod:`.inflate`; the kernels are re-exported here.
"""
from __future__ import annotations

from teamsearch.planning._kernels.astar import escape_region, search
from teamsearch.planning._kernels.dijkstra import dijkstra_buckets, trace
from teamsearch.planning._kernels.heap import KEY_QUANTUM, SQRT2
from teamsearch.planning._kernels.inflate import inflate_by_rows
from teamsearch.planning._kernels.jps import equal_words, pack_lines, search_jps, trace_jps

__all__ = [
    "KEY_QUANTUM",
    "SQRT2",
    "dijkstra_buckets",
    "equal_words",
    "escape_region",
    "inflate_by_rows",
    "pack_lines",
    "search",
    "search_jps",
    "trace",
    "trace_jps",
]
