"""Uncertain models: atoms, uncertain matrices and systems, robustness analysis.

Main entry points
-----------------
ureal, ucomplex, ultidyn   uncertain atoms (real/complex parameters, LTI dynamics)
umat, uss                  uncertain matrices and state-space systems
feedback, interconnect     interconnection of uncertain and LTI systems
usubs, usample, lftdata    substitution, random samples, normalised LFT data
robstab, wcgain            robust stability margin and worst-case gain (μ based)
"""

from muarc.uncertain.atoms import ucomplex, ultidyn, ureal
from muarc.uncertain.interconnect import interconnect
from muarc.uncertain.robstab import RobstabResult, robstab
from muarc.uncertain.sampling import lftdata, usample, usubs
from muarc.uncertain.umat import UMat, umat
from muarc.uncertain.uss import USS, feedback, uss
from muarc.uncertain.wcgain import WcgainResult, wcgain

__all__ = [
    "USS",
    "RobstabResult",
    "UMat",
    "WcgainResult",
    "feedback",
    "interconnect",
    "lftdata",
    "robstab",
    "ucomplex",
    "ultidyn",
    "umat",
    "ureal",
    "usample",
    "uss",
    "usubs",
    "wcgain",
]
