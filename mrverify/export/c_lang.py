"""The C99 library of an export: ``mrverify_cert.h`` and ``mrverify_cert.c``.

No dependency beyond libc and libm. Every certified number is a hex float literal (the double
the runtime uses, bit for bit). The plan monitor follows ``mrverify/runtime/MONITOR.md``
operation for operation (round to nearest, then one ``nextafter`` step outward on each end);
compile with ``-std=c99 -ffp-contract=off`` and without ``-ffast-math`` so that no product is
fused into an fma and no comparison is reassociated. The low level is the one-input closed form
of :meth:`mrverify.control.low_level.cbf_qp.CbfQp._solve_closed_form`, written statement for
statement as the compiled kernel's (:mod:`mrverify.loop._kernel_source`), with the row
evaluator translated from the controller's own text (:mod:`mrverify.export.evaluator`).
"""

from __future__ import annotations

from mrverify.export.certified import ExportInputs
from mrverify.export.evaluator import c_double, c_rows

__all__ = ["c_header", "c_source"]

KIND_CODES = {"state": 0, "input": 1, "terminal": 2}

_HEADER = """\
/*
 * mrverify_cert.h -- a certified multi-rate safety controller, exported by mrverify {version}.
 *
 * Design {design_name}; certificate SHA-256 {cert_sha}; design SHA-256 {design_sha}.
 * C99, libc and libm only. Compile mrverify_cert.c with -std=c99 -ffp-contract=off and without
 * -ffast-math (the monitor's outward rounding needs IEEE binary64 in round-to-nearest, each
 * operation rounded once).
 *
 * Deployment: at each planner period, any QP solver proposes a plan v_0..v_N (the tube MPC's
 * nominal inputs) from the measured state x. mrv_monitor() decides whether the certified
 * constraints hold for that plan; a plan it refuses is never applied: mrv_fallback() gives
 * the certified shifted plan instead. The applied planner input v_0 + K x is held for one
 * period, during which mrv_low_level() runs at the low-level rate.
 */
#ifndef MRVERIFY_CERT_H
#define MRVERIFY_CERT_H

/* Dimensions: states, inputs, horizon N, inputs per plan (N + 1), monitor rows. */
#define MRV_N {n}
#define MRV_D {d}
#define MRV_HORIZON {horizon}
#define MRV_INPUTS {inputs}
#define MRV_ROWS {rows}
/* Widest row of the monitor table (max(MRV_N, MRV_D)); rows are padded with zeros. */
#define MRV_WIDTH {width}
/* Number of values mrv_qp_rows() writes (CLF row, CBF rows, then V, h_e[, h_x]). */
#define MRV_QP_VALUES {qp_values}
/* Hard (CBF) rows of the low level: {qp_names}. */
#define MRV_QP_HARD_ROWS {qp_m}

/* mrv_monitor() results other than a row index. */
#define MRV_ACCEPT (-1L)
#define MRV_NOT_FINITE (-2L)

/* Row kinds of mrv_row_kind[]. */
#define MRV_KIND_STATE 0     /* c x_bar_k <= rhs: a row of X = X_d intersect S_x, tightened */
#define MRV_KIND_INPUT 1     /* a (v_k + K x_bar_k) <= rhs: a row of V, tightened */
#define MRV_KIND_TERMINAL 2  /* f x_bar_N <= rhs: a row of X_F, tightened */

/* Low-level status codes (mrv_low_level() return values). */
#define MRV_LL_OPTIMAL 0     /* the QP's optimum */
#define MRV_LL_INFEASIBLE 1  /* the CBF rows conflict: least-violation input (U kept) */
#define MRV_LL_NONFINITE 2   /* a row is not finite at this point: u = 0 */

/* Lowercase hex SHA-256 of the certificate file and of the design file it certifies. */
extern const char mrv_certificate_sha256[65];
extern const char mrv_design_sha256[65];

/* The certified model, as intervals of doubles (lo <= exact <= hi), row-major:
 * A_K = T (A_bar + B_bar K) (MRV_N x MRV_N), B_K = T B_bar (MRV_N x MRV_D), K (MRV_D x MRV_N). */
extern const double mrv_A_K_lo[MRV_N][MRV_N], mrv_A_K_hi[MRV_N][MRV_N];
extern const double mrv_B_K_lo[MRV_N][MRV_D], mrv_B_K_hi[MRV_N][MRV_D];
extern const double mrv_K_lo[MRV_D][MRV_N], mrv_K_hi[MRV_D][MRV_N];
/* K rounded to nearest (the fallback's v_bar + K x). */
extern const double mrv_K[MRV_D][MRV_N];

/* The monitor's row table, in checking order: for k = 0..N the state rows then the input
 * rows, then the terminal rows (k = N). Row r holds iff hi(coefficients . vector) <= rhs[r],
 * with the coefficients as intervals [mrv_row_lo[r][j], mrv_row_hi[r][j]], j < mrv_row_len[r];
 * rhs = the exact certified right-hand side b - s_k(c), rounded down. mrv_row_index[r] is the
 * row's index in the certificate's X, V or X_F. */
extern const int mrv_row_k[MRV_ROWS];
extern const int mrv_row_kind[MRV_ROWS];
extern const int mrv_row_index[MRV_ROWS];
extern const int mrv_row_len[MRV_ROWS];
extern const double mrv_row_lo[MRV_ROWS][MRV_WIDTH];
extern const double mrv_row_hi[MRV_ROWS][MRV_WIDTH];
extern const double mrv_row_rhs[MRV_ROWS];

/* The input set V as mrv_V_rows[i] * v <= mrv_V_rhs[i] (one input). */
#define MRV_V_ROWS {v_rows}
extern const double mrv_V_rows[MRV_V_ROWS];
extern const double mrv_V_rhs[MRV_V_ROWS];

/* Low-level constants: U = [MRV_U_LO, MRV_U_HI], the CLF slack weight c1, the sampled-data
 * margin nu already subtracted from every CBF row's right-hand side. */
extern const double mrv_u_lo, mrv_u_hi, mrv_c1, mrv_margin;

/*
 * mrv_monitor: decide a plan.
 *   x      the measured (reset) state, MRV_N doubles;
 *   v      the plan's nominal inputs v_0..v_N, MRV_INPUTS * MRV_D doubles (v[k * MRV_D + i]);
 *   upper  if not NULL and a row fails, receives its upper bound hi(coefficients . vector).
 * Returns MRV_ACCEPT when every row is proved for every A_K, B_K, K in their intervals along
 * the exact roll-out x_bar_0 = x, x_bar_{{k+1}} = A_K x_bar_k + B_K v_k; MRV_NOT_FINITE when x
 * or v has a non-finite entry (refused); otherwise the index of the first failing row.
 * Interval arithmetic: each operation in round-to-nearest, then nextafter one step outward.
 */
long mrv_monitor(const double x[MRV_N], const double v[MRV_INPUTS * MRV_D], double *upper);

/*
 * mrv_fallback: the certified shifted plan, for a plan the monitor refused (or a failed solve).
 *   prev   the last accepted plan, MRV_INPUTS * MRV_D doubles, or NULL when there is none;
 *   j      whole planner periods since prev was accepted (j >= 0);
 *   x      the measured state;
 *   tail   receives the shifted plan prev[j..N] padded with zeros (MRV_INPUTS * MRV_D), the
 *          nominal inputs whose roll-out from x the caller may pass to mrv_monitor();
 *   v_out  receives the planner input to apply, tail_0 + K x (MRV_D doubles).
 * Returns 0; 1 when there is no previous plan (tail = 0, v_out = 0); 2 when the plan is
 * exhausted (j > N: v_out = K x, the terminal law); 4 is added when tail_0 + K x left V and
 * was projected onto it (clipped to V's interval).
 */
int mrv_fallback(const double *prev, long j, const double x[MRV_N],
                 double tail[MRV_INPUTS * MRV_D], double v_out[MRV_D]);

/*
 * mrv_qp_rows: the low level's rows at (x, x_bar, v) as the certified controller evaluates
 * them, out[0..MRV_QP_VALUES-1] = clf_a, clf_b, then (a_i, b_i) per hard row ({qp_names}),
 * then V, h_e[, h_x]. The QP is min u^2 + c1 gamma^2 s.t. clf_a u - gamma <= clf_b,
 * a_i u <= b_i, u in U.
 */
void mrv_qp_rows(const double x[MRV_N], const double xbar[MRV_N], const double v[MRV_D],
                 double out[MRV_QP_VALUES]);

/*
 * mrv_low_level: the CLF-CBF QP for one input, solved in closed form (the clipped minimiser
 * of the piecewise-quadratic cost over the interval the hard rows and U leave).
 *   x, xbar  the plant's state and the planner's nominal state (MRV_N each); v the held
 *            planner input (MRV_D); u, gamma receive the input and the CLF slack.
 * Returns MRV_LL_OPTIMAL, MRV_LL_INFEASIBLE (then u is the least-violation input) or
 * MRV_LL_NONFINITE (then u = 0, gamma = NAN). The plant receives v + u.
 */
int mrv_low_level(const double x[MRV_N], const double xbar[MRV_N], const double v[MRV_D],
                  double *u, double *gamma);

#endif /* MRVERIFY_CERT_H */
"""

