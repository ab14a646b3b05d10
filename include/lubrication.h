/* lubrication.h: scheme 2, Newtonian dynamics with 2D lubrication (MODEL.md).
 *
 * Pair law (docs/lubrication.md derives every coefficient): for a surface
 * gap 0 < h < h_max, with h_e = max(h, h_min), R = a_i a_j/(a_i + a_j),
 * n from i to j, t = (-n_y, n_x), the leading-order 2D (Reynolds) result:
 *   normal     F on i = +A (v_j - v_i).n n,      A = 3 sqrt(2) pi eta_f (R/h_e)^(3/2)
 *   tangential two modes, dissipation B s^2 + C G^2:
 *              slip    s = (v_i - v_j).t + a_i w_i + a_j w_j,
 *                                                B = sqrt(2) pi eta_f (R/h_e)^(1/2)
 *              rolling G = [(v_i - v_j).t (1/a_i - 1/a_j) + (a_j w_j - a_i w_i)/R]/2,
 *                                                C = 4 sqrt(2) pi eta_f R^2 (R/h_e)^(1/2)
 *              F on i = -[B s + C G (1/a_i - 1/a_j)/2] t, F on j = -F on i,
 *              T on i = -a_i B s + C G a_i/(2R), T on j = -a_j B s - C G a_j/(2R)
 *   (a wall disc is a disc of its radius with w = 0; the plane limit a_j -> inf
 *   gives Jeffrey & Onishi's 2 sqrt(2) pi eta_f (a/h)^(1/2) for translation).
 *
 * Time step (integrate_lubrication): backward Euler on the velocities with
 * the drag and the whole lubrication resistance implicit (a sparse SPD
 * system, solved by preconditioned conjugate gradients), the contact forces
 * explicit, then r += u^{n+1} dt.  With imposed pressure the two walls'
 * y-velocities are unknowns of the same system (zeta_w V = F_y - / + P L with
 * F_y the contact plus lubrication force).  Every per-disc sum runs in
 * partner-id order and every global sum (dot products, wall rows) is an
 * exact integer sum of terms quantised at a globally agreed scale, so the
 * solution has the same bits on any number of ranks. */
#ifndef SHEARCELL_LUBRICATION_H
#define SHEARCELL_LUBRICATION_H

#include <stdint.h>

#include "discs.h"
#include "integrate.h"
#include "measure.h"
#include "neighbor.h"

#include <math.h>

/* The pair law (docs/lubrication.md): A (normal), B (slip) and C (rolling) at the regularised
 * gap he = max(h, h_min) of a pair with hr = (1/a_i + 1/a_j)/2 = 1/(2R), so no division by the
 * radii (and the same bits from both sides):
 *   A = 3 sqrt(2) pi (R/h_e)^(3/2),  B = sqrt(2) pi (R/h_e)^(1/2),  C = 4 sqrt(2) pi R^2 (R/h_e)^(1/2). */
static inline void lub_resistances(double he, double hr, double *A, double *B, double *C)
{
    const double q = 0.5 / (hr * he), sq = sqrt(q), R = q * he; /* q = R/h_e */
    *A = 3.0 * M_SQRT2 * M_PI * q * sq;
    *B = M_SQRT2 * M_PI * sq;
    *C = 4.0 * M_SQRT2 * M_PI * R * R * sq;
}

typedef struct {
    double dt;
    double gdot, y_mid;           /* imposed flow this step */
    double zeta, zeta_r_coeff;    /* drag: zeta, zeta_r,i = coeff a_i^2 (0: no drag, tests) */
    double compaction_y0, compaction_v0, compaction_rate;
    double rho;                   /* m_i = rho pi a_i^2, I_i = m_i a_i^2 / 2 */
    double hmin, hmax, length_x;
    int64_t first_wall_gid, first_top_gid;
    double wall_vx[2];            /* wall x-velocities this step */
    double wall_vy[2];            /* prescribed y-velocities, or the initial guess when free */
    int walls_free;               /* 1: the walls' y-velocities are unknowns (imposed pressure) */
    double wall_zeta[2];          /* zeta_w */
    double wall_rhs[2];           /* contact force on the wall in y (all ranks) +/- P_ext L_x */
    double y_min, y_max, max_step;
    double tol;                   /* stop: root mean square bound on the velocity error (see solve) */
    int max_iter;
    /* refreshes ghost copies of vx, vy, w from their owners (NULL: no ghosts) */
    void (*refresh)(void *ctx, disc_arrays *d);
    void *refresh_ctx;
} lub_params;

typedef struct {
    int n_cap, e_cap;
    /* the lubricated pairs of this step: each owned disc i's disc partners from pair_start[i] to
     * pair_start[i + 1], in list (partner-id) order; then every disc's wall pairs, disc after disc
     * (each disc's in list order): the row, the wall disc, its wall (0 bottom, 1 top), the block */
    int *pair_start, *pair_j;           /* n + 1; per pair */
    int n_wall_pairs, *wall_row, *wall_j;
    int8_t *wall_id;
    double *wall_block;                 /* 9 numbers a wall pair, as offdiag */
    /* the half list's lubricated disc-disc pairs, each once: the numbers of its blocks, and per
     * list entry the pair (index << 1 | 1 on the partner's side; -1: none) */
    int half_cap, *entry_lub;
    double *pair_nums;
    /* a chunk of pair candidates while they are assembled: separation, r^2, a_i + a_j, inverse
     * radii; then coefficients, normal, gap, rolling weights */
    int scratch_cap, *scratch_j;
    double *dx, *dy, *rr2, *touch, *inv_ai, *inv_aj;
    double *A, *B, *C, *nx, *ny, *h, *ci, *hr;
    double *inv_rad;                    /* 1/a of every local disc (owned, ghosts, walls) */
    int local_cap;
    /* the matrix of the solve: each owned disc's 3x3 diagonal block and, per pair, the 3x3
     * block of the partner's velocity (9 numbers each, by columns; one padding number at the end) */
    double *diag, *offdiag;
    /* the solver's vectors, 3 per owned disc (+ 2 with free walls), by component: the n x's,
     * the n y's, the n spins, then the walls' y-velocities */
    double *x, *r, *z, *p, *q, *b;
    double *m;                          /* the preconditioner: 6 arrays of n (xx, xy, xw, yy, yw, ww), + 2 */
    double *err;                        /* the stop's weights 1/D: 2 arrays of n (translation, spin), + 2 */
    double err_floor;                   /* the stop's smallest stiffness D_min (see solve) */
    double *terms;                      /* scratch for exact sums */
    int terms_cap;
} lub_workspace;

typedef struct {
    integrate_result ires;
    int iterations, converged;
    int64_t wall_force[4];  /* fixed point, this rank: lubrication force by discs on the walls */
    double wall_vy[2];      /* solved wall y-velocities */
    double min_gap;         /* smallest gap among lubricated pairs, this rank */
    int n_pairs;            /* lubricated list entries, this rank */
} lub_result;

void lub_workspace_free(lub_workspace *w);

/* One step of scheme 2 for the owned discs (nl's half list made: neighbor_build_pairs): d->fx, fy, tq hold the contact
 * forces, d->vx, vy, w the velocities of the last step (ghosts refreshed);
 * on return the owned discs' velocities are u^{n+1} and their positions moved
 * (the ghosts' copies are refreshed only on a sample step: the caller
 * refreshes them with the positions).  Adds the lubrication pairs' stress to
 * sample when it is not NULL. */
void integrate_lubrication(disc_arrays *d, const neighbor_list *nl, const lub_params *p,
                           lub_workspace *w, sample_accum *sample, lub_result *res);

#endif
