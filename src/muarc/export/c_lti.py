"""C99 code of a discrete SISO controller: state space and second-order sections.

Generated functions (prefix ``P``, e.g. ``muarc_K``), ``double`` and ``float``
(suffix ``_f``) variants, no dynamic allocation, no library beyond ``<math.h>``::

    void   P_ss_init(P_ss_state *s);
    double P_ss_output(const P_ss_state *s, double w);       /* u = C x + D w        */
    void   P_ss_update(P_ss_state *s, double w, double excess); /* x = A x + B w + Baw e */
    double P_ss_step(P_ss_state *s, double w);               /* output, then update   */
    void   P_ss_run(P_ss_state *s, const double *w, double *u, long n);

    void   P_sos_init(P_sos_state *s);
    double P_sos_step(P_sos_state *s, double w);             /* cascade, DF2T         */
    void   P_sos_run(P_sos_state *s, const double *w, double *u, long n);

``w = yd - y`` (m); ``excess = u_applied - u_cmd`` drives the anti-windup input
``Baw`` (zero unless the controller has one).  The state-space update follows the
operation order of :class:`muarc.controllers.DiscreteLTI`; the sections are the
direct form II transposed of :func:`scipy.signal.sosfilt` (same operation order),
with sections from :func:`scipy.signal.zpk2sos` of the controller's poles, zeros
and gain.  Coefficients are printed with 17 significant digits (``double``: exact)
or 9 (``float``: exact for the rounded value).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from muarc.controllers.discrete import DiscreteLTI
from muarc.export.errors import ExportError

__all__ = ["controller_sos", "lti_header", "lti_source"]


def controller_sos(K: DiscreteLTI) -> np.ndarray:
    """Second-order sections ``[b0, b1, b2, 1, a1, a2]`` of the discrete controller.

    Examples
    --------
    >>> from muarc.controllers import DiscreteLTI
    >>> sos = controller_sos(DiscreteLTI(A=[[0.5]], B=[1.0], C=[2.0], D=1.0, Ts=1e-3))
    >>> sos.round(6).tolist()
    [[1.0, 1.5, 0.0, 1.0, -0.5, 0.0]]
    """
    n = K.n_states
    if n == 0:
        return np.array([[K.D, 0.0, 0.0, 1.0, 0.0, 0.0]])
    z, p, k = signal.ss2zpk(K.A, K.B.reshape(n, 1), K.C.reshape(1, n), [[K.D]])
    z = z[np.isfinite(z)]
    if not np.isfinite(k) or k == 0:
        raise ExportError(f"controller {K.name!r} has gain {k}: no second-order sections")
    # equal numbers of zeros and poles (zeros at z = 0 complete a strictly proper K)
    z = np.concatenate([z, np.zeros(max(len(p) - len(z), 0))])
    sos = signal.zpk2sos(z, p, k, pairing="nearest")
    return np.asarray(sos, float)


def _lit(v: float, fl: bool) -> str:
    if not np.isfinite(v):
        raise ExportError(f"non-finite coefficient {v!r}")
    s = f"{np.float32(v).item():.9g}" if fl else f"{float(v):.17g}"
    s = s if any(c in s for c in ".e") else s + ".0"
    return s + "f" if fl else s


def _arr1(name: str, v: np.ndarray, ty: str, fl: bool) -> str:
    if v.size == 0:
        return f"/* {name}: empty */"
    return f"static const {ty} {name}[{v.size}] = {{{', '.join(_lit(x, fl) for x in v)}}};"


def _arr2(name: str, m: np.ndarray, ty: str, fl: bool) -> str:
    if m.size == 0:
        return f"/* {name}: empty */"
    rows = ",\n    ".join("{" + ", ".join(_lit(x, fl) for x in r) + "}" for r in m)
    return f"static const {ty} {name}[{m.shape[0]}][{m.shape[1]}] = {{\n    {rows}\n}};"


def lti_header(prefix: str, K: DiscreteLTI, n_sos: int) -> str:
    """Declarations of the state-space and section variants (part of the header)."""
    P, U = prefix, prefix.upper()
    n = max(K.n_states, 1)
    return f"""
/* ---- feedback controller: w = yd - y [m] -> u ---------------------------------- */
#define {U}_TS {_lit(K.Ts, False)}  /* sampling period [s] */
#define {U}_NX {K.n_states}  /* states of the state-space form */
#define {U}_NSOS {n_sos}  /* second-order sections */

typedef struct {{ double x[{n}]; }} {P}_ss_state;
typedef struct {{ float x[{n}]; }} {P}_ss_f_state;
typedef struct {{ double z[{n_sos}][2]; }} {P}_sos_state;
typedef struct {{ float z[{n_sos}][2]; }} {P}_sos_f_state;

void {P}_ss_init({P}_ss_state *s);
double {P}_ss_output(const {P}_ss_state *s, double w);
void {P}_ss_update({P}_ss_state *s, double w, double excess);
double {P}_ss_step({P}_ss_state *s, double w);
void {P}_ss_run({P}_ss_state *s, const double *w, double *u, long n);

