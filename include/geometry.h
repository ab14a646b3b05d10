/* geometry.h: periodic geometry helpers shared by every module. */
#ifndef SHEARCELL_GEOMETRY_H
#define SHEARCELL_GEOMETRY_H

#include <math.h>

/* Minimum-image separation along the periodic x axis.  rint is symmetric,
 * so the result for (j, i) is the exact negative of the result for (i, j). */
static inline double periodic_dx(double dx, double length)
{
    return dx - length * rint(dx * (1.0 / length)); /* the inverse is hoisted out of loops */
}

/* Wraps x into [0, length). */
static inline double periodic_wrap(double x, double length)
{
    double w = fmod(x, length);
    if (w < 0) w += length;
    if (w >= length) w -= length;
    return w;
}

/* Strip (rank) that owns position x in [0, length). */
static inline int strip_owner(double x, double length, int n_strips)
{
    int r = (int)floor(x * n_strips / length);
    if (r < 0) r = 0;
    if (r >= n_strips) r = n_strips - 1;
    return r;
}

/* Area of the part of a disc (centre y, radius a) with lo < y' < hi. */
static inline double disc_area_between(double y, double a, double lo, double hi)
{
    /* Area of the cap of a unit-free disc below height h measured from the centre. */
#define SC_CAP_BELOW(h) ((h) <= -a ? 0.0 : (h) >= a ? M_PI * a * a \
    : a * a * acos(-(h) / a) + (h) * sqrt(a * a - (h) * (h)))
    double below_hi = SC_CAP_BELOW(hi - y);
    double below_lo = SC_CAP_BELOW(lo - y);
#undef SC_CAP_BELOW
    return below_hi - below_lo;
}

#endif
