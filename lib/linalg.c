/*
 * linalg.c: small dense linear algebra (linalg.h): Cholesky, Householder
 * least squares, row-by-row Givens least squares, one-sided Jacobi SVD, Jacobi symmetric eigen, the polar
 * factor of a 3 x 2 matrix, and 3 x 3 helpers.
 */
#include <math.h>

#include "linalg.h"

#define JACOBI_MAX_SWEEPS 60
#define JACOBI_MAX_N 16

/* Columns j and k of the rows x n matrix a become (c a_j - s a_k, s a_j + c a_k):
 * a Jacobi/Givens rotation applied from the right. */
static void rotate_cols(double *a, int rows, int n, int j, int k, double c, double s)
{
    int i;
    for (i = 0; i < rows; i++) {
        double x = a[i * n + j], y = a[i * n + k];
        a[i * n + j] = c * x - s * y;
        a[i * n + k] = s * x + c * y;
    }
}

/* Swaps columns j and k of the rows x n matrix a. */
static void swap_cols(double *a, int rows, int n, int j, int k)
{
    int i;
    for (i = 0; i < rows; i++) {
        double t = a[i * n + j];
        a[i * n + j] = a[i * n + k];
        a[i * n + k] = t;
    }
}

int rectcal_la_cholesky(double *a, int n)
{
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0.0) || !isfinite(d))
            return -1;
        d = sqrt(d);
        a[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double s = a[i * n + j];
            for (k = 0; k < j; k++)
                s -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = s / d;
        }
        for (k = j + 1; k < n; k++)
            a[j * n + k] = 0.0;
    }
    return 0;
}

void rectcal_la_cholesky_solve(const double *l, int n, double *b)
{
    int i, k;
    for (i = 0; i < n; i++) { /* L y = b */
        double s = b[i];
        for (k = 0; k < i; k++)
            s -= l[i * n + k] * b[k];
        b[i] = s / l[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) { /* L^T x = y */
        double s = b[i];
        for (k = i + 1; k < n; k++)
            s -= l[k * n + i] * b[k];
        b[i] = s / l[i * n + i];
    }
}

void rectcal_la_cholesky_invert(double *l, int n)
{
    int i, j, k;
    /* L^-1 in place, column by column: column j of L is last read while
     * column j of L^-1 is computed, so it can be overwritten then. */
    for (j = 0; j < n; j++) {
        l[j * n + j] = 1.0 / l[j * n + j];
        for (i = j + 1; i < n; i++) {
            double s = 0.0;
            for (k = j; k < i; k++)
                s += l[i * n + k] * l[k * n + j];
            l[i * n + j] = -s / l[i * n + i];
        }
    }
    /* (L L^T)^-1 = L^-T L^-1: inv[i][j] = sum_{k >= i} X[k][i] X[k][j]
     * (j <= i, X = L^-1). Row i reads rows >= i of X and its own entries
     * before overwriting them (the diagonal last), so it fits in place. */
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            double s = 0.0;
            for (k = i; k < n; k++)
                s += l[k * n + i] * l[k * n + j];
            l[i * n + j] = s;
        }
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++)
            l[i * n + j] = l[j * n + i];
}

int rectcal_la_lstsq(double *x, double *resid, double *a, double *b, int m, int n)
{
    int i, j, k;
    double maxnorm = 0.0;

    for (j = 0; j < n; j++) {
        double s = 0.0;
        for (i = 0; i < m; i++)
            s += a[i * n + j] * a[i * n + j];
        if (sqrt(s) > maxnorm)
            maxnorm = sqrt(s);
    }
    if (!(maxnorm > 0.0) || m < n)
        return -1;

    for (j = 0; j < n; j++) {
        /* Householder vector for column j, rows j..m-1. */
        double norm = 0.0, alpha, vtv, dot;
        for (i = j; i < m; i++)
            norm += a[i * n + j] * a[i * n + j];
        norm = sqrt(norm);
        if (!(norm > 1e-13 * maxnorm))
            return -1;
        alpha = a[j * n + j] > 0.0 ? -norm : norm;
        a[j * n + j] -= alpha; /* v = x - alpha e1, stored in place */
        vtv = 0.0;
        for (i = j; i < m; i++)
            vtv += a[i * n + j] * a[i * n + j];
        for (k = j + 1; k < n; k++) {
            dot = 0.0;
            for (i = j; i < m; i++)
                dot += a[i * n + j] * a[i * n + k];
            dot = 2.0 * dot / vtv;
            for (i = j; i < m; i++)
                a[i * n + k] -= dot * a[i * n + j];
        }
        dot = 0.0;
        for (i = j; i < m; i++)
            dot += a[i * n + j] * b[i];
        dot = 2.0 * dot / vtv;
        for (i = j; i < m; i++)
            b[i] -= dot * a[i * n + j];
        a[j * n + j] = alpha; /* R's diagonal */
    }
    for (j = n - 1; j >= 0; j--) {
        double s = b[j];
        for (k = j + 1; k < n; k++)
            s -= a[j * n + k] * x[k];
        x[j] = s / a[j * n + j];
    }
    if (resid) {
        double s = 0.0;
        for (i = n; i < m; i++)
            s += b[i] * b[i];
        *resid = sqrt(s);
    }
    return 0;
}

