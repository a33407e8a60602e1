"""BenchMARL's IPPO and ISAC for this package's models (``common.py``: what both add)."""
