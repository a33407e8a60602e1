"""Shortest paths on a static POGEMA grid, per goal: a BFS, the tree of "next cell"
pointers it induces, and that tree's Euler-tour intervals, cached per map. A cell lies on
an agent's path iff it is an ancestor of the agent's cell in its goal's tree, so the
path channel of every agent is one vectorised interval test (no walk per step)."""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

#: POGEMA's actions: idle, up, down, left, right (row, column offsets).
MOVES = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]])


def distances(free: np.ndarray, goal: Tuple[int, int]) -> np.ndarray:
    """BFS distance of every cell to ``goal`` (-1: obstacle or unreachable)."""
    dist = np.full(free.shape, -1, dtype=np.int32)
    frontier = np.zeros(free.shape, dtype=bool)
    frontier[goal] = True
    dist[goal] = 0
    step = 0
    while frontier.any():
        step += 1
        grown = np.zeros_like(frontier)
        grown[1:] |= frontier[:-1]
        grown[:-1] |= frontier[1:]
        grown[:, 1:] |= frontier[:, :-1]
        grown[:, :-1] |= frontier[:, 1:]
        frontier = grown & free & (dist < 0)
        dist[frontier] = step
    return dist


def next_cells(dist: np.ndarray) -> np.ndarray:
    """Flat index of the next cell of a shortest path from every cell (ties: up, down,
    left, right); the cell itself at the goal and where the goal is unreachable."""
    height, width = dist.shape
    flat = np.arange(height * width).reshape(dist.shape)
    nxt = flat.copy()
    chosen = dist <= 0
    padded = np.pad(dist, 1, constant_values=-1)
    for dr, dc in MOVES[1:]:
        neighbour = padded[1 + dr : 1 + dr + height, 1 + dc : 1 + dc + width]
        take = ~chosen & (neighbour == dist - 1) & (neighbour >= 0)
        nxt[take] = (flat + dr * width + dc)[take]
        chosen |= take
    return nxt.ravel()


def euler_intervals(nxt: np.ndarray, root: int) -> Tuple[np.ndarray, np.ndarray]:
    """Entry/exit times of a DFS over the tree ``cell -> nxt[cell]`` rooted at ``root``
    (-1 for cells off the tree): ``a`` is an ancestor of ``b`` iff
    ``enter[a] <= enter[b] and leave[b] <= leave[a]``."""
    children: Dict[int, list] = {}
    for cell in np.flatnonzero(nxt != np.arange(len(nxt))):
        children.setdefault(int(nxt[cell]), []).append(int(cell))
    enter = np.full(len(nxt), -1, dtype=np.int32)
    leave = np.full(len(nxt), -1, dtype=np.int32)
    clock, stack = 0, [(root, False)]
    while stack:
        cell, done = stack.pop()
        if done:
            leave[cell] = clock
            clock += 1
            continue
        enter[cell] = clock
        clock += 1
        stack.append((cell, True))
        stack.extend((child, False) for child in children.get(cell, ()))
    return enter, leave


class PathTables:
    """Per-goal tables of one map (``free``: bool grid), one row per goal seen so far:
    ``next`` (next cell), ``enter``/``leave`` (Euler intervals), each ``(goals, H * W)``."""

    def __init__(self, free: np.ndarray):
        self.free = free
        self.width = free.shape[1]
        capacity, cells = int(free.sum()), free.size
        self.next = np.zeros((capacity, cells), dtype=np.int32)
        self.enter = np.zeros((capacity, cells), dtype=np.int32)
        self.leave = np.zeros((capacity, cells), dtype=np.int32)
        self._rows: Dict[Tuple[int, int], int] = {}

    def row(self, goal) -> int:
        """The table row of ``goal`` (computed the first time it is asked for)."""
        goal = (int(goal[0]), int(goal[1]))
        if goal not in self._rows:
            row = len(self._rows)
            self.next[row] = next_cells(distances(self.free, goal))
            root = goal[0] * self.width + goal[1]
            self.enter[row], self.leave[row] = euler_intervals(self.next[row], root)
            self._rows[goal] = row
        return self._rows[goal]

    def fill(self) -> None:
        """Computes the rows of every free cell now, instead of at each goal's first use."""
        for goal in np.argwhere(self.free):
            self.row(goal)

    def path_windows(self, rows: np.ndarray, positions: np.ndarray, radius: int) -> np.ndarray:
        """``(n_agents, 2r+1, 2r+1)`` bool: the cells of each agent's shortest path to its
        goal (table ``rows``) inside its window, the goal included, its own cell not."""
        size = 2 * radius + 1
        offsets = np.arange(-radius, radius + 1)
        cells = (
            (positions[:, 0, None, None] + offsets[None, :, None]) * self.width
            + positions[:, 1, None, None] + offsets[None, None, :]
        ).reshape(len(rows), -1)
        own = (positions[:, 0] * self.width + positions[:, 1])[:, None]
        # flat indices into the (goals, H * W) tables: np.take is ~3x faster than [rows, cells]
        base = rows[:, None] * self.free.size
        enter, leave = self.enter.ravel(), self.leave.ravel()
        enter_c, leave_c = enter.take(base + cells), leave.take(base + cells)
        enter_p, leave_p = enter.take(base + own), leave.take(base + own)
        on_path = (enter_c >= 0) & (enter_c <= enter_p) & (leave_p <= leave_c) & (cells != own)
        return on_path.reshape(len(rows), size, size)
