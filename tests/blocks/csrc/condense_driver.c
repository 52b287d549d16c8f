/* Test driver of mwmr_blocks/csrc/mwmr_condense.c (tests/blocks/test_condense.py): reads one problem from stdin,
 * "nx nu np state_bounds inf_value" then A, B, x0, u_prev, q2, p2, x_ref, u_max, du_max, x_min, x_max, in that order
 * and row-major; every buffer is malloc'ed at its exact size (so that memcheck sees any access beyond one); prints
 * the status, then Y, P_x, gamma, x_free, Phi, l, u, one line each, at full precision. */
#include <stdio.h>
#include <stdlib.h>

#include "mwmr_condense.h"

static double *read_vector(size_t n)
{
    double *v = malloc(n * sizeof *v);
    if (v == NULL) {
        exit(3);
    }
    for (size_t i = 0; i < n; ++i) {
        if (scanf("%lf", &v[i]) != 1) {
            exit(2);
        }
    }
    return v;
}

static double *buffer(size_t n)
{
    double *v = malloc(n * sizeof *v);
    if (v == NULL) {
        exit(3);
    }
    return v;
}

static void print_vector(const double *v, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        printf(i ? " %.17g" : "%.17g", v[i]);
    }
    printf("\n");
}

int main(void)
{
    mwmr_condense_args a;
    if (scanf("%d %d %d %d %lf", &a.nx, &a.nu, &a.np, &a.state_bounds, &a.inf_value) != 5) {
        return 2;
    }
    const size_t nx = (size_t)a.nx, nu = (size_t)a.nu, np = (size_t)a.np, n = np * nu, rows = np * nx;
    const size_t m = 2 * n + (a.state_bounds ? rows : 0);
    a.A = read_vector(nx * nx);
    a.B = read_vector(nx * nu);
    a.x0 = read_vector(nx);
    a.u_prev = read_vector(nu);
    a.q2 = read_vector(rows);
    a.p2 = read_vector(n);
    a.x_ref = read_vector(rows);
    a.u_max = read_vector(n);
    a.du_max = read_vector(n);
    a.x_min = read_vector(rows);
    a.x_max = read_vector(rows);
    a.work = buffer((np + 2) * nx * nx + np * nx * nu);
    a.Y = buffer(n * n);
    a.P_x = buffer(n * (n + 1) / 2);
    a.gamma = buffer(n);
    a.x_free = buffer(rows);
    a.Phi = buffer(rows * n);
    a.l = buffer(m);
    a.u = buffer(m);
    const int status = mwmr_condense(&a);
    printf("%d\n", status);
    if (status != 0) {
        return 0;  /* nothing was written (the buffers are not printed) */
    }
    print_vector(a.Y, n * n);
    print_vector(a.P_x, n * (n + 1) / 2);
    print_vector(a.gamma, n);
    print_vector(a.x_free, rows);
    print_vector(a.Phi, rows * n);
    print_vector(a.l, m);
    print_vector(a.u, m);
    free((void *)a.A); free((void *)a.B); free((void *)a.x0); free((void *)a.u_prev); free((void *)a.q2);
    free((void *)a.p2); free((void *)a.x_ref); free((void *)a.u_max); free((void *)a.du_max); free((void *)a.x_min);
    free((void *)a.x_max); free(a.work); free(a.Y); free(a.P_x); free(a.gamma); free(a.x_free); free(a.Phi);
    free(a.l); free(a.u);
    return 0;
}
