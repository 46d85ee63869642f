"""Shared by every layer: argument checks, run outcomes, shared docstring parts."""
