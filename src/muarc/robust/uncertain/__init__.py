"""Uncertain models: atoms, uncertain matrices and systems, robustness analysis.

The public names are those of :mod:`muarc.uncertain` (which adds ``ucover``, a fit to
measured responses); the rooms are ``models`` (atoms, LFTs, ``umat``, ``uss``,
interconnection, sampling) and ``analysis`` (the μ-based analyses).

Main entry points
-----------------
ureal, ucomplex, ultidyn   uncertain atoms (real/complex parameters, LTI dynamics)
umat, uss                  uncertain matrices and state-space systems
feedback, interconnect     interconnection of uncertain and LTI systems
usubs, usample, lftdata    substitution, random samples, normalised LFT data
robstab, wcgain            robust stability margin and worst-case gain (μ based)
wcgain_curve               worst-case gain bounds per frequency (MATLAB wcsigma data)
wcdiskmargin               worst-case disk margin over the uncertainty
robgain                    robust performance margin for a gain level
at_level                   the model at a scaled uncertainty level (MATLAB ULevel)
musyn                      μ-synthesis (D-G-K iteration) on an uncertain plant
"""

from muarc.robust.uncertain.analysis.robgain import RobgainResult, robgain
from muarc.robust.uncertain.analysis.robstab import RobstabResult, robstab
from muarc.robust.uncertain.analysis.wccurve import WcgainCurve, wcgain_curve
from muarc.robust.uncertain.analysis.wcdiskmargin import WcDiskMarginResult, wcdiskmargin
from muarc.robust.uncertain.analysis.wcgain import WcgainResult, wcgain
from muarc.robust.uncertain.models.atoms import ucomplex, ultidyn, ureal
from muarc.robust.uncertain.models.interconnect import interconnect
from muarc.robust.uncertain.models.levels import at_level
from muarc.robust.uncertain.models.sampling import lftdata, usample, usubs
from muarc.robust.uncertain.models.umat import UMat, umat
from muarc.robust.uncertain.models.uss import USS, feedback, uss
from muarc.robust.uncertain.musyn_uncertain import MusynUncertainError, UMusynResult, musyn

__all__ = [
    "MusynUncertainError",
    "UMusynResult",
    "USS",
    "RobgainResult",
    "RobstabResult",
    "UMat",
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
