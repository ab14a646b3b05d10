/* test_support.h: helpers shared by the cmocka unit tests.
 *
 * Every helper is static inline so that a test file that does not use one
 * does not trip -Wunused-function (warnings are errors). */
#ifndef SHEARCELL_TEST_SUPPORT_H
#define SHEARCELL_TEST_SUPPORT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
/* cmocka needs the three headers above first */
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "contact.h"
#include "discs.h"
#include "fixedpoint.h"
#include "geometry.h"
#include "integrate.h"
#include "measure.h"
#include "neighbor.h"
#include "parallel.h"
#include "shear.h"
#include "sim.h"
#include "walls.h"

/* MPI singleton start (no mpirun), allowed as root; call first in main. */
static inline void ts_mpi_init(int *argc, char ***argv)
{
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
    par_init(argc, argv);
}

/* Deterministic generator (splitmix64): the tests do not depend on GSL's
 * stream, and every run sees the same numbers. */
typedef struct {
    uint64_t s;
} ts_rng;

static inline uint64_t ts_next(ts_rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1). */
static inline double ts_uniform(ts_rng *r) { return (double)(ts_next(r) >> 11) * 0x1.0p-53; }
static inline double ts_range(ts_rng *r, double lo, double hi) { return lo + (hi - lo) * ts_uniform(r); }

/* Default configuration, checked valid. */
static inline sc_config ts_default_config(void)
{
    sc_config c;
    config_set_defaults(&c);
    return c;
}

/* Contact parameters of a configuration (contact_params_from_config, as the engine builds them). */
static inline contact_params ts_contact_params(const sc_config *c, double dt)
{
    contact_params p = contact_params_from_config(c, dt);
    p.max_overlap = 1.0; /* the tests' random packings overlap more than a run allows */
    return p;
}

/* Appends one local entry to d (owned, ghost or wall image: the caller
 * sets the counts). */
static inline int ts_push_disc(disc_arrays *d, int k, double x, double y, double rad, int64_t gid,
                               int shift)
{
    discs_reserve(d, k + 1);
    discs_clear_entry(d, k);
    d->x[k] = x;
    d->y[k] = y;
    d->rad[k] = rad;
    d->gid[k] = gid;
    d->shift[k] = (int8_t)shift;
    d->x_build[k] = x;
    d->y_build[k] = y;
    return k + 1;
}

/* A tiny scene by hand, laid out like a 1-rank run sees it: n owned discs
 * with x in [0, L), then ghost images (copies of the owned discs within
 * `halo` of an edge, x unchanged, shift +1 / -1 as halo.c sets them), then
 * optional wall rows (gids from first_wall_gid, touching discs of diameter
 * L / n_wall at y_wall[0], y_wall[1]).  Owned gids are a permutation of
 * 0..n-1 so the storage order differs from the id order. */
static inline void ts_add_ghosts_and_walls(disc_arrays *d, double L, double halo, int n_wall,
                                           const double y_wall[2], int64_t first_wall_gid)
{
    int n = d->n_owned, k = n;
    for (int i = 0; i < n; i++) {
        double xw = periodic_wrap(d->x[i], L);
        for (int shift = 1; shift >= -1; shift -= 2) {
            if (shift > 0 ? xw >= halo : L - xw > halo) continue;
            k = ts_push_disc(d, k, d->x[i], d->y[i], d->rad[i], d->gid[i], shift);
            discs_copy_fields(d, k - 1, i, DISC_GHOSTED); /* what halo.c sends a ghost */
        }
    }
    d->n_ghost = k - n;
    int m = k;
    for (int w = 0; w < 2 && n_wall > 0; w++)
        for (int q = 0; q < n_wall; q++) {
            double a = 0.5 * L / n_wall, x = (q + 0.5) * 2 * a;
            int64_t gid = first_wall_gid + (int64_t)w * n_wall + q;
            for (int s = -1; s <= 1; s++) {
                double xb = x + s * L;
                if (xb < -halo || xb >= L + halo) continue;
                m = ts_push_disc(d, m, x, y_wall[w], a, gid, s);
                d->wall_index[m - 1] = q;
            }
        }
    d->n_wall = m - k;
}

/* n owned discs at uniform random positions x in [0, L), y in [y0, y1),
 * diameters uniform in [1-p, 1+p], random velocities of scale vscale
 * (overlaps allowed: the lists and the force law do not care). */
static inline void ts_random_discs(disc_arrays *d, int n, double L, double y0, double y1, double p,
                                   double vscale, uint64_t seed)
{
    ts_rng r = {seed};
    discs_init(d);
    int64_t *perm = malloc((size_t)n * sizeof *perm);
    for (int i = 0; i < n; i++) perm[i] = i;
    for (int i = n - 1; i > 0; i--) {
        int j = (int)(ts_uniform(&r) * (i + 1));
        int64_t t = perm[i];
        perm[i] = perm[j];
        perm[j] = t;
    }
    for (int i = 0; i < n; i++) {
        double diam = ts_range(&r, 1 - p, 1 + p);
        ts_push_disc(d, i, ts_range(&r, 0, L), ts_range(&r, y0, y1), 0.5 * diam, perm[i], 0);
        d->vx[i] = vscale * ts_range(&r, -1, 1);
        d->vy[i] = vscale * ts_range(&r, -1, 1);
        d->w[i] = vscale * ts_range(&r, -1, 1);
    }
    d->n_owned = n;
    free(perm);
}

/* Local index of the owned disc with global id gid, or -1. */
static inline int ts_find_owned(const disc_arrays *d, int64_t gid)
{
    for (int i = 0; i < d->n_owned; i++)
        if (d->gid[i] == gid) return i;
    return -1;
}

/* Rows of touching wall discs of diameter L / n (the same for both walls). */
static inline double *ts_wall_row(double L, int n)
{
    double *w = malloc((size_t)n * sizeof *w);
    for (int k = 0; k < n; k++) w[k] = L / n;
    return w;
}

/* |a - b| <= tol, with a message naming both values. */
#define TS_ASSERT_CLOSE(a, b, tol)                                                           \
    do {                                                                                     \
        double ts_a_ = (a), ts_b_ = (b), ts_t_ = (tol);                                      \
        if (!(fabs(ts_a_ - ts_b_) <= ts_t_))                                                  \
            fail_msg("%s = %.17g, %s = %.17g, differ by %.3g > %.3g", #a, ts_a_, #b, ts_b_,    \
                     fabs(ts_a_ - ts_b_), ts_t_);                                            \
    } while (0)

/* Bitwise equality of two doubles. */
#define TS_ASSERT_BITS(a, b)                                                                 \
    do {                                                                                     \
        double ts_a_ = (a), ts_b_ = (b);                                                     \
        if (memcmp(&ts_a_, &ts_b_, sizeof ts_a_))                                            \
            fail_msg("%s = %.17g and %s = %.17g are not the same bits", #a, ts_a_, #b, ts_b_); \
    } while (0)

#endif
