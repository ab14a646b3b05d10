/* contact.h: the contact force law (MODEL.md "Contacts").
 *
 * Harmonic normal spring -k_n delta n on i, tangential spring xi along
 * t = (-n_y, n_x) incremented by the relative tangential velocity times dt,
 * capped by Coulomb's k_t |xi| <= mu_p k_n delta (sliding), torque -a k_t xi
 * on each disc.  Forces on owned discs are summed over their neighbour list
 * in partner-id order. */
#ifndef SHEARCELL_CONTACT_H
#define SHEARCELL_CONTACT_H

#include <stdint.h>

#include "config.h"
#include "discs.h"
#include "fault.h"
#include "integrate.h"
#include "measure.h"
#include "neighbor.h"

typedef struct {
    double kn, kt, mu_p, dt, length_x;
    int friction;          /* 0: no tangential spring at all */
    int branch_free;       /* steps without sampling: the branch-free loop (pays in dense packings) */
    int64_t first_wall_gid, first_top_gid;
    double max_overlap;    /* overlap beyond this is numerical trouble */
} contact_params;

/* The parameters of a configuration's force law at time step dt: k_n = kn_over_P P_ext,
 * k_t = kt_over_kn k_n, friction when mu_p > 0; no walls yet (first ids at the end of
 * the id range: sim_setup_walls sets them).  Used by the engine and the tests alike. */
contact_params contact_params_from_config(const sc_config *c, double dt);

#define CONTACT_MAX_FAULTS 8

typedef struct {
    int64_t wall_force[4]; /* fixed point: bottom fx, fy, top fx, fy (force by discs on walls) */
    int64_t n_faults;
    int64_t fault_gid[CONTACT_MAX_FAULTS];
    double fault_value[CONTACT_MAX_FAULTS];
    fault_type fault_kind[CONTACT_MAX_FAULTS]; /* FAULT_OVERLAP or FAULT_NONFINITE_FORCE */
    int overflow;
    double max_overlap;    /* largest overlap seen on this rank */
    int64_t n_contacts;    /* contacts counted from owned discs (each pair of owned discs twice) */
} contact_result;

/* One pair, seen from i.  Updates *xi (NULL when frictionless).  Returns 1
 * when the pair is in contact; f and torque_i are the force and torque on i. */
typedef struct {
    double fx, fy, torque_i, torque_j;
    double delta, nx, ny, fn, ft;
    int sliding;
} pair_force;

int contact_pair(const contact_params *p, double dx, double dy, double ai, double aj,
                 double vxi, double vyi, double wi, double vxj, double vyj, double wj,
                 double *xi, pair_force *out);

/* A contact as stored between steps (overlap delta, spring xi, or NULL when the
 * pair has no spring): its normal force, the tangential force on i along t, and
 * whether it slides (the spring at the Coulomb limit).  Snapshots report
 * contacts through this, at the positions after the step that set the spring. */
typedef struct {
    double fn, ft;
    int sliding;
} contact_state;

contact_state contact_stored_state(const contact_params *p, double delta, const double *xi);

/* Forces and torques on all owned discs (d->fx, fy, tq); wall forces and
 * faults into res; bulk sums into sample when it is not NULL. */
void contact_forces(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                    sample_accum *sample, contact_result *res);

/* A stepping step of scheme 1 in one sweep over the discs: the forces of
 * contact_forces on a step that does not sample (the stepping kernel), each
 * block of discs moved (integrate_overdamped_range) as soon as its sums are
 * done, and the rebuild trigger's displacements measured on the way: the
 * same bits as contact_forces, integrate_overdamped and the trigger's scan
 * in turn.  d->fx, fy, tq are not stored: only the move reads them. */
typedef struct {
    overdamped_params op;
    double affine[5];        /* the walls' affine map since the build (neighbor_departure) */
    integrate_result result; /* out: faults of the move */
    double a2, e2;           /* out: largest squared displacement and departure since the build */
} contact_move;

void contact_forces_and_move(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                             contact_move *move, contact_result *res);

/* O(N^2) reference for tests: forces on owned discs from every local entry,
 * without history (fresh springs, xi = v_t dt). */
void contact_forces_brute_force(const disc_arrays *d, const contact_params *p, double *fx,
                                double *fy, double *tq);

#endif
