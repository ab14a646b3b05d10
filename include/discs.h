/* discs.h: local disc storage, structure of arrays.
 *
 * Local index ranges: [0, n_owned) discs this rank integrates,
 * [n_owned, n_owned + n_ghost) copies of neighbour strips' discs,
 * then n_wall images of wall discs.  x is never wrapped into [0, L_x)
 * (its bits then do not depend on the rebuild schedule); cells and strips
 * use periodic_wrap(x) + shift * L_x, where `shift` (-1, 0, +1) is the
 * periodic image of a ghost or wall image.
 * Pair geometry always uses the minimum image, so a pair is computed with
 * the same bits whichever rank holds it. */
#ifndef SHEARCELL_DISCS_H
#define SHEARCELL_DISCS_H

#include <stdint.h>

typedef struct {
    int n_owned, n_ghost, n_wall;
    int capacity;
    double *x, *y;     /* centre */
    double *vx, *vy;   /* velocity of the last step */
    double *w;         /* angular velocity of the last step (counter-clockwise) */
    double *rad;       /* radius a_i */
    int64_t *gid;      /* global id: flowing 0..N-1, bottom wall, then top wall */
    int8_t *shift;     /* periodic image used for binning */
    int *wall_index;   /* wall images: disc index within its wall, else -1 */
    double *fx, *fy, *tq;       /* contact force and torque (owned) */
    double *x_build, *y_build;  /* position at the last neighbour-list build (owned) */
} disc_arrays;

void discs_init(disc_arrays *d);
void discs_free(disc_arrays *d);
/* Grows every array to hold at least n local entries (keeps contents). */
void discs_reserve(disc_arrays *d, int n);
static inline int discs_n_local(const disc_arrays *d) { return d->n_owned + d->n_ghost + d->n_wall; }
/* Copies local entry src to dst (all per-disc fields). */
void discs_copy(disc_arrays *d, int dst, int src);

#endif
