"""C99 code of the adaptive robust feedforward and the complete per-sample controller.

Generated from the maths of Chen, Yao & Wang (2013), section 3 (the same
discretisation as :mod:`muarc.adaptive.estimator` and the loop of
:class:`muarc.controllers.runtime.LoopRuntime`), with the settings compiled in::

    double P_feedforward(const double theta[4], double vd, double ad);
        /* u_ff = -phi_d' theta, phi_d = [-ad, -vd, -atan(beta vd), 1]   (eq. 9)   */
    double P_ls_step(double theta[4], double gamma[16], const double phi[4], double uf);
        /* one projection least-squares step, eqs. 11-17; returns eps               */
    void   P_ctrl_init(P_ctrl_state *s, double y0);
    double P_ctrl_step(P_ctrl_state *s, double ym, double yd, double vd, double ad);
        /* feedback + feedforward + limit + anti-windup + estimator; returns u      */
    void   P_ctrl_run(P_ctrl_state *s, const double *ym, const double *yd,
                      const double *vd, const double *ad, double *u, long n);

``P_ls_step`` per sample (``q = phi' Gamma phi``, ``m = 1 + nu q``)::

    eps = -phi' theta - uf;   xi = Gamma phi eps / (m + Ts q)
    xi  = Proj(xi) on the active faces of the box (Gamma-weighted normal, eq. 12)
    theta = clip(theta + Ts xi, theta_min, theta_max)
    if trace(Gamma) <= rho_M or lambda_max(Gamma) <= rho_M (power iteration):
        Gamma = (1 + alpha Ts) (Gamma - Ts Gamma phi phi' Gamma / (m + Ts q))

The regressor is filtered by ``Hf = 1/(tau_f s + 1)^2`` with the exact
discretisation of :func:`muarc.adaptive.filter_matrices` (ZOH for the held
``u`` and ``Sf(v_m)``, FOH for the sampled position).  ``double`` only: the
covariance update is not meant for single precision.
"""

from __future__ import annotations

import math

import numpy as np

from muarc.adaptive.estimator import filter_matrices
from muarc.design.controller_file import check_u_max
from muarc.design.feedforward import Feedforward
from muarc.export.c_lti import _arr1, _arr2, _lit

__all__ = ["arc_header", "arc_source"]


def arc_header(prefix: str, ff: Feedforward | None, u_max: float) -> str:
    """Declarations of the feedforward, estimator and complete controller.

    Parameters
    ----------
    prefix : str
        C identifier prefix (the same as the feedback's, see :func:`lti_header`).
    ff : Feedforward or None
        The feedforward; None for feedback only.
    u_max : float
        Input limit (input units), > 0; ``inf`` for none.

    Returns
    -------
    str
        C99 declarations.

    Raises
    ------
    MuarcInputError, MuarcTypeError
        ``u_max`` not > 0 (a clamp to ``[-u_max, u_max]`` would invert or zero ``u``).

    Examples
    --------
    >>> print(arc_header("muarc_K", None, 50.0).splitlines()[2])
    #define MUARC_K_U_MAX 50.0  /* input limit */
    """
    P, U = prefix, prefix.upper()
    u_max = check_u_max(u_max, "u_max")
    lim = _lit(u_max, False) if math.isfinite(u_max) else "HUGE_VAL"
    kind = "no feedforward" if ff is None else f"{'adaptive' if ff.adaptive else 'static'} ARC"
    head = f"""
/* ---- complete controller (feedback + {kind}) ---- */
#define {U}_U_MAX {lim}  /* input limit */
#define {U}_HAS_FEEDFORWARD {0 if ff is None else 1}
#define {U}_ADAPTIVE {1 if ff is not None and ff.adaptive else 0}

typedef struct {{
    {P}_ss_state fb;          /* feedback controller state */
    double theta[4];          /* theta_hat = [M, B, Af, Fdis] */
    double gamma[16];         /* Gamma, row major */
    double zy[2], zs[2], zu[2];  /* Hf filter states of y, Sf(v), u */
    double ym_prev, up_last;
    double u_ff, u_fb, u_cmd, eps;  /* last values (diagnostics) */
    long k;
}} {P}_ctrl_state;

void {P}_ctrl_init({P}_ctrl_state *s, double y0);
double {P}_ctrl_step({P}_ctrl_state *s, double ym, double yd, double vd, double ad);
void {P}_ctrl_run({P}_ctrl_state *s, const double *ym, const double *yd, const double *vd,
                  const double *ad, double *u, long n);
"""
    if ff is not None:
        head += f"""double {P}_feedforward(const double theta[4], double vd, double ad);
double {P}_ls_step(double theta[4], double gamma[16], const double phi[4], double uf);
"""
    return head


