/* discs.c: growth and copying of the structure-of-arrays disc storage. */
#include "discs.h"

#include <stdlib.h>
#include <string.h>

#include "error.h"

void discs_init(disc_arrays *d) { memset(d, 0, sizeof *d); }

#define GROW(field, n) d->field = sc_realloc(d->field, (size_t)(n) * sizeof *d->field)

void discs_reserve(disc_arrays *d, int n)
{
    if (n <= d->capacity) return;
    int cap = n + n / 8 + 64; /* ghosts and migrants come and go: a little headroom */
    GROW(x, cap); GROW(y, cap); GROW(vx, cap); GROW(vy, cap); GROW(w, cap); GROW(rad, cap);
    GROW(gid, cap); GROW(shift, cap); GROW(wall_index, cap);
    GROW(fx, cap); GROW(fy, cap); GROW(tq, cap); GROW(x_build, cap); GROW(y_build, cap);
    d->capacity = cap;
}

void discs_copy(disc_arrays *d, int dst, int src)
{
    d->x[dst] = d->x[src]; d->y[dst] = d->y[src];
    d->vx[dst] = d->vx[src]; d->vy[dst] = d->vy[src]; d->w[dst] = d->w[src];
    d->rad[dst] = d->rad[src]; d->gid[dst] = d->gid[src]; d->shift[dst] = d->shift[src];
    d->wall_index[dst] = d->wall_index[src];
    d->fx[dst] = d->fx[src]; d->fy[dst] = d->fy[src]; d->tq[dst] = d->tq[src];
    d->x_build[dst] = d->x_build[src]; d->y_build[dst] = d->y_build[src];
}

void discs_free(disc_arrays *d)
{
    free(d->x); free(d->y); free(d->vx); free(d->vy); free(d->w); free(d->rad);
    free(d->gid); free(d->shift); free(d->wall_index);
    free(d->fx); free(d->fy); free(d->tq); free(d->x_build); free(d->y_build);
    memset(d, 0, sizeof *d);
}
