/* integrate.h: scheme 1, overdamped force balance (MODEL.md).
 *
 * u_i = u_f(y_i) + F_i/zeta,  w_i = omega_f + T_i/zeta_r,i, then explicit
 * Euler positions.  u_f = (gdot (y - y_mid), v_c(y)) where v_c is the
 * affine compaction velocity (zero except while preparing the packing). */
#ifndef SHEARCELL_INTEGRATE_H
#define SHEARCELL_INTEGRATE_H

#include <math.h>

#include "discs.h"
#include "fault.h"

typedef struct {
    double dt;
    double gdot;            /* imposed shear rate this step */
    double y_mid;           /* (y_top + y_bot)/2 */
    double zeta;            /* 3 pi eta_f/(1 - phi0) */
    double zeta_r_coeff;    /* zeta_r,i = coeff * a_i^2 = pi d_i^2/(1 - phi0) */
    double compaction_y0, compaction_v0, compaction_rate; /* v_c = v0 + rate (y - y0) */
    double y_min, y_max;    /* a disc centre outside has escaped the channel */
    double max_step;        /* a larger displacement in one step is a runaway */
} overdamped_params;

typedef struct {
    int n_faults;
    long long fault_gid;
    fault_type fault_kind;   /* of the first fault: FAULT_LEFT_CHANNEL, _RUNAWAY_STEP, _NONFINITE_POSITION */
} integrate_result;

void integrate_overdamped(disc_arrays *d, const overdamped_params *p, integrate_result *res);
/* The same move for owned discs [i0, i1) only, their forces and torques
 * in fx, fy, tq (disc i0 first), without naming the faults: returns whether
 * one of them is a fault (integrate_name_faults names it).  The stepping
 * kernel moves each block of discs as soon as its forces are summed
 * (contact.c). */
int integrate_overdamped_range(disc_arrays *d, const overdamped_params *p, int i0, int i1,
                               const double *fx, const double *fy, const double *tq);
/* Names the discs whose move was a fault (rare: the run stops). */
void integrate_name_faults(const disc_arrays *d, const overdamped_params *p, integrate_result *res);

/* Fault of one disc's move by (sx, sy) to (x, y), 0 if none; shared by both schemes. */
static inline fault_type integrate_move_fault(double max_step, double y_min, double y_max, double sx,
                                              double sy, double x, double y)
{
    if (!(sx * sx + sy * sy <= max_step * max_step)) return FAULT_RUNAWAY_STEP;
    if (!(y > y_min && y < y_max)) return FAULT_LEFT_CHANNEL;
    if (!isfinite(x)) return FAULT_NONFINITE_POSITION;
    return FAULT_NONE;
}

/* Counts a fault, keeping the first one's disc and kind. */
static inline void integrate_record_fault(integrate_result *res, long long gid, fault_type kind)
{
    if (!res->n_faults) {
        res->fault_gid = gid;
        res->fault_kind = kind;
    }
    res->n_faults++;
}

#endif
