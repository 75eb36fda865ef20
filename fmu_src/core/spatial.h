/*
 * spatial.h: the small linear algebra of the C core, one copy for satdyn and
 * satctl: 3-vectors, 3x3 matrices (row-major double[9]), rigid-body inertia
 * and the spatial transforms of a point's motion and of a wrench.
 *
 * Header-only (static inline, no state): each translation unit that includes
 * it gets its own copy, so it serves the shared library, an FMU's unity build
 * (every core file in one translation unit) and a file compiled alone alike.
 * Every name starts with sp_.
 *
 * Bit-exactness: the dynamics core and the controller are held bit for bit
 * against each other and to round-off against their numpy references, so
 * every function fixes its order of operations (left-to-right sums of
 * products, as written). Each one computes its whole result before it writes
 * it: an output may alias an input (sp_matmul(A, B, A) is fine).
 */
#ifndef SATFMU_SPATIAL_H
#define SATFMU_SPATIAL_H

#include <math.h>
#include <stddef.h>

/* out = (x, y, z): the last step of the 3-vector kernels below, which compute every component before
 * writing any (so that out may alias an input) */
static inline void sp_store3(double out[3], double x, double y, double z)
{
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* out = a x b */
static inline void sp_cross(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    sp_store3(out, x, y, z);
}

/* a . b over n elements, summed from the first */
static inline double sp_dot(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; ++i)
        s += a[i] * b[i];
    return s;
}

/* out = M v */
static inline void sp_matvec(const double M[9], const double v[3], double out[3])
{
    const double x = M[0] * v[0] + M[1] * v[1] + M[2] * v[2];
    const double y = M[3] * v[0] + M[4] * v[1] + M[5] * v[2];
    const double z = M[6] * v[0] + M[7] * v[1] + M[8] * v[2];
    sp_store3(out, x, y, z);
}

/* out = M^T v */
static inline void sp_mattvec(const double M[9], const double v[3], double out[3])
{
    const double x = M[0] * v[0] + M[3] * v[1] + M[6] * v[2];
    const double y = M[1] * v[0] + M[4] * v[1] + M[7] * v[2];
    const double z = M[2] * v[0] + M[5] * v[1] + M[8] * v[2];
    sp_store3(out, x, y, z);
}

/* out = S v for a symmetric S (only its upper triangle is read) */
static inline void sp_symvec(const double S[9], const double v[3], double out[3])
{
    const double s00 = S[0], s01 = S[1], s02 = S[2], s11 = S[4], s12 = S[5], s22 = S[8];
    const double x = s00 * v[0] + s01 * v[1] + s02 * v[2];
    const double y = s01 * v[0] + s11 * v[1] + s12 * v[2];
    const double z = s02 * v[0] + s12 * v[1] + s22 * v[2];
    sp_store3(out, x, y, z);
}

/* out = A B (straight-line: the compiler keeps everything in registers) */
static inline void sp_matmul(const double A[9], const double B[9], double out[9])
{
    const double c0 = A[0] * B[0] + A[1] * B[3] + A[2] * B[6];
    const double c1 = A[0] * B[1] + A[1] * B[4] + A[2] * B[7];
    const double c2 = A[0] * B[2] + A[1] * B[5] + A[2] * B[8];
    const double c3 = A[3] * B[0] + A[4] * B[3] + A[5] * B[6];
    const double c4 = A[3] * B[1] + A[4] * B[4] + A[5] * B[7];
    const double c5 = A[3] * B[2] + A[4] * B[5] + A[5] * B[8];
    const double c6 = A[6] * B[0] + A[7] * B[3] + A[8] * B[6];
    const double c7 = A[6] * B[1] + A[7] * B[4] + A[8] * B[7];
    const double c8 = A[6] * B[2] + A[7] * B[5] + A[8] * B[8];
    out[0] = c0; out[1] = c1; out[2] = c2;
    out[3] = c3; out[4] = c4; out[5] = c5;
    out[6] = c6; out[7] = c7; out[8] = c8;
}

