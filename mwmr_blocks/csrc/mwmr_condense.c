/* The condensed QP of the formation MPC (Wang et al. 2021, Eqs. (19)-(24)) in one call, for mwmr_blocks/condense.py.
 *
 * Given A_d (nx x nx) and B_d (nx x nu) of (18), the state x(k), the last input u(k-1), the horizon Np and the
 * weights and bounds repeated over it, it writes
 *   Phi     (Np nx x Np nu, row-major): block (j, m) = G_{j-m} = sum_{i <= j-m} A^i B for m <= j, else 0  (19)-(22)
 *   x_free  (Np nx):   x_free(k+r+1) = A^(r+1) x(k) + G_r u(k-1), the response to dU = 0          (19)-(22)
 *   Y       (Np nu x Np nu, row-major): 2 (Phi' Qbar Phi + Pbar), symmetric                          (24)
 *   P_x     the upper triangle of Y in compressed-column order (rows ascending in each column)
 *   gamma   (Np nu):   2 Phi' Qbar (x_free - X_ref)                                                 (24)
 *   l, u    the rows of (20): the increment box, the input bounds through T (and, with state bounds, the
 *           state bounds through Phi), clipped to +-inf_value
 * The numpy formulation of mwmr_blocks.qp (prediction, condensed_cost, inequality_rows) is the oracle of this
 * file's results (tests/blocks/test_condense.py: 1e-12).  No allocation, no global state: the caller owns
 * every buffer.  Returns 0, or -1 when a dimension is not positive.
 */
#include <stddef.h>

#include "mwmr_condense.h"

MWMR_CONDENSE_EXPORT int mwmr_condense(const mwmr_condense_args *a)
{
    const int nx = a->nx, nu = a->nu, np = a->np;
    if (nx <= 0 || nu <= 0 || np <= 0) {
        return -1;
    }
    const int n = np * nu, rows = np * nx, xx = nx * nx;
    double *powers = a->work;                           /* A^0 .. A^Np: (Np + 1) nx nx */
    double *sums = powers + (size_t)(np + 1) * xx;      /* S_r = sum_{i <= r} A^i: nx nx */
    double *G = sums + xx;                              /* G_r = S_r B, r < Np: Np nx nu */

    for (int i = 0; i < xx; ++i) {
        powers[i] = (i % (nx + 1) == 0) ? 1.0 : 0.0;
    }
    for (int r = 0; r < np; ++r) {  /* A^(r+1) = A A^r */
        const double *p = powers + (size_t)r * xx;
        double *q = powers + (size_t)(r + 1) * xx;
        for (int i = 0; i < nx; ++i) {
            for (int j = 0; j < nx; ++j) {
                double s = 0.0;
                for (int k = 0; k < nx; ++k) {
                    s += a->A[i * nx + k] * p[k * nx + j];
                }
                q[i * nx + j] = s;
            }
        }
    }
    for (int i = 0; i < xx; ++i) {
        sums[i] = 0.0;
    }
    for (int r = 0; r < np; ++r) {
        const double *p = powers + (size_t)r * xx;
        double *g = G + (size_t)r * nx * nu;
        for (int i = 0; i < xx; ++i) {
            sums[i] += p[i];
        }
        for (int i = 0; i < nx; ++i) {
            for (int c = 0; c < nu; ++c) {
                double s = 0.0;
                for (int k = 0; k < nx; ++k) {
                    s += sums[i * nx + k] * a->B[k * nu + c];
                }
                g[i * nu + c] = s;
            }
        }
    }
    /* Phi and x_free */
    for (int j = 0; j < np; ++j) {
        const double *pw = powers + (size_t)(j + 1) * xx;
        const double *gj = G + (size_t)j * nx * nu;
        for (int i = 0; i < nx; ++i) {
            const int row = j * nx + i;
            double *phi = a->Phi + (size_t)row * n;
            for (int m = 0; m < np; ++m) {
                for (int c = 0; c < nu; ++c) {
                    phi[m * nu + c] = (m <= j) ? G[((size_t)(j - m) * nx + i) * nu + c] : 0.0;
                }
            }
            double s = 0.0;
            for (int k = 0; k < nx; ++k) {
                s += pw[i * nx + k] * a->x0[k];
            }
            double t = 0.0;
            for (int c = 0; c < nu; ++c) {
                t += gj[i * nu + c] * a->u_prev[c];
            }
            a->x_free[row] = s + t;
        }
    }
    /* Y (upper triangle, mirrored) and gamma: only block rows j >= the blocks of both columns are non-zero */
    size_t idx = 0;
    for (int b = 0; b < n; ++b) {
        for (int c = 0; c <= b; ++c) {
            double s = 0.0;
            for (int row = (b / nu) * nx; row < rows; ++row) {  /* block(b) >= block(c) */
                const double *phi = a->Phi + (size_t)row * n;
                s += phi[c] * (a->q2[row] * phi[b]);
            }
            if (b == c) {
                s += a->p2[b];
            }
            a->Y[(size_t)c * n + b] = s;
            a->Y[(size_t)b * n + c] = s;
            a->P_x[idx++] = s;
        }
    }
    for (int c = 0; c < n; ++c) {
        double s = 0.0;
        for (int row = (c / nu) * nx; row < rows; ++row) {
            s += (a->q2[row] * a->Phi[(size_t)row * n + c]) * (a->x_free[row] - a->x_ref[row]);
        }
        a->gamma[c] = s;
    }
    /* the rows of (20): increment box, input bounds through T, state bounds through Phi */
    const double big = a->inf_value;
    int k = 0;
    for (int c = 0; c < n; ++c, ++k) {
        const double lo = -a->du_max[c], hi = a->du_max[c];
        a->l[k] = lo > -big ? lo : -big;
        a->u[k] = hi < big ? hi : big;
    }
    for (int c = 0; c < n; ++c, ++k) {
        const double lo = -a->u_max[c] - a->u_prev[c % nu], hi = a->u_max[c] - a->u_prev[c % nu];
        a->l[k] = lo > -big ? lo : -big;
        a->u[k] = hi < big ? hi : big;
    }
    if (a->state_bounds) {
        for (int row = 0; row < rows; ++row, ++k) {
            const double lo = a->x_min[row] - a->x_free[row], hi = a->x_max[row] - a->x_free[row];
            a->l[k] = lo > -big ? lo : -big;
            a->u[k] = hi < big ? hi : big;
        }
    }
    return 0;
}
