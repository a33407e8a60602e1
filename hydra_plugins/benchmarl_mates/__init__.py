"""Hydra plugin of benchmarl-mates (search path only)."""