/* out = A B^T */
static inline void sp_matmul_bt(const double A[9], const double B[9], double out[9])
{
    double t[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
    for (int i = 0; i < 9; ++i)
        out[i] = t[i];
}

/* out = X Y^T for a product known to be symmetric (the congruences below): its upper triangle computed,
 * then mirrored, so that out is exactly symmetric; out may alias X or Y */
static inline void sp_sym_product(const double X[9], const double Y[9], double out[9])
{
    const double o00 = X[0] * Y[0] + X[1] * Y[1] + X[2] * Y[2];
    const double o01 = X[0] * Y[3] + X[1] * Y[4] + X[2] * Y[5];
    const double o02 = X[0] * Y[6] + X[1] * Y[7] + X[2] * Y[8];
    const double o11 = X[3] * Y[3] + X[4] * Y[4] + X[5] * Y[5];
    const double o12 = X[3] * Y[6] + X[4] * Y[7] + X[5] * Y[8];
    const double o22 = X[6] * Y[6] + X[7] * Y[7] + X[8] * Y[8];
    out[0] = o00; out[1] = o01; out[2] = o02;
    out[3] = o01; out[4] = o11; out[5] = o12;
    out[6] = o02; out[7] = o12; out[8] = o22;
}

/* out = A S A^T for a symmetric S (only its upper triangle is read); out is exactly symmetric.
 * With A a rotation: an inertia tensor carried into the rotated frame. */
static inline void sp_congruence(const double A[9], const double S[9], double out[9])
{
    const double s00 = S[0], s01 = S[1], s02 = S[2], s11 = S[4], s12 = S[5], s22 = S[8];
    const double B[9] = {   /* A S */
        A[0] * s00 + A[1] * s01 + A[2] * s02,
        A[0] * s01 + A[1] * s11 + A[2] * s12,
        A[0] * s02 + A[1] * s12 + A[2] * s22,
        A[3] * s00 + A[4] * s01 + A[5] * s02,
        A[3] * s01 + A[4] * s11 + A[5] * s12,
        A[3] * s02 + A[4] * s12 + A[5] * s22,
        A[6] * s00 + A[7] * s01 + A[8] * s02,
        A[6] * s01 + A[7] * s11 + A[8] * s12,
        A[6] * s02 + A[7] * s12 + A[8] * s22};
    sp_sym_product(B, A, out);
}

/* S = [a], the cross-product matrix: S v = a x v */
static inline void sp_skew(const double a[3], double S[9])
{
    const double x = a[0], y = a[1], z = a[2];
    S[0] = 0.0; S[1] = -z;  S[2] = y;
    S[3] = z;   S[4] = 0.0; S[5] = -x;
    S[6] = -y;  S[7] = x;   S[8] = 0.0;
}

/* out = [a] M (out must not alias M) */
static inline void sp_skew_mul(const double a[3], const double M[9], double out[9])
{
    for (int j = 0; j < 3; ++j) {
        const double m0 = M[j], m1 = M[3 + j], m2 = M[6 + j];
        out[j] = a[1] * m2 - a[2] * m1;
        out[3 + j] = a[2] * m0 - a[0] * m2;
        out[6 + j] = a[0] * m1 - a[1] * m0;
    }
}

/* det A, by the first row */
static inline double sp_det3(const double A[9])
{
    return A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6])
         + A[2] * (A[3] * A[7] - A[4] * A[6]);
}

/* adj = the adjugate of A: A^-1 = adj / det(A) */
static inline void sp_adjugate3(const double A[9], double adj[9])
{
    const double t[9] = {
        A[4] * A[8] - A[5] * A[7], A[2] * A[7] - A[1] * A[8], A[1] * A[5] - A[2] * A[4],
        A[5] * A[6] - A[3] * A[8], A[0] * A[8] - A[2] * A[6], A[2] * A[3] - A[0] * A[5],
        A[3] * A[7] - A[4] * A[6], A[1] * A[6] - A[0] * A[7], A[0] * A[4] - A[1] * A[3],
    };
    for (int i = 0; i < 9; ++i)
        adj[i] = t[i];
}

/* R = Rx(a) Ry(b) Rz(c) of the X-Y-Z Euler angles e = (a, b, c), closed form of
 * plant/rotations.py euler_xyz_to_matrix */
static inline void sp_euler_xyz(const double e[3], double R[9])
{
    const double ca = cos(e[0]), sa = sin(e[0]), cb = cos(e[1]), sb = sin(e[1]), cc = cos(e[2]), sc = sin(e[2]);
    R[0] = cb * cc;
    R[1] = -cb * sc;
    R[2] = sb;
    R[3] = ca * sc + sa * sb * cc;
    R[4] = ca * cc - sa * sb * sc;
    R[5] = -sa * cb;
    R[6] = sa * sc - ca * sb * cc;
    R[7] = sa * cc + ca * sb * sc;
    R[8] = ca * cb;
}

/* Eigenvalues of a symmetric 3x3 matrix, ascending (closed form, Smith 1961). */
static inline void sp_sym_eigenvalues(const double A[9], double eig[3])
{
    const double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
    const double tr = A[0] + A[4] + A[8];
    const double q = tr / 3.0;
    const double d0 = A[0] - q, d1 = A[4] - q, d2 = A[8] - q;
    const double p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    const double p = sqrt(p2 / 6.0);
    if (p == 0.0) {
        eig[0] = eig[1] = eig[2] = q;
        return;
    }
    const double B[9] = {d0 / p, A[1] / p, A[2] / p, A[3] / p, d1 / p, A[5] / p, A[6] / p, A[7] / p, d2 / p};
    double r = 0.5 * sp_det3(B);
    r = r < -1.0 ? -1.0 : (r > 1.0 ? 1.0 : r);
    const double phi = acos(r) / 3.0;
    const double two_pi_3 = 2.0943951023931954923;
    const double hi = q + 2.0 * p * cos(phi);
    const double lo = q + 2.0 * p * cos(phi + two_pi_3);
    eig[0] = lo;
    eig[1] = tr - hi - lo;
    eig[2] = hi;
}