_MONITOR = """
typedef struct {
    double lo, hi;
} mrv_iv;

static double mrv_down1(double y) { return nextafter(y, -INFINITY); }
static double mrv_up1(double y) { return nextafter(y, INFINITY); }

static mrv_iv mrv_point(double y)
{
    mrv_iv r;
    r.lo = y;
    r.hi = y;
    return r;
}

static mrv_iv mrv_add(mrv_iv a, mrv_iv b)
{
    mrv_iv r;
    r.lo = mrv_down1(a.lo + b.lo);
    r.hi = mrv_up1(a.hi + b.hi);
    return r;
}

/* the four products in the order a*c, a*d, b*c, b*d; min/max keep the first of equals */
static mrv_iv mrv_mul(mrv_iv x, mrv_iv y)
{
    double p[4];
    double mn, mx;
    int i;
    mrv_iv r;
    p[0] = x.lo * y.lo;
    p[1] = x.lo * y.hi;
    p[2] = x.hi * y.lo;
    p[3] = x.hi * y.hi;
    mn = p[0];
    mx = p[0];
    for (i = 1; i < 4; i++) {
        if (p[i] < mn)
            mn = p[i];
        if (p[i] > mx)
            mx = p[i];
    }
    r.lo = mrv_down1(mn);
    r.hi = mrv_up1(mx);
    return r;
}

/* dot(row, vec), left to right from [0, 0] */
static mrv_iv mrv_dot(const double *lo, const double *hi, const mrv_iv *vec, int len)
{
    mrv_iv s = mrv_point(0.0);
    mrv_iv c;
    int j;
    for (j = 0; j < len; j++) {
        c.lo = lo[j];
        c.hi = hi[j];
        s = mrv_add(s, mrv_mul(c, vec[j]));
    }
    return s;
}

long mrv_monitor(const double x[MRV_N], const double v[MRV_INPUTS * MRV_D], double *upper)
{
    mrv_iv xs[MRV_INPUTS][MRV_N];
    mrv_iv us[MRV_INPUTS][MRV_D];
    mrv_iv vk[MRV_D];
    int i, k;
    long r;
    for (i = 0; i < MRV_N; i++)
        if (!isfinite(x[i]))
            return MRV_NOT_FINITE;
    for (i = 0; i < MRV_INPUTS * MRV_D; i++)
        if (!isfinite(v[i]))
            return MRV_NOT_FINITE;
    for (i = 0; i < MRV_N; i++)
        xs[0][i] = mrv_point(x[i]);
    for (k = 0; k < MRV_INPUTS; k++) {
        for (i = 0; i < MRV_D; i++)
            vk[i] = mrv_point(v[k * MRV_D + i]);
        for (i = 0; i < MRV_D; i++)     /* u_k = add(v_k, K x_bar_k) */
            us[k][i] = mrv_add(vk[i], mrv_dot(mrv_K_lo[i], mrv_K_hi[i], xs[k], MRV_N));
        if (k < MRV_HORIZON)            /* x_bar_{k+1} = add(A_K x_bar_k, B_K v_k) */
            for (i = 0; i < MRV_N; i++)
                xs[k + 1][i] = mrv_add(mrv_dot(mrv_A_K_lo[i], mrv_A_K_hi[i], xs[k], MRV_N),
                                       mrv_dot(mrv_B_K_lo[i], mrv_B_K_hi[i], vk, MRV_D));
    }
    for (r = 0; r < MRV_ROWS; r++) {
        const mrv_iv *vec = mrv_row_kind[r] == MRV_KIND_INPUT ? us[mrv_row_k[r]] : xs[mrv_row_k[r]];
        mrv_iv s = mrv_dot(mrv_row_lo[r], mrv_row_hi[r], vec, mrv_row_len[r]);
        if (!(s.hi <= mrv_row_rhs[r])) {
            if (upper != 0)
                *upper = s.hi;
            return r;
        }
    }
    return MRV_ACCEPT;
}

int mrv_fallback(const double *prev, long j, const double x[MRV_N],
                 double tail[MRV_INPUTS * MRV_D], double v_out[MRV_D])
{
    int i, c, flags = 0;
    long k;
    for (i = 0; i < MRV_INPUTS * MRV_D; i++)
        tail[i] = 0.0;
    if (prev == 0 || j < 0) {
        for (i = 0; i < MRV_D; i++)
            v_out[i] = 0.0;
        return 1;
    }
    if (j > MRV_HORIZON)
        flags = 2;
    else
        for (k = j; k < MRV_INPUTS; k++)
            for (i = 0; i < MRV_D; i++)
                tail[(k - j) * MRV_D + i] = prev[k * MRV_D + i];
    for (i = 0; i < MRV_D; i++) {
        double s = 0.0;
        for (c = 0; c < MRV_N; c++)
            s += mrv_K[i][c] * x[c];
        v_out[i] = tail[i] + s;
    }
    /* outside V (V's rows at k = 0): project onto V's interval */
    {
        int out = 0;
        double lo = -INFINITY, hi = INFINITY, q;
        for (i = 0; i < MRV_V_ROWS; i++) {
            if (mrv_V_rows[i] * v_out[0] > mrv_V_rhs[i])
                out = 1;
            if (mrv_V_rows[i] > 0.0) {
                q = mrv_V_rhs[i] / mrv_V_rows[i];
                if (q < hi)
                    hi = q;
            } else if (mrv_V_rows[i] < 0.0) {
                q = mrv_V_rhs[i] / mrv_V_rows[i];
                if (q > lo)
                    lo = q;
            }
        }
        if (out) {
            if (lo > v_out[0])
                v_out[0] = lo;
            if (hi < v_out[0])
                v_out[0] = hi;
            flags += 4;
        }
    }
    return flags;
}
"""

