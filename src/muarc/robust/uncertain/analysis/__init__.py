"""Robustness analysis of uncertain systems.

Robust stability, worst-case gain and disk margin, robust gain.
"""
