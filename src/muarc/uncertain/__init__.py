"""Uncertain models: atoms, uncertain matrices and systems, robustness analysis.

The face of :mod:`muarc.robust.uncertain` (the models and analyses, built on the
μ engine) and of :func:`muarc.ident.ucover.ucover` (an uncertain model fitted to
measured responses).

Main entry points
-----------------
ureal, ucomplex, ultidyn   uncertain atoms (real/complex parameters, LTI dynamics)
umat, uss                  uncertain matrices and state-space systems
feedback, interconnect     interconnection of uncertain and LTI systems
usubs, usample, lftdata    substitution, random samples, normalised LFT data
robstab, wcgain            robust stability margin and worst-case gain (μ based)
wcgain_curve               worst-case gain bounds per frequency (MATLAB wcsigma data)
wcdiskmargin               worst-case disk margin over the uncertainty
ucover                     multiplicative uncertain model covering a set of responses
robgain                    robust performance margin for a gain level
at_level                   the model at a scaled uncertainty level (MATLAB ULevel)
musyn                      μ-synthesis (D-G-K iteration) on an uncertain plant
"""

from muarc.ident.ucover import ucover
from muarc.robust.uncertain import (
    USS,
    MusynUncertainError,
    RobgainResult,
    RobstabResult,
    UMat,
    UMusynResult,
    WcDiskMarginResult,
    WcgainCurve,
    WcgainResult,
    at_level,
    feedback,
    interconnect,
    lftdata,
    musyn,
    robgain,
    robstab,
    ucomplex,
    ultidyn,
    umat,
    ureal,
    usample,
    uss,
    usubs,
    wcdiskmargin,
    wcgain,
    wcgain_curve,
)

__all__ = [
    "MusynUncertainError",
    "RobgainResult",
    "RobstabResult",
    "UMat",
    "UMusynResult",
    "USS",
    "WcDiskMarginResult",
    "WcgainCurve",
    "WcgainResult",
    "at_level",
    "feedback",
    "interconnect",
    "lftdata",
    "musyn",
    "robgain",
    "robstab",
    "ucomplex",
    "ucover",
    "ultidyn",
    "umat",
    "ureal",
    "usample",
    "uss",
    "usubs",
    "wcdiskmargin",
    "wcgain",
    "wcgain_curve",
]