/* r is row-major (n+1) x (n+1): R in rows and columns 0..n-1, Q^T b in
 * column n, and r[n][n] accumulates the residual norm (the last rotation
 * of each row folds what is left of its b into it). */
void rectcal_la_givens_reset(rectcal_la_givens_t *q, int n)
{
    int i;
    q->n = n < 1 ? 1 : (n > RECTCAL_LA_GIVENS_MAX_N ? RECTCAL_LA_GIVENS_MAX_N : n);
    for (i = 0; i < (RECTCAL_LA_GIVENS_MAX_N + 1) * (RECTCAL_LA_GIVENS_MAX_N + 1); i++)
        q->r[i] = 0.0;
}

void rectcal_la_givens_add(rectcal_la_givens_t *q, const double *a, double b)
{
    int n = q->n, m = n + 1, i, j;
    double row[RECTCAL_LA_GIVENS_MAX_N + 1];
    for (j = 0; j < n; j++)
        row[j] = a[j];
    row[n] = b;
    for (i = 0; i <= n; i++) {
        double rii = q->r[i * m + i], x = row[i], h, c, s;
        if (x == 0.0)
            continue;
        h = sqrt(rii * rii + x * x);
        c = rii / h;
        s = x / h;
        q->r[i * m + i] = h;
        for (j = i + 1; j <= n; j++) {
            double t = q->r[i * m + j];
            q->r[i * m + j] = c * t + s * row[j];
            row[j] = c * row[j] - s * t;
        }
    }
}

int rectcal_la_givens_solve(double *x, const rectcal_la_givens_t *q)
{
    int n = q->n, m = n + 1, i, j;
    double big = 0.0;
    for (i = 0; i < n; i++)
        if (fabs(q->r[i * m + i]) > big)
            big = fabs(q->r[i * m + i]);
    if (!(big > 0.0))
        return -1;
    for (i = n - 1; i >= 0; i--) {
        double s = q->r[i * m + n], d = q->r[i * m + i];
        for (j = i + 1; j < n; j++)
            s -= q->r[i * m + j] * x[j];
        x[i] = (fabs(d) > 1e-13 * big) ? s / d : 0.0;
    }
    return 0;
}

double rectcal_la_givens_resid(const rectcal_la_givens_t *q)
{
    return fabs(q->r[q->n * (q->n + 1) + q->n]);
}