def arc_source(prefix: str, ff: Feedforward | None, Ts: float) -> str:
    """Definitions of the feedforward, estimator and complete controller.

    Parameters
    ----------
    prefix : str
        C identifier prefix.
    ff : Feedforward or None
        The feedforward (settings compiled in); None for feedback only.
    Ts : float
        Sampling period (s) of the regressor filter. The input limit is the macro
        ``<PREFIX>_U_MAX`` written by :func:`arc_header`.

    Returns
    -------
    str
        C99 definitions.

    Examples
    --------
    >>> from muarc.design import feedforward_settings, load_weights
    >>> ff = feedforward_settings(load_weights(None, require_model=False).feedforward, beta=80.0)
    >>> print(arc_source("muarc_K", ff, 2e-4).splitlines()[0])
    static const double muarc_K_BETA = 80.0;
    """
    parts = _arc_constants(prefix, ff, Ts)
    if ff is not None:
        parts.append(_arc_estimator(prefix, Ts))
    parts.append(_arc_controller(prefix, ff))
    return "\n".join(parts)


def _arc_constants(P: str, ff: Feedforward | None, Ts: float) -> list[str]:
    """The compiled-in settings: estimator constants and, when adapting, the Hf matrices."""
    if ff is None:
        return []
    parts = []
    st = ff.settings
    lo, hi = st.bounds
    f = filter_matrices(st.tau_f, Ts)
    g0 = st.gamma_matrix.ravel()
    parts.append(
        "\n".join(
            [
                f"static const double {P}_BETA = {_lit(ff.beta, False)};",
                f"static const double {P}_ALPHA = {_lit(st.alpha, False)};",
                f"static const double {P}_NU = {_lit(st.nu, False)};",
                f"static const double {P}_RHO_M = {_lit(st.rho_M, False)};",
                _arr1(f"{P}_TH_LO", lo, "double", False),
                _arr1(f"{P}_TH_HI", hi, "double", False),
                _arr1(f"{P}_TH0", np.asarray(st.theta0, float), "double", False),
                _arr1(f"{P}_GAMMA0", g0, "double", False),
            ]
        )
    )
    if ff.adaptive:  # the regressor filters run only when adapting (static: unused)
        parts.append(
            "\n".join(
                [
                    _arr2(f"{P}_F_PHI", f["Phi"], "double", False),
                    _arr1(f"{P}_F_G", f["G"], "double", False),
                    _arr1(f"{P}_F_GA", f["Ga"], "double", False),
                    _arr1(f"{P}_F_GB", f["Gb"], "double", False),
                    _arr2(f"{P}_F_C", f["C"], "double", False),
                ]
            )
        )
    return parts


