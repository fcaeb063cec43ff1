/*
 * linalg.h (internal to librectcal): small dense linear algebra on
 * caller memory, shared by the solver and the refinement.
 *
 * Matrices are row-major: element (i, j) of an m x n matrix a is
 * a[i * n + j]. Nothing allocates; every function works in the arrays it
 * is given. Sizes are small (n up to a few hundred for Cholesky, a few
 * dozen for the others): the algorithms are the textbook ones (Golub and
 * Van Loan, "Matrix Computations", 4th ed.), chosen for accuracy over speed.
 */
#ifndef RECTCAL_LINALG_H
#define RECTCAL_LINALG_H

#include <stddef.h>

/*
 * Cholesky factorisation a = L L^T of a symmetric positive definite n x n
 * matrix, in place: reads the lower triangle (diagonal included), writes L
 * there, and zeroes the strict upper triangle. Returns 0, or -1 when a
 * pivot is not positive (a is then not positive definite to working
 * precision; its contents are undefined).
 */
int rectcal_la_cholesky(double *a, int n);

/* Solves L L^T x = b in place (b becomes x), L from rectcal_la_cholesky. */
void rectcal_la_cholesky_solve(const double *l, int n, double *b);

/* Overwrites L (from rectcal_la_cholesky) with the full symmetric inverse
 * (L L^T)^-1, for covariances. */
void rectcal_la_cholesky_invert(double *l, int n);

/*
 * Least squares min |a x - b| by Householder QR (GVL Alg. 5.3.2), for an
 * m x n matrix with m >= n. a and b are destroyed. x (n) is the solution;
 * *resid (may be NULL) the residual norm |a x - b|. Returns 0, or -1 when
 * a is rank deficient: a diagonal element of R is below 1e-13 times the
 * largest column norm of a.
 */
int rectcal_la_lstsq(double *x, double *resid, double *a, double *b, int m, int n);

/*
 * Least squares one equation at a time, by Givens rotations (GVL §5.2.3 and
 * §6.5.2, "updating the QR factorisation"): keeps only the (n+1) x (n+1)
 * upper triangle of the QR factorisation of [A | b], never A itself, so a
 * problem with thousands of rows needs O(n^2) memory, and the condition of
 * A is not squared as it would be by normal equations.
 *   rectcal_la_givens_t q;
 *   rectcal_la_givens_reset(&q, n);
 *   for each equation: rectcal_la_givens_add(&q, a_row, b_i);
 *   rectcal_la_givens_solve(x, &q);
 * A damped (Levenberg-Marquardt) step is the same problem with the rows
 * sqrt(lambda) d_j e_j, 0 added to a copy of q.
 */
#define RECTCAL_LA_GIVENS_MAX_N 8
typedef struct {
    int n;
    double r[(RECTCAL_LA_GIVENS_MAX_N + 1) * (RECTCAL_LA_GIVENS_MAX_N + 1)];
} rectcal_la_givens_t;

/* Starts an empty problem in n unknowns, 1 <= n <= RECTCAL_LA_GIVENS_MAX_N. */
void rectcal_la_givens_reset(rectcal_la_givens_t *q, int n);
/* Adds the equation a . x = b (a of length n). */
void rectcal_la_givens_add(rectcal_la_givens_t *q, const double *a, double b);
/*
 * The least-squares solution x (n). Where a pivot of R is below 1e-13 of the
 * largest (columns dependent to double precision) that unknown is set to 0,
 * the basic solution, which fits the data as well to that precision.
 * Returns 0, or -1 when every pivot is zero (no equations, or all zero).
 */
int rectcal_la_givens_solve(double *x, const rectcal_la_givens_t *q);
/* The residual norm |A x - b| of the least-squares solution. */
double rectcal_la_givens_resid(const rectcal_la_givens_t *q);

/*
 * Thin singular value decomposition a = U diag(s) V^T of an m x n matrix
 * (m >= n, n <= 16) by one-sided Jacobi rotations (Hestenes; GVL §8.6.4),
 * accurate to a few ulps relative to the largest singular value. On return
 * a holds U (m x n, orthonormal columns where s > 0), s the singular values
 * in decreasing order, v the n x n V. Returns 0, or -1 when the sweeps did
 * not converge (never seen for finite input) or the input is not finite.
 */
int rectcal_la_svd(double *a, double *s, double *v, int m, int n);

/*
 * Symmetric eigen-decomposition of an n x n matrix (n <= 16) by cyclic
 * Jacobi (GVL §8.5.2): a is destroyed; w gets the eigenvalues ascending,
 * v (n x n, may be NULL) the eigenvectors as columns in the same order.
 * Returns 0, or -1 on non-finite input or no convergence.
 */
int rectcal_la_sym_eig(double *w, double *v, double *a, int n);

/*
 * Nearest matrix with orthonormal columns to the 3 x 2 matrix m (in the
 * Frobenius norm): U V^T from m's SVD (the orthogonal polar factor). Used to
 * orthogonalise the rotation columns [r1 r2] (METHOD.md §8). out is 3 x 2.
 * Returns 0, or -1 when m has rank < 2.
 */
int rectcal_la_polar32(double out[6], const double m[6]);

/* 3 x 3 helpers: out = a b, out = a^T, out = a v, det a. out never aliases. */
void rectcal_la_mat3_mul(double out[9], const double a[9], const double b[9]);
void rectcal_la_mat3_transpose(double out[9], const double a[9]);
void rectcal_la_mat3_vec(double out[3], const double a[9], const double v[3]);
double rectcal_la_mat3_det(const double a[9]);

#endif /* RECTCAL_LINALG_H */
