/* walls.c: wall construction and the positions of their discs. */
#include "walls.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"

void walls_init(walls *wl, const double *diam_bottom, int n_bottom, const double *diam_top,
                int n_top, double length_x, double y_bottom, double y_top, int64_t first_gid,
                double zeta)
{
    memset(wl, 0, sizeof *wl);
    const double *diam[2] = {diam_bottom, diam_top};
    int n[2] = {n_bottom, n_top};
    wl->length_x = length_x;
    wl->gid0[0] = first_gid;
    wl->gid0[1] = first_gid + n_bottom;
    wl->y[0] = y_bottom;
    wl->y[1] = y_top;
    for (int w = 0; w < 2; w++) {
        wl->n[w] = n[w];
        wl->x0[w] = sc_malloc((size_t)n[w] * sizeof(double));
        wl->rad[w] = sc_malloc((size_t)n[w] * sizeof(double));
        double x = 0;
        for (int k = 0; k < n[w]; k++) {
            wl->rad[w][k] = 0.5 * diam[w][k];
            wl->x0[w][k] = x + wl->rad[w][k];
            x += diam[w][k];
        }
        wl->zeta_w[w] = n[w] * zeta;
        wl->y_build[w] = wl->y[w];
    }
}

void walls_free(walls *wl)
{
    for (int w = 0; w < 2; w++) {
        free(wl->x0[w]);
        free(wl->rad[w]);
    }
    memset(wl, 0, sizeof *wl);
}

double walls_advance(walls *wl, double gdot, double H, const double wall_force[4], double load,
                     int follow_pressure, const double prescribed_vy[2], double dt)
{
    const double vx_prev[2] = {wl->vx[0], wl->vx[1]}, vy_prev[2] = {wl->vy[0], wl->vy[1]};
    wl->vx[WALL_BOTTOM] = -0.5 * gdot * H;
    wl->vx[WALL_TOP] = 0.5 * gdot * H;
    if (follow_pressure) {
        wl->vy[WALL_BOTTOM] = (wall_force[1] + load) / wl->zeta_w[WALL_BOTTOM];
        wl->vy[WALL_TOP] = (wall_force[3] - load) / wl->zeta_w[WALL_TOP];
    } else {
        wl->vy[WALL_BOTTOM] = prescribed_vy[0];
        wl->vy[WALL_TOP] = prescribed_vy[1];
    }
    for (int w = 0; w < 2; w++) {
        wl->y[w] += wl->vy[w] * dt;
        wl->X[w] += wl->vx[w] * dt;
    }
    double step_w = 0;
    for (int w = 0; w < 2; w++) step_w = fmax(step_w, hypot(wl->vx[w] - vx_prev[w], wl->vy[w] - vy_prev[w]) * dt);
    return step_w;
}

double walls_strain_since_build(const walls *wl)
{
    const double hb = wl->y_build[1] - wl->y_build[0];
    return hypot(wl->X[1] - wl->X_build[1] - (wl->X[0] - wl->X_build[0]),
                 wl->y[1] - wl->y_build[1] - (wl->y[0] - wl->y_build[0])) / hb;
}

double walls_disc_x(const walls *wl, int wall, int k)
{
    return periodic_wrap(wl->x0[wall][k] + wl->X[wall], wl->length_x);
}

void walls_append_images(const walls *wl, disc_arrays *d, double lo, double hi)
{
    int base = d->n_owned + d->n_ghost;
    int m = 0;
    discs_reserve(d, base + 3 * (wl->n[0] + wl->n[1]));
    for (int w = 0; w < 2; w++)
        for (int k = 0; k < wl->n[w]; k++) {
            double x = walls_disc_x(wl, w, k);
            for (int s = -1; s <= 1; s++) {
                double xb = x + s * wl->length_x;
                if (xb < lo || xb >= hi) continue;
                int i = base + m++;
                d->x[i] = x;
                d->y[i] = wl->y[w];
                d->vx[i] = wl->vx[w];
                d->vy[i] = wl->vy[w];
                d->w[i] = 0;
                d->rad[i] = wl->rad[w][k];
                d->gid[i] = wl->gid0[w] + k;
                d->shift[i] = (int8_t)s;
                d->wall_index[i] = k;
            }
        }
    d->n_wall = m;
}

void walls_update_images(const walls *wl, disc_arrays *d)
{
    int base = d->n_owned + d->n_ghost;
    for (int i = base; i < base + d->n_wall; i++) {
        int w = walls_of_gid(wl, d->gid[i]);
        int k = d->wall_index[i];
        d->x[i] = walls_disc_x(wl, w, k);
        d->y[i] = wl->y[w];
        d->vx[i] = wl->vx[w];
        d->vy[i] = wl->vy[w];
    }
}

double walls_inner_area(const walls *wl)
{
    double a = 0;
    for (int w = 0; w < 2; w++)
        for (int k = 0; k < wl->n[w]; k++) a += 0.5 * M_PI * wl->rad[w][k] * wl->rad[w][k];
    return a;
}