/* The eigen-decomposition of a symmetric A by cyclic Jacobi rotations: A = Q diag(d) Q^T, Q a rotation
 * (det +1; its columns the eigenvectors). For model building (not bit-exact work): converges to round-off
 * in a few sweeps. */
static inline void sp_sym_eigen(const double A[9], double d[3], double Q[9])
{
    double a[9];
    for (int i = 0; i < 9; ++i) {
        a[i] = A[i];
        Q[i] = (i % 4 == 0) ? 1.0 : 0.0;
    }
    for (int sweep = 0; sweep < 32; ++sweep) {
        const double off = fabs(a[1]) + fabs(a[2]) + fabs(a[5]);
        if (off < 1e-300)
            break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[3 * p + q];
                if (apq == 0.0)
                    continue;
                const double theta = (a[3 * q + q] - a[3 * p + p]) / (2.0 * apq);
                const double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                const double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < 3; ++k) {        /* a <- a J (columns p, q) */
                    const double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {        /* a <- J^T a (rows p, q) */
                    const double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) {        /* Q <- Q J */
                    const double qkp = Q[3 * k + p], qkq = Q[3 * k + q];
                    Q[3 * k + p] = c * qkp - s * qkq;
                    Q[3 * k + q] = s * qkp + c * qkq;
                }
            }
    }
    for (int i = 0; i < 3; ++i)
        d[i] = a[4 * i];
    if (sp_det3(Q) < 0.0)
        for (int k = 0; k < 3; ++k)
            Q[3 * k + 2] = -Q[3 * k + 2];
}

/* out = R diag(d) R^T (exactly symmetric): an inertia given in its principal axes, carried by R */
static inline void sp_diag_congruence(const double R[9], const double d[3], double out[9])
{
    const double T[9] = {R[0] * d[0], R[1] * d[1], R[2] * d[2],    /* R diag(d) */
                         R[3] * d[0], R[4] * d[1], R[5] * d[2],
                         R[6] * d[0], R[7] * d[1], R[8] * d[2]};
    sp_sym_product(T, R, out);
}

/* ---------------------------------------------------------------------- rigid bodies */

/* Parallel-axis term m (|d|^2 E - d d^T), added to a symmetric I: the inertia about a point
 * at -d from the CoM of a body of mass m whose inertia about its CoM was I. */
static inline void sp_parallel_axis(double I[9], double m, const double d[3])
{
    const double mx = m * d[0], my = m * d[1], mz = m * d[2];
    const double xy = -mx * d[1], xz = -mx * d[2], yz = -my * d[2];
    I[0] += my * d[1] + mz * d[2];
    I[4] += mx * d[0] + mz * d[2];
    I[8] += mx * d[0] + my * d[1];
    I[1] += xy; I[3] += xy;
    I[2] += xz; I[6] += xz;
    I[5] += yz; I[7] += yz;
}

/* I += m (|d|^2 E - d d^T) + 2 (d . h) E - d h^T - h d^T: the inertia about O of a body set whose
 * inertia about O + d was I (m its mass, h its first moment about O + d). I symmetric. */
static inline void sp_inertia_shift(double I[9], double m, const double d[3], const double h[3])
{
    const double g0 = m * d[0] + 2.0 * h[0], g1 = m * d[1] + 2.0 * h[1], g2 = m * d[2] + 2.0 * h[2];
    /* diagonal: sum_{k != i} d_k g_k; off-diagonal (i, j): -(m d_i d_j + d_i h_j + h_i d_j) */
    const double p0 = d[0] * g0, p1 = d[1] * g1, p2 = d[2] * g2;
    I[0] += p1 + p2;
    I[4] += p0 + p2;
    I[8] += p0 + p1;
    const double o01 = -(m * d[0] * d[1] + d[0] * h[1] + h[0] * d[1]);
    const double o02 = -(m * d[0] * d[2] + d[0] * h[2] + h[0] * d[2]);
    const double o12 = -(m * d[1] * d[2] + d[1] * h[2] + h[1] * d[2]);
    I[1] += o01; I[3] += o01;
    I[2] += o02; I[6] += o02;
    I[5] += o12; I[7] += o12;
}

/* ---------------------------------------------------------------------- spatial transforms */

