"""POGEMA lifelong pathfinding as a BenchMARL task."""
