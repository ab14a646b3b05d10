/* integrate_overdamped.c: velocities from force balance, then positions. */
#include "integrate.h"

#include <math.h>

/* The move of discs 0..n-1: no branch, so it vectorises (restrict
 * parameters: gcc does not vectorise it with restrict locals). */
static void move_discs(int n, const overdamped_params *p, double *restrict X, double *restrict Y,
                       double *restrict VX, double *restrict VY, double *restrict W,
                       const double *restrict FX, const double *restrict FY,
                       const double *restrict TQ, const double *restrict R)
{
    const double inv_zeta = 1.0 / p->zeta, omega_f = -0.5 * p->gdot, dt = p->dt;
    const double gdot = p->gdot, y_mid = p->y_mid, zeta_r_coeff = p->zeta_r_coeff;
    const double cv0 = p->compaction_v0, crate = p->compaction_rate, cy0 = p->compaction_y0;
    for (int i = 0; i < n; i++) {
        const double a = R[i], y = Y[i];
        const double vx = gdot * (y - y_mid) + FX[i] * inv_zeta;
        const double vy = (cv0 + crate * (y - cy0)) + FY[i] * inv_zeta;
        VX[i] = vx;
        VY[i] = vy;
        W[i] = omega_f + TQ[i] / (zeta_r_coeff * a * a);
        X[i] += vx * dt;
        Y[i] = y + vy * dt;
    }
}

/* Whether any disc's move is a fault: an OR-reduction, which vectorises. */
static int any_fault(int n, const overdamped_params *p, const double *restrict X,
                     const double *restrict Y, const double *restrict VX, const double *restrict VY)
{
    const double dt = p->dt;
    int bad = 0;
    for (int i = 0; i < n; i++)
        bad |= integrate_move_fault(p->max_step, p->y_min, p->y_max, VX[i] * dt, VY[i] * dt, X[i], Y[i]) != 0;
    return bad;
}

int integrate_overdamped_range(disc_arrays *d, const overdamped_params *p, int i0, int i1,
                               const double *fx, const double *fy, const double *tq)
{
    const int n = i1 - i0;
    move_discs(n, p, d->x + i0, d->y + i0, d->vx + i0, d->vy + i0, d->w + i0, fx, fy, tq, d->rad + i0);
    return any_fault(n, p, d->x + i0, d->y + i0, d->vx + i0, d->vy + i0);
}

void integrate_overdamped(disc_arrays *d, const overdamped_params *p, integrate_result *res)
{
    res->n_faults = 0;
    if (integrate_overdamped_range(d, p, 0, d->n_owned, d->fx, d->fy, d->tq)) integrate_name_faults(d, p, res);
}

void integrate_name_faults(const disc_arrays *d, const overdamped_params *p, integrate_result *res)
{
    for (int i = 0; i < d->n_owned; i++) {
        fault_type kind = integrate_move_fault(p->max_step, p->y_min, p->y_max, d->vx[i] * p->dt,
                                               d->vy[i] * p->dt, d->x[i], d->y[i]);
        if (kind) integrate_record_fault(res, d->gid[i], kind);
    }
}