# The closed form, statement for statement as the compiled kernel's _QP_HELPERS
# (mrverify/loop/_kernel_source.py), which mirror cbf_closed_form.py and CbfQp._solve_closed_form.
_PYMINMAX = {
    "mrv_pymin": "static double mrv_pymin(double a, double b) { return b < a ? b : a; }\n",
    "mrv_pymax": "static double mrv_pymax(double a, double b) { return b > a ? b : a; }\n",
}

_LOW_LEVEL = """
static int mrv_interval(const double *ra, const double *rb, double lo, double hi, double relax,
                        double *lo_out, double *hi_out)
{
    int ok = 1, i;
    for (i = 0; i < MRV_QP_HARD_ROWS; i++) {
        double a = ra[i], b = rb[i] + relax, r;
        if (a > 0.0) {
            r = b / a;
            if (r < hi)
                hi = r;
        } else if (a < 0.0) {
            r = b / a;
            if (r > lo)
                lo = r;
        } else if (b < 0.0) {
            ok = 0;
        }
    }
    *lo_out = lo;
    *hi_out = hi;
    return ok && lo <= hi;
}

static double mrv_solve_1d(double a_V, double b_V, double lo, double hi, double *gamma)
{
    double m0 = 0.0 < b_V ? 0.0 : b_V;
    double u0 = mrv_c1 * a_V * m0 / (1.0 + mrv_c1 * a_V * a_V);
    double u = lo > u0 ? lo : u0;
    double g;
    if (hi < u)
        u = hi;
    g = a_V * u - b_V;
    *gamma = g > 0.0 ? g : 0.0;
    return u;
}

static double mrv_lv_value(double c, const double *ra, const double *rb, double floor_,
                           double lo, double hi, double *c_out)
{
    int first = 1, i;
    double val = floor_;
    if (lo > c)
        c = lo;
    if (hi < c)
        c = hi;
    for (i = 0; i < MRV_QP_HARD_ROWS; i++) {
        if (ra[i] != 0.0) {
            double s = ra[i] * c - rb[i];
            if (first || s > val)
                val = s;
            first = 0;
        }
    }
    if (first)
        val = floor_;
    else if (floor_ > val)
        val = floor_;
    *c_out = c;
    return val;
}

static double mrv_least_violation(const double *ra, const double *rb, double lo, double hi,
                                  double *arg_out)
{
    double floor_ = -INFINITY, best = INFINITY, arg;
    double cands[2 + MRV_QP_HARD_ROWS + MRV_QP_HARD_ROWS * MRV_QP_HARD_ROWS];
    int seen = 0, k = 0, i, j, q;
    for (i = 0; i < MRV_QP_HARD_ROWS; i++) {
        if (ra[i] == 0.0) {
            double f = -rb[i];
            if (!seen || f > floor_)
                floor_ = f;
            seen = 1;
        }
    }
    if (isfinite(lo))
        cands[k++] = lo;
    if (isfinite(hi))
        cands[k++] = hi;
    for (i = 0; i < MRV_QP_HARD_ROWS; i++) {
        double ai = ra[i], bi = rb[i];
        if (ai == 0.0)
            continue;
        if (isfinite(floor_))
            cands[k++] = (bi + floor_) / ai;
        for (j = i + 1; j < MRV_QP_HARD_ROWS; j++) {
            double aj = ra[j], bj = rb[j];
            if (aj != 0.0 && (ai > 0.0) != (aj > 0.0))
                cands[k++] = (bi - bj) / (ai - aj);
        }
    }
    arg = !(lo > 0.0) ? 0.0 : lo;
    if (hi < arg)
        arg = hi;
    for (q = 0; q < k; q++) {
        double c, val = mrv_lv_value(cands[q], ra, rb, floor_, lo, hi, &c);
        if (val < best) {
            best = val;
            arg = c;
        }
    }
    *arg_out = arg;
    return best == INFINITY ? floor_ : best;
}

int mrv_low_level(const double x[MRV_N], const double xbar[MRV_N], const double v[MRV_D],
                  double *u, double *gamma)
{
    double vals[MRV_QP_VALUES];
    double ra[MRV_QP_HARD_ROWS], rb[MRV_QP_HARD_ROWS];
    double s = 0.0, lo, hi, g, t, u_lv, a_V, b_V;
    int i;
    mrv_qp_rows(x, xbar, v, vals);
    for (i = 0; i < MRV_QP_VALUES; i++)
        s += vals[i];
    if (!isfinite(s)) {
        *u = 0.0;
        *gamma = NAN;
        return MRV_LL_NONFINITE;
    }
    a_V = vals[0];
    b_V = vals[1];
    for (i = 0; i < MRV_QP_HARD_ROWS; i++) {
        ra[i] = vals[2 + 2 * i];
        rb[i] = vals[3 + 2 * i];
    }
    if (mrv_interval(ra, rb, mrv_u_lo, mrv_u_hi, 0.0, &lo, &hi)) {
        *u = mrv_solve_1d(a_V, b_V, lo, hi, gamma);
        return MRV_LL_OPTIMAL;
    }
    t = mrv_least_violation(ra, rb, mrv_u_lo, mrv_u_hi, &u_lv);
    if (mrv_interval(ra, rb, mrv_u_lo, mrv_u_hi, t + 1e-12 * (1.0 + fabs(t)), &lo, &hi))
        *u = mrv_solve_1d(a_V, b_V, lo, hi, &g);
    else
        *u = u_lv;
    g = a_V * *u - b_V;
    *gamma = g > 0.0 ? g : 0.0;
    return MRV_LL_INFEASIBLE;
}
"""


