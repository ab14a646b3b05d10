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
        int kind = 0;
        if (!(sx * sx + sy * sy <= p->max_step * p->max_step)) kind = 4;
        else if (!(d->y[i] > p->y_min && d->y[i] < p->y_max)) kind = 3;
        else if (!isfinite(d->x[i])) kind = 8;
        if (kind) {
            if (!res->n_faults) {
                res->fault_gid = d->gid[i];
                res->fault_kind = kind;
            }
            res->n_faults++;
        }
    }
}