int rectcal_la_svd(double *a, double *s, double *v, int m, int n)
{
    int i, j, k, sweep, rotated = 1;

    if (n < 1 || n > JACOBI_MAX_N || m < n)
        return -1;
    for (i = 0; i < m * n; i++)
        if (!isfinite(a[i]))
            return -1;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            v[i * n + j] = (i == j) ? 1.0 : 0.0;

    /* Orthogonalise pairs of columns until every pair is orthogonal to
     * working precision: |a_j . a_k| <= eps sqrt(|a_j|^2 |a_k|^2). */
    for (sweep = 0; sweep < JACOBI_MAX_SWEEPS && rotated; sweep++) {
        rotated = 0;
        for (j = 0; j < n - 1; j++)
            for (k = j + 1; k < n; k++) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0, zeta, t, c, sn;
                for (i = 0; i < m; i++) {
                    alpha += a[i * n + j] * a[i * n + j];
                    beta += a[i * n + k] * a[i * n + k];
                    gamma += a[i * n + j] * a[i * n + k];
                }
                if (!(fabs(gamma) > 2.2e-16 * sqrt(alpha * beta)))
                    continue;
                rotated = 1;
                zeta = (beta - alpha) / (2.0 * gamma);
                t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                c = 1.0 / sqrt(1.0 + t * t);
                sn = c * t;
                rotate_cols(a, m, n, j, k, c, sn);
                rotate_cols(v, n, n, j, k, c, sn);
            }
    }
    if (rotated)
        return -1;

    for (j = 0; j < n; j++) {
        double nrm = 0.0;
        for (i = 0; i < m; i++)
            nrm += a[i * n + j] * a[i * n + j];
        nrm = sqrt(nrm);
        s[j] = nrm;
        if (nrm > 0.0)
            for (i = 0; i < m; i++)
                a[i * n + j] /= nrm;
    }
    /* Sort decreasing (selection sort; n is small). */
    for (j = 0; j < n - 1; j++) {
        int best = j;
        for (k = j + 1; k < n; k++)
            if (s[k] > s[best])
                best = k;
        if (best != j) {
            double t = s[j];
            s[j] = s[best];
            s[best] = t;
            swap_cols(a, m, n, j, best);
            swap_cols(v, n, n, j, best);
        }
    }
    return 0;
}

int rectcal_la_sym_eig(double *w, double *v, double *a, int n)
{
    int i, j, p, q, sweep;
    double vbuf[JACOBI_MAX_N * JACOBI_MAX_N];
    double *vv = v ? v : vbuf;

    if (n < 1 || n > JACOBI_MAX_N)
        return -1;
    for (i = 0; i < n * n; i++)
        if (!isfinite(a[i]))
            return -1;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            vv[i * n + j] = (i == j) ? 1.0 : 0.0;

    for (sweep = 0; sweep < JACOBI_MAX_SWEEPS; sweep++) {
        double off = 0.0, diag = 0.0;
        for (p = 0; p < n; p++) {
            diag += a[p * n + p] * a[p * n + p];
            for (q = p + 1; q < n; q++)
                off += a[p * n + q] * a[p * n + q];
        }
        if (!(off > 1e-32 * diag))
            break;
        for (p = 0; p < n - 1; p++)
            for (q = p + 1; q < n; q++) {
                double apq = a[p * n + q], theta, t, c, s;
                int k;
                if (apq == 0.0)
                    continue;
                theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(1.0 + theta * theta));
                c = 1.0 / sqrt(1.0 + t * t);
                s = t * c;
                rotate_cols(a, n, n, p, q, c, s); /* a <- a J (columns p, q) */
                for (k = 0; k < n; k++) { /* a <- J^T a (rows p, q) */
                    double apk = a[p * n + k], aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                rotate_cols(vv, n, n, p, q, c, s);
            }
    }
    if (sweep == JACOBI_MAX_SWEEPS)
        return -1;
    for (i = 0; i < n; i++)
        w[i] = a[i * n + i];
    /* Sort ascending with the vectors. */
    for (i = 0; i < n - 1; i++) {
        int best = i;
        for (j = i + 1; j < n; j++)
            if (w[j] < w[best])
                best = j;
        if (best != i) {
            double t = w[i];
            w[i] = w[best];
            w[best] = t;
            swap_cols(vv, n, n, i, best);
        }
    }
    return 0;
}

int rectcal_la_polar32(double out[6], const double m[6])
{
    double u[6], s[2], v[4];
    int i, j;
    for (i = 0; i < 6; i++)
        u[i] = m[i];
    if (rectcal_la_svd(u, s, v, 3, 2) != 0 || !(s[1] > 1e-14 * s[0]))
        return -1;
    /* out = U V^T */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 2; j++)
            out[i * 2 + j] = u[i * 2] * v[j * 2] + u[i * 2 + 1] * v[j * 2 + 1];
    return 0;
}

void rectcal_la_mat3_mul(double out[9], const double a[9], const double b[9])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

void rectcal_la_mat3_transpose(double out[9], const double a[9])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            out[3 * i + j] = a[3 * j + i];
}

void rectcal_la_mat3_vec(double out[3], const double a[9], const double v[3])
{
    int i;
    for (i = 0; i < 3; i++)
        out[i] = a[3 * i] * v[0] + a[3 * i + 1] * v[1] + a[3 * i + 2] * v[2];
}

double rectcal_la_mat3_det(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}
