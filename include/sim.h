/* sim.h: the simulation state and one time step.
 *
 * A step: rebuild lists if any disc may have moved half a skin, refresh
 * wall images, contact forces (optionally sampling the bulk), overdamped
 * update of the flowing discs, one exact reduction (wall forces, faults,
 * largest displacement), wall update, ghost refresh. */
#ifndef SHEARCELL_SIM_H
#define SHEARCELL_SIM_H

#include <stdint.h>

#include "config.h"
#include "contact.h"
#include "discs.h"
#include "equilibrate.h"
#include "halo.h"
#include "integrate.h"
#include "lubrication.h"
#include "measure.h"
#include "neighbor.h"
#include "shear.h"
#include "timers.h"
#include "walls.h"

typedef struct {
    sc_config cfg;
    shear_schedule sched;
    double length_x, halo_width, zeta;
    disc_arrays d;
    walls wl;
    neighbor_list nl;       /* contacts: partners within a_i + a_j + skin, with the springs */
    neighbor_list nl_lub;   /* scheme 2's lubrication partners (a_i + a_j + skin + h_max), no springs */
    contact_history hist;
    halo_state halo;
    contact_params cp;
    sample_accum sample;
    int need_rebuild;
    int history_valid;      /* restart: hist holds the owned discs' history for the next rebuild */
    int64_t n_rebuilds;
    double engine_peak_bytes; /* largest engine footprint so far (inside a rebuild) */
    int64_t step;           /* steps since shear start */
    double wall_force[4];   /* last step: bottom fx, fy, top fx, fy */
    double max_overlap;     /* last step, all ranks */
    double max_overlap_run; /* largest max_overlap since it was last reset (sim_create, run_shear) */
    double p_ext;           /* imposed pressure on the walls this step (1, or pressure.step_factor after the step) */
    double prep_phi;        /* packing fraction the preparation's compression reached */
    int prep_jammed;        /* 1: compression stopped early, the packing jammed (sim_create) */
    equilibrator *eq;       /* run.equilibrate's test and decision (NULL: off) */
    timers tm;
    lub_workspace lub;      /* scheme 2 scratch */
    lub_result lub_last;    /* scheme 2: the last step's solve (iterations, smallest gap) */
    /* first fault of the last step (valid when sim_step returned non-zero) */
    char fault_text[512];
} simulation;

typedef struct {
    double gdot;
    int walls_follow_pressure; /* 0: walls move at wall_vy */
    double wall_vy[2];
    int compaction;            /* fluid y-velocity interpolates the walls' */
    int friction;
    int sample;                /* accumulate a sample into sim->sample */
    int force_overdamped;      /* scheme 1 this step whatever the configuration (preparation) */
} step_controls;

/* Builds the scene, distributes it over the strips and compresses it to
 * the start packing fraction.  Returns 0 or an exit code (rank-collective). */
int sim_create(simulation *s, const sc_config *c);
void sim_free(simulation *s);
/* One step; returns 0, or EXIT_NUMERICAL on every rank with fault_text set. */
int sim_step(simulation *s, const step_controls *ctl);
/* Bytes this rank held in the engine's arrays (discs, lists, history, cell
 * grid, halo buffers), by capacity, at their largest (inside a rebuild): the
 * memory that grows with N. */
double sim_memory_bytes(const simulation *s);
/* Scheme 2 velocity and position update of one step (sim_lubrication.c):
 * called by sim_step after the contact forces; adds the lubrication force on
 * the walls to cres and the lubrication stress to sample. */
void sim_lubrication_step(simulation *s, const step_controls *ctl, const overdamped_params *op,
                          contact_result *cres, sample_accum *sample, integrate_result *ires);
/* Bulk region at the current wall positions. */
void sim_bulk_region(const simulation *s, double *y_lo, double *y_hi);
/* A state without discs: the configuration, and the walls for n flowing discs. */
void sim_setup_walls(simulation *s, const sc_config *c, int64_t n, const double *wall_diam_bottom,
                     int n_bottom, const double *wall_diam_top, int n_top, double y_bottom, double y_top);
/* Appends disc gid (at rest, x wrapped into the channel) if its strip is
 * this rank's: returns its local index, or -1.  Discs added in id order
 * are stored in id order. */
int sim_add_disc(simulation *s, int64_t gid, double x, double y, double rad);
/* Adds local discs and sets up walls directly (tests). */
void sim_setup_direct(simulation *s, const sc_config *c, int64_t n, const double *x,
                      const double *y, const double *diam, const double *wall_diam_bottom,
                      int n_bottom, const double *wall_diam_top, int n_top, double y_bottom,
                      double y_top);

#endif
