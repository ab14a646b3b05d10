/* contact.c: pair force law and the loop over neighbour lists. */
#include "contact.h"

#include <math.h>
#include <string.h>

#include "fixedpoint.h"
#include "geometry.h"

int contact_pair(const contact_params *p, double dx, double dy, double ai, double aj,
                 double vxi, double vyi, double wi, double vxj, double vyj, double wj,
                 double *xi, pair_force *out)
{
    double r2 = dx * dx + dy * dy, rs = ai + aj;
    if (r2 >= rs * rs) {
        if (xi) *xi = 0.0; /* the contact opened: its spring is deleted */
        return 0;
    }
    double r = sqrt(r2), inv_r = 1.0 / r;
    double nx = dx * inv_r, ny = dy * inv_r;
    double delta = rs - r;
    double fn = p->kn * delta;
    double fx = -fn * nx, fy = -fn * ny, ft = 0.0;
    int sliding = 0;
    if (xi) {
        double tx = -ny, ty = nx;
        double vt = (vxi - vxj) * tx + (vyi - vyj) * ty + (ai * wi + aj * wj);
        double s = *xi + vt * p->dt;
        double cap = (p->mu_p / p->kt) * fn;
        if (fabs(s) > cap) {
            s = copysign(cap, s);
            sliding = 1;
        }
        *xi = s;
        ft = -p->kt * s; /* tangential force on i along t */
        fx += ft * tx;
        fy += ft * ty;
    }
    out->fx = fx;
    out->fy = fy;
    out->torque_i = ai * ft;
    out->torque_j = aj * ft;
    out->delta = delta;
    out->nx = nx;
    out->ny = ny;
    out->fn = fn;
    out->ft = ft;
    out->sliding = sliding;
    return 1;
}

static void record_fault(contact_result *res, int kind, int64_t gid, double value)
{
    if (res->n_faults < CONTACT_MAX_FAULTS) {
        res->fault_gid[res->n_faults] = gid;
        res->fault_value[res->n_faults] = value;
        res->fault_kind[res->n_faults] = kind;
    }
    res->n_faults++;
}

void contact_forces(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                    sample_accum *sample, contact_result *res)
{
    memset(res, 0, sizeof *res);
    const contact_params P = *p; /* a local copy: no aliasing with the arrays written below */
    p = &P;
    const double L = P.length_x;
    double *restrict xi_all = p->friction ? nl->xi : NULL;
    const double *restrict X = d->x, *restrict Y = d->y;
    for (int i = 0; i < d->n_owned; i++) {
        double fx = 0, fy = 0, tq = 0;
        const double xi_ = d->x[i], yi = d->y[i], ai = d->rad[i];
        const double vxi = d->vx[i], vyi = d->vy[i], wi = d->w[i];
        const int64_t gi = d->gid[i];
        const int in_bulk = sample && yi > sample->y_lo && yi < sample->y_hi;
        for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
            int j = nl->idx[k];
            double dx = periodic_dx(X[j] - xi_, L), dy = Y[j] - yi;
            pair_force pf;
            if (!contact_pair(p, dx, dy, ai, d->rad[j], vxi, vyi, wi, d->vx[j], d->vy[j], d->w[j],
                              xi_all ? &xi_all[k] : NULL, &pf))
                continue;
            fx += pf.fx;
            fy += pf.fy;
            tq += pf.torque_i;
            if (pf.delta > res->max_overlap) res->max_overlap = pf.delta;
            if (pf.delta > p->max_overlap) record_fault(res, 1, gi, pf.delta);
            int64_t gj = d->gid[j];
            int is_wall = gj >= p->first_wall_gid;
            if (is_wall) {
                int w = gj >= p->first_top_gid ? 2 : 0; /* force by i on the wall: -f */
                res->wall_force[w] += fixed_from_double(-pf.fx, &res->overflow);
                res->wall_force[w + 1] += fixed_from_double(-pf.fy, &res->overflow);
            }
            if (sample) {
                if (in_bulk) {
                    sample->v[ACC_CONTACTS] += 1;
                    sample->v[ACC_SLIDING] += pf.sliding;
                }
                if (gi < gj) { /* each contact once; walls are never owners */
                    double cy = yi + (ai - 0.5 * pf.delta) * pf.ny;
                    sample_add_pair(sample, -pf.fx, -pf.fy, dx, dy, cy, pf.nx, pf.ny, pf.fn, pf.ft);
                }
            }
        }
        if (!isfinite(fx) || !isfinite(fy) || !isfinite(tq)) record_fault(res, 2, gi, fx);
        d->fx[i] = fx;
        d->fy[i] = fy;
        d->tq[i] = tq;
    }
}

void contact_forces_brute_force(const disc_arrays *d, const contact_params *p, double *fx,
                                double *fy, double *tq)
{
    int n_local = discs_n_local(d);
    for (int i = 0; i < d->n_owned; i++) {
        fx[i] = fy[i] = tq[i] = 0;
        for (int j = 0; j < n_local; j++) {
            if (j == i || d->gid[j] == d->gid[i]) continue; /* i's own periodic ghost too */
            int dup = 0; /* one image per partner */
            for (int q = 0; q < j; q++) dup |= q != i && d->gid[q] == d->gid[j];
            if (dup) continue;
            double dx = periodic_dx(d->x[j] - d->x[i], p->length_x), dy = d->y[j] - d->y[i];
            double xi = 0;
            pair_force pf;
            if (!contact_pair(p, dx, dy, d->rad[i], d->rad[j], d->vx[i], d->vy[i], d->w[i],
                              d->vx[j], d->vy[j], d->w[j], p->friction ? &xi : NULL, &pf))
                continue;
            fx[i] += pf.fx;
            fy[i] += pf.fy;
            tq[i] += pf.torque_i;
        }
    }
}