def _arc_estimator(P: str, Ts: float) -> str:
    """The feedforward, the power-iteration lambda_max and the least-squares step."""
    return f"""
double {P}_feedforward(const double theta[4], double vd, double ad) {{
    const double phid[4] = {{-ad, -vd, -atan({P}_BETA * vd), 1.0}};
    return -(((phid[0] * theta[0] + phid[1] * theta[1]) + phid[2] * theta[2])
             + phid[3] * theta[3]);
}}

static double {P}_lambda_max(const double *G) {{
    double v[4] = {{1.0, 1.0, 1.0, 1.0}}, w[4], lam = 0.0;
    int it, i, j;
    for (it = 0; it < 100; ++it) {{
        double vw = 0.0, vv = 0.0, ww = 0.0, r;
        for (i = 0; i < 4; ++i) {{
            w[i] = 0.0;
            for (j = 0; j < 4; ++j) w[i] += G[4 * i + j] * v[j];
        }}
        for (i = 0; i < 4; ++i) {{ vw += v[i] * w[i]; vv += v[i] * v[i]; ww += w[i] * w[i]; }}
        lam = vw / vv;
        r = sqrt(ww);
        for (i = 0; i < 4; ++i) v[i] = w[i] / r;
    }}
    return lam;
}}

double {P}_ls_step(double theta[4], double gamma[16], const double phi[4], double uf) {{
    const double Ts = {_lit(Ts, False)};
    double gphi[4], xi[4], Gn[16], q = 0.0, pt = 0.0, m, eps, den, r;
    int i, j;
    for (i = 0; i < 4; ++i) {{
        gphi[i] = 0.0;
        for (j = 0; j < 4; ++j) gphi[i] += gamma[4 * i + j] * phi[j];
    }}
    for (i = 0; i < 4; ++i) {{ q += phi[i] * gphi[i]; pt += phi[i] * theta[i]; }}
    m = 1.0 + {P}_NU * q;
    eps = -pt - uf;
    den = m + Ts * q;
    r = eps / den;
    for (i = 0; i < 4; ++i) xi[i] = gphi[i] * r;
    for (i = 0; i < 4; ++i) {{  /* projection on the active faces of the box, eq. 12 */
        if ((theta[i] >= {P}_TH_HI[i] && xi[i] > 0) || (theta[i] <= {P}_TH_LO[i] && xi[i] < 0)) {{
            double c = xi[i] / gamma[5 * i];
            for (j = 0; j < 4; ++j) xi[j] -= gamma[4 * j + i] * c;
        }}
    }}
    for (i = 0; i < 4; ++i) {{
        double v = theta[i] + Ts * xi[i];
        v = v < {P}_TH_LO[i] ? {P}_TH_LO[i] : v;
        theta[i] = v > {P}_TH_HI[i] ? {P}_TH_HI[i] : v;
    }}
    if (gamma[0] + gamma[5] + gamma[10] + gamma[15] <= {P}_RHO_M
        || {P}_lambda_max(gamma) <= {P}_RHO_M) {{
        const double f = 1.0 + {P}_ALPHA * Ts, c = Ts / den;
        for (i = 0; i < 4; ++i)
            for (j = 0; j < 4; ++j)
                Gn[4 * i + j] = f * (gamma[4 * i + j] - c * (gphi[i] * gphi[j]));
        for (i = 0; i < 4; ++i)
            for (j = 0; j < 4; ++j) gamma[4 * i + j] = 0.5 * (Gn[4 * i + j] + Gn[4 * j + i]);
    }}
    return eps;
}}
"""