def _arr(values) -> str:
    return "{" + ", ".join(c_double(v) for v in values) + "}"


def _mat(rows) -> str:
    return "{" + ", ".join(_arr(r) for r in rows) + "}"


def c_header(inp: ExportInputs, version: str) -> str:
    """The text of ``mrverify_cert.h``."""
    t, qp = inp.table, inp.form
    return _HEADER.format(
        version=version, design_name=inp.comment_name, cert_sha=t.certificate_sha256,
        design_sha=t.design_sha256, n=t.n, d=t.d, horizon=t.horizon, inputs=t.inputs,
        rows=len(t.rows), width=max(t.n, t.d), qp_values=len(qp.rows.layout),
        qp_names=", ".join(qp.rows.names), qp_m=len(qp.rows.names), v_rows=len(inp.V_rows))


def c_source(inp: ExportInputs) -> str:
    """The text of ``mrverify_cert.c``."""
    t, form = inp.table, inp.form
    width = max(t.n, t.d)
    rows_fn, count = c_rows(form.evaluator, "mrv_qp_rows_flat")
    if count != len(form.rows.layout):
        raise ValueError(f"the row evaluator returns {count} values, its layout has "
                         f"{len(form.rows.layout)}")
    helpers = "".join(text for name, text in _PYMINMAX.items() if name in rows_fn)
    lo = [[c[0] for c in r.coeffs] + [0.0] * (width - len(r.coeffs)) for r in t.rows]
    hi = [[c[1] for c in r.coeffs] + [0.0] * (width - len(r.coeffs)) for r in t.rows]
    labels = "\n".join(f" *   {i:4d}  {r.label}: rhs = round_down({r.rhs_exact})"
                       for i, r in enumerate(t.rows))
    ints = lambda values: "{" + ", ".join(str(v) for v in values) + "}"  # noqa: E731
    parts = [
        "/* mrverify_cert.c -- generated by `mrverify export`; see mrverify_cert.h. "
        "Do not edit. */\n",
        "#include <math.h>\n#include \"mrverify_cert.h\"\n\n",
        f'const char mrv_certificate_sha256[65] = "{t.certificate_sha256}";\n',
        f'const char mrv_design_sha256[65] = "{t.design_sha256}";\n\n',
        f"const double mrv_A_K_lo[MRV_N][MRV_N] = {_mat([[e[0] for e in r] for r in t.A_K])};\n",
        f"const double mrv_A_K_hi[MRV_N][MRV_N] = {_mat([[e[1] for e in r] for r in t.A_K])};\n",
        f"const double mrv_B_K_lo[MRV_N][MRV_D] = {_mat([[e[0] for e in r] for r in t.B_K])};\n",
        f"const double mrv_B_K_hi[MRV_N][MRV_D] = {_mat([[e[1] for e in r] for r in t.B_K])};\n",
        f"const double mrv_K_lo[MRV_D][MRV_N] = {_mat([[e[0] for e in r] for r in t.K])};\n",
        f"const double mrv_K_hi[MRV_D][MRV_N] = {_mat([[e[1] for e in r] for r in t.K])};\n",
        f"const double mrv_K[MRV_D][MRV_N] = {_mat([inp.K_nearest])};\n\n",
        "/*\n * The rows, in checking order (index: step, kind, row; exact right-hand side):\n"
        f"{labels}\n */\n",
        f"const int mrv_row_k[MRV_ROWS] = {ints(r.k for r in t.rows)};\n",
        f"const int mrv_row_kind[MRV_ROWS] = {ints(KIND_CODES[r.kind] for r in t.rows)};\n",
        f"const int mrv_row_index[MRV_ROWS] = {ints(r.index for r in t.rows)};\n",
        f"const int mrv_row_len[MRV_ROWS] = {ints(len(r.coeffs) for r in t.rows)};\n",
        f"const double mrv_row_lo[MRV_ROWS][MRV_WIDTH] = {_mat(lo)};\n",
        f"const double mrv_row_hi[MRV_ROWS][MRV_WIDTH] = {_mat(hi)};\n",
        f"const double mrv_row_rhs[MRV_ROWS] = {_arr([r.rhs for r in t.rows])};\n\n",
        f"const double mrv_V_rows[MRV_V_ROWS] = {_arr(inp.V_rows)};\n",
        f"const double mrv_V_rhs[MRV_V_ROWS] = {_arr(inp.V_rhs)};\n\n",
        f"const double mrv_u_lo = {c_double(form.ulo)};\n",
        f"const double mrv_u_hi = {c_double(form.uhi)};\n",
        f"const double mrv_c1 = {c_double(form.c1)};\n",
        f"const double mrv_margin = {c_double(inp.margin)};\n",
        _MONITOR,
        "\n/* The row evaluator: the controller's own generated code, translated "
        "(a = x, xbar, v). */\n",
        helpers, rows_fn,
        "\nvoid mrv_qp_rows(const double x[MRV_N], const double xbar[MRV_N], "
        "const double v[MRV_D],\n"
        "                 double out[MRV_QP_VALUES])\n{\n"
        "    double a[2 * MRV_N + MRV_D];\n    int i;\n"
        "    for (i = 0; i < MRV_N; i++) {\n        a[i] = x[i];\n"
        "        a[MRV_N + i] = xbar[i];\n    }\n"
        "    for (i = 0; i < MRV_D; i++)\n        a[2 * MRV_N + i] = v[i];\n"
        "    mrv_qp_rows_flat(a, out);\n}\n",
        _LOW_LEVEL,
    ]
    return "".join(parts)