/* The motion of a point P = O + r fixed in a body (angular velocity w, acceleration wd):
 * a_P = a_O + wd x r + w x (w x r), or, with wd = NULL, its velocity v_P = v_O + w x r (aO: v_O). */
static inline void sp_point_motion(const double aO[3], const double w[3], const double wd[3], const double r[3],
                                   double out[3])
{
    double t[3], u[3];
    sp_cross(w, r, t);
    if (wd == NULL) {
        for (int i = 0; i < 3; ++i)
            out[i] = aO[i] + t[i];
        return;
    }
    sp_cross(w, t, u);
    sp_cross(wd, r, t);
    for (int i = 0; i < 3; ++i)
        out[i] = aO[i] + t[i] + u[i];
}

/* A wrench [f; n] (or a momentum [P; L]) given about O' = O + p in a frame rotated by R, carried to O
 * and added: out += [R f; R n + p x R f]. */
static inline void sp_wrench_carry(const double R[9], const double p[3], const double in[6], double out[6])
{
    double f[3], n[3], t[3];
    sp_matvec(R, in, f);
    sp_matvec(R, in + 3, n);
    sp_cross(p, f, t);
    for (int i = 0; i < 3; ++i) {
        out[i] += f[i];
        out[3 + i] += n[i] + t[i];
    }
}

/* ---------------------------------------------------------------------- solves */

/* Solves A y = b for the s.p.d. A (n x n, row-major) by Cholesky A = U^T U; A is overwritten, b becomes y.
 * Returns non-zero if A is not positive definite (a pivot <= 0 or NaN, as LAPACK dpotrf). */
static inline int sp_cholesky_solve(double *A, int n, double *b)
{
    for (int j = 0; j < n; ++j) {
        double ajj = A[n * j + j];
        for (int k = 0; k < j; ++k)
            ajj -= A[n * k + j] * A[n * k + j];
        if (!(ajj > 0.0))
            return 1;
        ajj = sqrt(ajj);
        A[n * j + j] = ajj;
        for (int i = j + 1; i < n; ++i) {
            double a = A[n * j + i];
            for (int k = 0; k < j; ++k)
                a -= A[n * k + j] * A[n * k + i];
            A[n * j + i] = a / ajj;
        }
    }
    for (int i = 0; i < n; ++i) {          /* U^T z = b */
        double z = b[i];
        for (int k = 0; k < i; ++k)
            z -= A[n * k + i] * b[k];
        b[i] = z / A[n * i + i];
    }
    for (int i = n - 1; i >= 0; --i) {     /* U y = z */
        double y = b[i];
        for (int k = i + 1; k < n; ++k)
            y -= A[n * i + k] * b[k];
        b[i] = y / A[n * i + i];
    }
    return 0;
}

/* The motion of a locked body set (mass M, first moment h and inertia J about a point O, one frame)
 * under the wrench rhs = [F; T] (T about O): solves [[M E, -[h]], [[h], J]] [a; alpha] = [F; T] by the
 * Schur complement: a = (F + h x alpha) / M; (J + [h][h] / M) alpha = T - h x F / M (J about the set's
 * CoM, s.p.d.). acc = [a; alpha]; a is the acceleration of O. */
static inline void sp_composite_solve(double M, const double h[3], const double J[9], const double rhs[6],
                                      double acc[6])
{
    double hF[3], Jc[9], t[3];
    sp_cross(h, rhs, hF);
    for (int i = 0; i < 3; ++i)
        t[i] = rhs[3 + i] - hF[i] / M;
    const double hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            Jc[3 * i + j] = J[3 * i + j] + (h[i] * h[j] - (i == j ? hh : 0.0)) / M;
    /* Cholesky of the 3x3 SPD Jc */
    const double l00 = sqrt(Jc[0]);
    const double l10 = Jc[3] / l00, l20 = Jc[6] / l00;
    const double l11 = sqrt(Jc[4] - l10 * l10);
    const double l21 = (Jc[7] - l20 * l10) / l11;
    const double l22 = sqrt(Jc[8] - l20 * l20 - l21 * l21);
    const double y0 = t[0] / l00;
    const double y1 = (t[1] - l10 * y0) / l11;
    const double y2 = (t[2] - l20 * y0 - l21 * y1) / l22;
    double alpha[3];
    alpha[2] = y2 / l22;
    alpha[1] = (y1 - l21 * alpha[2]) / l11;
    alpha[0] = (y0 - l10 * alpha[1] - l20 * alpha[2]) / l00;
    double ha[3];
    sp_cross(h, alpha, ha);
    for (int i = 0; i < 3; ++i) {
        acc[i] = (rhs[i] + ha[i]) / M;
        acc[3 + i] = alpha[i];
    }
}

#endif
