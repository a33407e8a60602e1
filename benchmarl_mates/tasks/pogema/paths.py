"""Shortest paths on a static POGEMA grid: one BFS per goal, cached per map as a
"next cell" map, and the path cells of all agents followed at once (numpy)."""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

#: POGEMA's actions: idle, up, down, left, right (row, column offsets).
MOVES = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]])


class NextCellMaps:
    """For each goal on one map (``free``: bool grid), the flat index of the next cell of a
    shortest path from every cell (ties: up, down, left, right; the cell itself at the goal
    and where the goal is unreachable). Computed once per goal: obstacles are static."""

    def __init__(self, free: np.ndarray):
        self.free = free
        self.shape = free.shape
        self._maps: Dict[Tuple[int, int], np.ndarray] = {}

    def __call__(self, goal) -> np.ndarray:
        goal = (int(goal[0]), int(goal[1]))
        if goal not in self._maps:
            self._maps[goal] = self._next_cells(distances(self.free, goal))
        return self._maps[goal]

    def _next_cells(self, dist: np.ndarray) -> np.ndarray:
        height, width = self.shape
        flat = np.arange(height * width).reshape(self.shape)
        nxt = flat.copy()
        chosen = (dist <= 0)  # goal and unreachable cells stay put
        padded = np.pad(dist, 1, constant_values=-1)
        for dr, dc in MOVES[1:]:
            neighbour = padded[1 + dr : 1 + dr + height, 1 + dc : 1 + dc + width]
            take = ~chosen & (neighbour == dist - 1) & (neighbour >= 0)
            nxt[take] = (flat + dr * width + dc)[take]
            chosen |= take
        return nxt.ravel()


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


def path_windows(next_cells: np.ndarray, positions: np.ndarray, width: int, radius: int) -> np.ndarray:
    """Cells of one shortest path from each agent to its goal, inside its window.

    Args:
        next_cells: ``(n_agents, H * W)`` next-cell map of each agent's goal.
        positions: ``(n_agents, 2)`` agent cells; ``width``: W.
        radius: window radius r (window ``2r+1`` square centred on the agent).

    Returns: ``(n_agents, 2r+1, 2r+1)`` bool, True on the path (the goal included, the
    agent's own cell not), followed until it reaches the goal or leaves the window.
    """
    n = len(positions)
    size = 2 * radius + 1
    out = np.zeros((n, size, size), dtype=bool)
    agents = np.arange(n)
    cell = positions[:, 0] * width + positions[:, 1]
    walking = np.ones(n, dtype=bool)
    for _ in range(size * size):
        step = next_cells[agents, cell]
        walking &= step != cell
        row = step // width - positions[:, 0] + radius
        col = step % width - positions[:, 1] + radius
        walking &= (row >= 0) & (row < size) & (col >= 0) & (col < size)
        if not walking.any():
            break
        out[agents[walking], row[walking], col[walking]] = True
        cell = np.where(walking, step, cell)
    return out