void {P}_ss_f_init({P}_ss_f_state *s);
float {P}_ss_f_output(const {P}_ss_f_state *s, float w);
void {P}_ss_f_update({P}_ss_f_state *s, float w, float excess);
float {P}_ss_f_step({P}_ss_f_state *s, float w);
void {P}_ss_f_run({P}_ss_f_state *s, const float *w, float *u, long n);

void {P}_sos_init({P}_sos_state *s);
double {P}_sos_step({P}_sos_state *s, double w);
void {P}_sos_run({P}_sos_state *s, const double *w, double *u, long n);

void {P}_sos_f_init({P}_sos_f_state *s);
float {P}_sos_f_step({P}_sos_f_state *s, float w);
void {P}_sos_f_run({P}_sos_f_state *s, const float *w, float *u, long n);

unsigned long {P}_sizeof_state(int which);  /* 0 ss, 1 ss_f, 2 sos, 3 sos_f, 4 ctrl */
"""


def _ss_source(P: str, K: DiscreteLTI, fl: bool) -> str:
    ty = "float" if fl else "double"
    sfx = "_f" if fl else ""
    S = f"{P}_ss{sfx}"
    n = K.n_states
    consts = "\n".join([
        _arr2(f"{S}_A", K.A, ty, fl), _arr1(f"{S}_B", K.B, ty, fl),
        _arr1(f"{S}_C", K.C, ty, fl), _arr1(f"{S}_Baw", K.Baw, ty, fl),
        f"static const {ty} {S}_D = {_lit(K.D, fl)};",
    ])  # fmt: skip
    if n == 0:
        out_body = f"    (void)s;\n    return {S}_D * w;"
        upd_body = "    (void)s; (void)w; (void)excess;"
        init_body = "    s->x[0] = 0;"
    else:
        out_body = (f"    {ty} acc = 0;\n    int j;\n    for (j = 0; j < {n}; ++j) acc += "
                    f"{S}_C[j] * s->x[j];\n    return acc + {S}_D * w;")  # fmt: skip
        upd_body = (
            f"    {ty} xn[{n}];\n    int i, j;\n    for (i = 0; i < {n}; ++i) {{\n"
            f"        {ty} acc = 0;\n"
            f"        for (j = 0; j < {n}; ++j) acc += {S}_A[i][j] * s->x[j];\n"
            f"        xn[i] = (acc + {S}_B[i] * w) + {S}_Baw[i] * excess;\n    }}\n"
            f"    for (i = 0; i < {n}; ++i) s->x[i] = xn[i];"
        )
        init_body = f"    int i;\n    for (i = 0; i < {n}; ++i) s->x[i] = 0;"
    return f"""
{consts}

void {S}_init({S}_state *s) {{
{init_body}
}}

{ty} {S}_output(const {S}_state *s, {ty} w) {{
{out_body}
}}

void {S}_update({S}_state *s, {ty} w, {ty} excess) {{
{upd_body}
}}

{ty} {S}_step({S}_state *s, {ty} w) {{
    {ty} u = {S}_output(s, w);
    {S}_update(s, w, 0);
    return u;
}}

void {S}_run({S}_state *s, const {ty} *w, {ty} *u, long n) {{
    long k;
    for (k = 0; k < n; ++k) u[k] = {S}_step(s, w[k]);
}}
"""


def _sos_source(P: str, sos: np.ndarray, fl: bool) -> str:
    ty = "float" if fl else "double"
    sfx = "_f" if fl else ""
    S = f"{P}_sos{sfx}"
    m = sos.shape[0]
    coef = _arr2(f"{S}_c", sos[:, [0, 1, 2, 4, 5]], ty, fl)
    return f"""
/* sections [b0, b1, b2, a1, a2] (a0 = 1), direct form II transposed */
{coef}

void {S}_init({S}_state *s) {{
    int i;
    for (i = 0; i < {m}; ++i) {{ s->z[i][0] = 0; s->z[i][1] = 0; }}
}}

{ty} {S}_step({S}_state *s, {ty} w) {{
    {ty} x = w;
    int i;
    for (i = 0; i < {m}; ++i) {{
        const {ty} *c = {S}_c[i];
        {ty} y = c[0] * x + s->z[i][0];
        s->z[i][0] = (c[1] * x - c[3] * y) + s->z[i][1];
        s->z[i][1] = c[2] * x - c[4] * y;
        x = y;
    }}
    return x;
}}

void {S}_run({S}_state *s, const {ty} *w, {ty} *u, long n) {{
    long k;
    for (k = 0; k < n; ++k) u[k] = {S}_step(s, w[k]);
}}
"""


def lti_source(prefix: str, K: DiscreteLTI, sos: np.ndarray, *, fl: bool, form: str) -> str:
    """Definitions of one variant (``form`` "ss" or "sos", ``fl`` for float)."""
    if form == "ss":
        return _ss_source(prefix, K, fl)
    if form == "sos":
        return _sos_source(prefix, sos, fl)
    raise ExportError(f"form must be 'ss' or 'sos', got {form!r}")
