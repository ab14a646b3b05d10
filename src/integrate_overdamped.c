/* integrate_overdamped.c: velocities from force balance, then positions. */
#include "integrate.h"

#include <math.h>

void integrate_overdamped(disc_arrays *d, const overdamped_params *p, integrate_result *res)
{
    const double inv_zeta = 1.0 / p->zeta, omega_f = -0.5 * p->gdot, dt = p->dt;
    res->n_faults = 0;
    for (int i = 0; i < d->n_owned; i++) {
        double a = d->rad[i];
        double ufx = p->gdot * (d->y[i] - p->y_mid);
        double ufy = p->compaction_v0 + p->compaction_rate * (d->y[i] - p->compaction_y0);
        double vx = ufx + d->fx[i] * inv_zeta;
        double vy = ufy + d->fy[i] * inv_zeta;
        double w = omega_f + d->tq[i] / (p->zeta_r_coeff * a * a);
        d->vx[i] = vx;
        d->vy[i] = vy;
        d->w[i] = w;
        double sx = vx * dt, sy = vy * dt;
        d->x[i] += sx;
        d->y[i] += sy;
        int kind = integrate_move_fault(p->max_step, p->y_min, p->y_max, sx, sy, d->x[i], d->y[i]);
        if (kind) integrate_record_fault(res, d->gid[i], kind);
    }
}