def _arc_step_estimator(P: str) -> str:
    """The estimator block of ``ctrl_step``: the Hf filters over one sample, then ``ls_step``."""
    return f"""    {{
        double hy1, hy2, phi[4], t0, t1;
        if (s->k > 0) {{  /* Hf filters over [t_k-1, t_k] */
            t0 = {P}_F_PHI[0][0] * s->zy[0] + {P}_F_PHI[0][1] * s->zy[1];
            t1 = {P}_F_PHI[1][0] * s->zy[0] + {P}_F_PHI[1][1] * s->zy[1];
            s->zy[0] = (t0 + {P}_F_GA[0] * ym_old) + {P}_F_GB[0] * ym;
            s->zy[1] = (t1 + {P}_F_GA[1] * ym_old) + {P}_F_GB[1] * ym;
            sv = atan({P}_BETA * vm);
            t0 = {P}_F_PHI[0][0] * s->zs[0] + {P}_F_PHI[0][1] * s->zs[1];
            t1 = {P}_F_PHI[1][0] * s->zs[0] + {P}_F_PHI[1][1] * s->zs[1];
            s->zs[0] = t0 + {P}_F_G[0] * sv;
            s->zs[1] = t1 + {P}_F_G[1] * sv;
            t0 = {P}_F_PHI[0][0] * s->zu[0] + {P}_F_PHI[0][1] * s->zu[1];
            t1 = {P}_F_PHI[1][0] * s->zu[0] + {P}_F_PHI[1][1] * s->zu[1];
            s->zu[0] = t0 + {P}_F_G[0] * s->up_last;
            s->zu[1] = t1 + {P}_F_G[1] * s->up_last;
        }}
        hy1 = ({P}_F_C[1][0] * s->zy[0] + {P}_F_C[1][1] * s->zy[1]) + {P}_F_C[1][2] * ym;
        hy2 = ({P}_F_C[2][0] * s->zy[0] + {P}_F_C[2][1] * s->zy[1]) + {P}_F_C[2][2] * ym;
        phi[0] = -hy2; phi[1] = -hy1; phi[2] = -s->zs[0]; phi[3] = 1.0;
        s->eps = {P}_ls_step(s->theta, s->gamma, phi, s->zu[0]);
    }}
"""


def _arc_controller(P: str, ff: Feedforward | None) -> str:
    """``ctrl_init``, ``ctrl_step`` (feedback, feedforward, limit, anti-windup), ``ctrl_run``."""
    lim = f"{P.upper()}_U_MAX"
    init_ff = ""
    ff_step = "    (void)vd; (void)ad;\n    uff = 0.0;\n"
    est = ""
    if ff is not None:
        init_ff = (
            f"    for (i = 0; i < 4; ++i) s->theta[i] = {P}_TH0[i];\n"
            f"    for (i = 0; i < 16; ++i) s->gamma[i] = {P}_GAMMA0[i];\n"
        )
        ff_step = f"    uff = {P}_feedforward(s->theta, vd, ad);\n"
        if ff.adaptive:
            est = _arc_step_estimator(P)
    unused = "" if (ff is not None and ff.adaptive) else "    (void)vm; (void)ym_old;\n"
    return f"""
void {P}_ctrl_init({P}_ctrl_state *s, double y0) {{
    int i;
    {P}_ss_init(&s->fb);
    for (i = 0; i < 4; ++i) s->theta[i] = 0.0;
    for (i = 0; i < 16; ++i) s->gamma[i] = 0.0;
{init_ff}    s->zy[0] = y0; s->zy[1] = 0.0;
    s->zs[0] = s->zs[1] = s->zu[0] = s->zu[1] = 0.0;
    s->ym_prev = 0.0; s->up_last = 0.0;
    s->u_ff = s->u_fb = s->u_cmd = s->eps = 0.0;
    s->k = 0;
}}

double {P}_ctrl_step({P}_ctrl_state *s, double ym, double yd, double vd, double ad) {{
    const double vm = s->k == 0 ? 0.0 : (ym - s->ym_prev) / {P.upper()}_TS;
    const double ym_old = s->ym_prev, w = -(ym - yd);
    double ufb, uff, ucmd, u, sv = 0.0;
    (void)sv;
{unused}    s->ym_prev = ym;
    ufb = {P}_ss_output(&s->fb, w);
{ff_step}    ucmd = uff + ufb;
    u = ucmd < -{lim} ? -{lim} : (ucmd > {lim} ? {lim} : ucmd);
    {P}_ss_update(&s->fb, w, u - ucmd);
{est}    s->up_last = u;
    s->k += 1;
    s->u_ff = uff; s->u_fb = ufb; s->u_cmd = ucmd;
    return u;
}}

void {P}_ctrl_run({P}_ctrl_state *s, const double *ym, const double *yd, const double *vd,
                  const double *ad, double *u, long n) {{
    long k;
    for (k = 0; k < n; ++k) u[k] = {P}_ctrl_step(s, ym[k], yd[k], vd[k], ad[k]);
}}
"""
