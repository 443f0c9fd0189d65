"""Textbook interaction controllers on the planar wall task (the comparison baseline)."""
