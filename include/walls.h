/* walls.h: the two rough walls, rigid rows of fused discs.
 *
 * Wall 0 is the bottom, wall 1 the top.  Each wall's reference line is the
 * line through its disc centres (y); H = y[1] - y[0].  Every rank holds both
 * walls whole (they are ~L_x discs), so their motion needs no messages once
 * the contact forces on them are summed across ranks. */
#ifndef SHEARCELL_WALLS_H
#define SHEARCELL_WALLS_H

#include <stdint.h>

#include "discs.h"

enum { WALL_BOTTOM = 0, WALL_TOP = 1 };

typedef struct {
    int n[2];           /* discs per wall */
    double *x0[2];      /* centre x at zero displacement */
    double *rad[2];
    int64_t gid0[2];    /* global id of each wall's first disc */
    double y[2];        /* reference line */
    double X[2];        /* cumulative x displacement */
    double vx[2], vy[2];/* velocity during the last step */
    double zeta_w[2];   /* N_w zeta */
    double y_build[2], X_build[2]; /* at the last neighbour-list build */
    double length_x;
} walls;

/* Wall discs' diameters are given (drawn from the disc distribution and
 * scaled so that each row tiles L_x exactly: the discs touch). */
void walls_init(walls *wl, const double *diam_bottom, int n_bottom, const double *diam_top,
                int n_top, double length_x, double y_bottom, double y_top, int64_t first_gid,
                double zeta);
void walls_free(walls *wl);
/* One step of the walls: x-velocities -/+ gdot H / 2 (the imposed shear), y-velocities
 * from the force balance zeta_w v = F_y -/+ P_ext L_x (follow_pressure; wall_force:
 * bottom fx, fy, top fx, fy, the discs' force on the walls) or the prescribed
 * prescribed_vy, then the positions moved by dt.  Returns the larger of the two walls'
 * change of velocity times dt (the rebuild test's margin, neighbor_rebuild_due). */
double walls_advance(walls *wl, double gdot, double H, const double wall_force[4], double load,
                     int follow_pressure, const double prescribed_vy[2], double dt);
/* The affine shear strain of the channel since the last list build: the walls' relative
 * displacement over the height at the build. */
double walls_strain_since_build(const walls *wl);
static inline double walls_height(const walls *wl) { return wl->y[1] - wl->y[0]; }
double walls_disc_x(const walls *wl, int wall, int k);
/* Which wall a global id belongs to, or -1 for a flowing disc. */
static inline int walls_of_gid(const walls *wl, int64_t gid)
{
    if (gid < wl->gid0[0]) return -1;
    return gid < wl->gid0[1] ? WALL_BOTTOM : WALL_TOP;
}
/* Appends the images of wall discs whose x lies in [lo, hi) to the local
 * arrays (after owned and ghost discs). */
void walls_append_images(const walls *wl, disc_arrays *d, double lo, double hi);
/* Refreshes the appended images from the current wall state. */
void walls_update_images(const walls *wl, disc_arrays *d);
/* Area of the wall discs' halves that lie inside the channel. */
double walls_inner_area(const walls *wl);

#endif
