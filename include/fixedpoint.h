/* fixedpoint.h: order-independent accumulation.
 *
 * Sums that feed back into the dynamics (wall forces) or that are reported
 * (stress, fabric) are accumulated as 64-bit fixed-point integers with a
 * resolution of 2^-32.  Integer addition is associative, so the result is
 * the same bits whatever the number of ranks or the order of the terms. */
#ifndef SHEARCELL_FIXEDPOINT_H
#define SHEARCELL_FIXEDPOINT_H

#include <math.h>
#include <stdint.h>

#define FIXED_SCALE 4294967296.0 /* 2^32 */
#define FIXED_LIMIT 2.0e9        /* |value| beyond this would overflow a sum */

/* Converts one term; a term out of range sets *overflow (numerical trouble). */
static inline int64_t fixed_from_double(double v, int *overflow)
{
    if (!(fabs(v) < FIXED_LIMIT)) { /* also catches NaN */
        *overflow = 1;
        return 0;
    }
    return (int64_t)llrint(v * FIXED_SCALE);
}

static inline double fixed_to_double(int64_t v) { return (double)v / FIXED_SCALE; }

#endif
