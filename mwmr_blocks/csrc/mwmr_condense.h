/* The condensed MPC QP of Eqs. (19)-(24) (mwmr_condense.c); the layout of mwmr_blocks/condense.py's ctypes struct. */
#ifndef MWMR_CONDENSE_H
#define MWMR_CONDENSE_H

typedef struct {
    int nx, nu, np;        /* state and input size of one step, horizon Np */
    int state_bounds;      /* non-zero: the state rows of (20) are written to l, u */
    double inf_value;      /* bounds are clipped to [-inf_value, inf_value] (OSQP_INFTY) */
    const double *A, *B;   /* A_d (nx x nx), B_d (nx x nu), row-major */
    const double *x0, *u_prev;
    const double *q2, *p2, *x_ref;  /* 2 q (Np nx), 2 p (Np nu), X_ref (Np nx): repeated over the horizon */
    const double *u_max, *du_max;   /* Np nu */
    const double *x_min, *x_max;    /* Np nx */
    double *work;          /* (Np + 2) nx nx + Np nx nu doubles */
    double *Y, *P_x, *gamma, *x_free, *Phi, *l, *u;
} mwmr_condense_args;

/* The one symbol the library exports (it is compiled with -fvisibility=hidden). */
#define MWMR_CONDENSE_EXPORT __attribute__((visibility("default")))

/* Fill Phi, x_free, Y, P_x, gamma, l, u; 0, or -1 for a non-positive dimension. */
MWMR_CONDENSE_EXPORT int mwmr_condense(const mwmr_condense_args *a);

#endif
