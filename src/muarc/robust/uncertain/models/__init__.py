"""Uncertain models.

Atoms, their linear fractional form, uncertain matrices and systems, interconnection.
"""
