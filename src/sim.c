/* sim.c: simulation state, one time step, and the preparation of the packing. */
#include "sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "fixedpoint.h"
#include "geometry.h"
#include "integrate.h"
#include "parallel.h"
#include "scene.h"

/* Preparation (MODEL.md "Reaching steady state": start near the expected
 * packing fraction): walls approach at PREP_DH_PER_STEP of H per step, the
 * fluid's y-velocity follows the walls affinely so the discs come along
 * without drag, friction off; then PREP_RELAX_STEPS with the walls still.
 * Both are per step at dt = t_0/10 and scale with the configured step, so
 * that the compression speed and the relaxation time in units of t_0 do not
 * depend on integrator.dt_over_t0 (at a fixed fraction per step, dt/t_0 =
 * 0.02 compressed 5 times faster and jammed at phi 0.755 instead of 0.78). */
#define PREP_DH_PER_STEP 6e-5 /* relative: dH/H per step, the same for any N */
#define PREP_RELAX_STEPS 2000
#define PREP_DT_OVER_T0 0.1   /* the step both are given for */
/* jammed before phi_start: wall pressure (P_ext) and overlap (fraction of safety.max_overlap) */
#define PREP_JAM_PRESSURE 10.0
#define PREP_JAM_OVERLAP 0.5

static void sim_common_init(simulation *s, const sc_config *c)
{
    memset(s, 0, sizeof *s);
    s->cfg = *c;
    shear_schedule_init(&s->sched, c);
    s->length_x = c->length_x;
    s->halo_width = config_halo_width(c);
    s->zeta = config_zeta(c);
    discs_init(&s->d);
    neighbor_init(&s->nl, c->mu_p > 0);
    neighbor_init(&s->nl_lub, 0);
    history_init(&s->hist);
    halo_init(&s->halo, c->length_x, s->halo_width);
    sample_init(&s->sample, (int)c->fabric_bins);
    s->cp = contact_params_from_config(c, s->sched.dt);
    s->need_rebuild = 1;
    s->p_ext = 1.0;
}

void sim_setup_walls(simulation *s, const sc_config *c, int64_t n, const double *wall_diam_bottom,
                     int n_bottom, const double *wall_diam_top, int n_top, double y_bottom, double y_top)
{
    sim_common_init(s, c);
    walls_init(&s->wl, wall_diam_bottom, n_bottom, wall_diam_top, n_top, c->length_x, y_bottom,
               y_top, n, s->zeta);
    s->cp.first_wall_gid = s->wl.gid0[0];
    s->cp.first_top_gid = s->wl.gid0[1];
}

int sim_add_disc(simulation *s, int64_t gid, double x, double y, double rad)
{
    double xw = periodic_wrap(x, s->length_x);
    if (strip_owner(xw, s->length_x, par_size()) != par_rank()) return -1;
    disc_arrays *d = &s->d;
    discs_reserve(d, d->n_owned + 1);
    int k = d->n_owned++;
    discs_clear_entry(d, k);
    d->x[k] = xw;
    d->y[k] = y;
    d->rad[k] = rad;
    d->gid[k] = gid;
    return k;
}

void sim_setup_direct(simulation *s, const sc_config *c, int64_t n, const double *x,
                      const double *y, const double *diam, const double *wall_diam_bottom,
                      int n_bottom, const double *wall_diam_top, int n_top, double y_bottom,
                      double y_top)
{
    sim_setup_walls(s, c, n, wall_diam_bottom, n_bottom, wall_diam_top, n_top, y_bottom, y_top);
    for (int64_t i = 0; i < n; i++) sim_add_disc(s, i, x[i], y[i], 0.5 * diam[i]);
}

void sim_free(simulation *s)
{
    discs_free(&s->d);
    walls_free(&s->wl);
    neighbor_free(&s->nl);
    neighbor_free(&s->nl_lub);
    history_free(&s->hist);
    halo_free(&s->halo);
    sample_free(&s->sample);
    lub_workspace_free(&s->lub);
    equil_free(s->eq);
    s->eq = NULL;
}

/* Bytes held now by a neighbour list, its half list and its scratch. */
static double list_bytes(const neighbor_list *nl)
{
    double b = (double)nl->cap_start * sizeof(int) + (double)nl->cap_entries * (sizeof(int) + (nl->with_history ? sizeof(double) : 0));
    b += (double)nl->cap_pairs * 4 * sizeof(int); /* the half list */
    if (nl->entry_pair) {
        b += (double)(nl->start[nl->n_owned] + 1 + nl->n_owned + 1) * sizeof(int);
        b += (double)(3 * (nl->n_blocks + 1)) * sizeof(int);
        b += ((double)nl->n_owned * nl->sum_width + 1) * sizeof(int); /* pass 2's table */
        b += ((double)nl->n_slots + 1) * 3 * sizeof(double) + (nl->pair_delta ? (double)nl->n_slots * sizeof(double) : 0);
    }
    b += (double)nl->cap_order * (2 * sizeof(int) + sizeof(double)); /* sort scratch */
    b += (double)(nl->cap_cells + nl->cap_items) * sizeof(int);
    return b;
}

/* Bytes held now by the engine's arrays. */
static double engine_bytes(const simulation *s)
{
    double b = (double)s->d.capacity * DISC_ENTRY_BYTES + list_bytes(&s->nl) + list_bytes(&s->nl_lub);
    const contact_history *h[2] = {&s->hist, &s->halo.scratch};
    for (int k = 0; k < 2; k++)
        b += (double)h[k]->cap_start * sizeof(int) + (double)h[k]->cap_entries * (sizeof(int64_t) + sizeof(double));
    b += 2.0 * s->halo.cap_send * sizeof(int);
    b += (double)(s->halo.out_left.capacity + s->halo.out_right.capacity + s->halo.in_left.capacity +
                  s->halo.in_right.capacity);
    return b;
}

double sim_memory_bytes(const simulation *s)
{
    double now = engine_bytes(s);
    return now > s->engine_peak_bytes ? now : s->engine_peak_bytes;
}

void sim_bulk_region(const simulation *s, double *y_lo, double *y_hi)
{
    *y_lo = s->wl.y[0] + s->cfg.bulk_margin;
    *y_hi = s->wl.y[1] - s->cfg.bulk_margin;
}

/* The largest engine footprint is reached inside a rebuild, while the
 * history, the grid and the lists coexist: record it there. */
static void note_engine_peak(simulation *s)
{
    double b = engine_bytes(s);
    if (b > s->engine_peak_bytes) s->engine_peak_bytes = b;
}

static void rebuild(simulation *s, int *escaped)
{
    disc_arrays *d = &s->d;
    if (s->history_valid) {
        s->history_valid = 0; /* restart: hist was loaded from a checkpoint */
    } else if (s->n_rebuilds) {
        neighbor_release_pairs(&s->nl); /* before the history exists: a lower peak */
        neighbor_extract_history(&s->nl, d, &s->hist);
        neighbor_release_entries(&s->nl); /* the build rewrites them all */
    } else {
        history_reserve(&s->hist, d->n_owned, 0);
        memset(s->hist.start, 0, (size_t)(d->n_owned + 1) * sizeof(int));
        s->hist.n_discs = d->n_owned;
    }
    neighbor_grid g = {
        .length_x = s->length_x,
        .x_lo = s->halo.x_lo - s->halo_width,
        .x_hi = s->halo.x_hi + s->halo_width,
        .y_lo = s->wl.y[0] - s->halo_width,
        .y_hi = s->wl.y[1] + s->halo_width,
        .cell_size = s->halo_width,
        .skin = s->cfg.skin,
    };
    timers_start(&s->tm, TIMER_COMM);
    *escaped += halo_migrate(&s->halo, d, &s->hist);
    timers_stop(&s->tm, TIMER_COMM);
    timers_start(&s->tm, TIMER_NEIGHBOR);
    neighbor_sort_owned(&s->nl, d, &g, &s->hist, &s->halo.scratch);
    note_engine_peak(s);
    history_free(&s->halo.scratch); /* the history before the sort */
    timers_stop(&s->tm, TIMER_NEIGHBOR);
    timers_start(&s->tm, TIMER_COMM);
    halo_build_ghosts(&s->halo, d);
    timers_stop(&s->tm, TIMER_COMM);
    timers_start(&s->tm, TIMER_NEIGHBOR);
    walls_append_images(&s->wl, d, s->halo.x_lo - s->halo_width, s->halo.x_hi + s->halo_width);
    neighbor_build(&s->nl, d, &g, &s->hist);
    if (s->cfg.scheme == SCHEME_LUBRICATION) {
        /* the lubrication partners in lists of their own, so that the contact kernel works
         * only the pairs within the skin (docs/lubrication.md, "Session 12") */
        neighbor_grid g_lub = g;
        g_lub.skin += s->cfg.lub_hmax;
        neighbor_build(&s->nl_lub, d, &g_lub, NULL);
        neighbor_release_scratch(&s->nl_lub);
    }
    note_engine_peak(s);
    /* Between rebuilds only the lists are needed: the springs now live in them. */
    history_free(&s->hist);
    neighbor_release_scratch(&s->nl);
    for (int i = 0; i < d->n_owned; i++) {
        d->x_build[i] = d->x[i];
        d->y_build[i] = d->y[i];
    }
    for (int w = 0; w < 2; w++) {
        s->wl.y_build[w] = s->wl.y[w];
        s->wl.X_build[w] = s->wl.X[w];
    }
    s->need_rebuild = 0;
    s->n_rebuilds++;
    timers_stop(&s->tm, TIMER_NEIGHBOR);
}

/* Since the last build: the largest displacement of a disc (d_abs), and the
 * largest departure from the affine map of the walls (d_nonaffine): the
 * displacement field interpolated linearly in y between the two walls'
 * displacements.  Sheared or compacting packings move mostly affinely, and
 * only the departure (plus the affine strain across a pair) can bring a pair
 * from outside the list into contact.  The map, for discs that have made
 * this step's move while the walls have not yet: the walls moved on at
 * their last velocity (the caller bounds the error). */
static void walls_affine_since_build(const simulation *s, double affine[5])
{
    const walls *wl = &s->wl;
    const double dt = s->sched.dt;
    double X[2], Y[2];
    for (int w = 0; w < 2; w++) {
        X[w] = wl->X[w] + wl->vx[w] * dt;
        Y[w] = wl->y[w] + wl->vy[w] * dt;
    }
    const double hb = wl->y_build[1] - wl->y_build[0];
    const double bx = X[0] - wl->X_build[0], by = Y[0] - wl->y_build[0];
    affine[0] = wl->y_build[0];
    affine[1] = bx;
    affine[2] = by;
    affine[3] = (X[1] - wl->X_build[1] - bx) / hb;
    affine[4] = (Y[1] - wl->y_build[1] - by) / hb;
}

/* A step longer than this is a runaway: half the skin, but at least
 * RUNAWAY_STEP_MIN.  It is not what keeps the lists valid (the rebuild
 * trigger checks the positions after every step, whatever the step's
 * length), so a small skin, which only makes the lists shorter, does not
 * tighten it below half the former default skin 0.15. */
#define RUNAWAY_STEP_MIN 0.075 /* d */
static double runaway_step(const sc_config *c)
{
    return fmax(0.5 * c->skin, RUNAWAY_STEP_MIN);
}

/* Names this rank's first fault (and the contacts' further ones) on stderr; the
 * run stops on every rank with fault_text set.  n_all: faults on all ranks. */
static void report_faults(simulation *s, const contact_result *cres, const integrate_result *ires,
                          int escaped, int overflow, int64_t n_all)
{
    fault_type kind = FAULT_NONE;
    long long gid = -1;
    double value = 0;
    if (cres->n_faults) {
        kind = cres->fault_kind[0];
        gid = (long long)cres->fault_gid[0];
        value = cres->fault_value[0];
    } else if (ires->n_faults) {
        kind = ires->fault_kind;
        gid = ires->fault_gid;
    } else if (escaped) {
        kind = FAULT_STRIP_JUMP;
    } else if (overflow) {
        kind = FAULT_FIXED_OVERFLOW;
    }
    if (kind)
        fprintf(stderr, "shearcell: numerical trouble on rank %d: %s (disc %lld, value %.6g); "
                        "%lld fault(s) on this rank\n",
                par_rank(), fault_name(kind), gid, value,
                (long long)(cres->n_faults + ires->n_faults + escaped + overflow));
    for (int k = 1; k < (cres->n_faults < CONTACT_MAX_FAULTS ? cres->n_faults : CONTACT_MAX_FAULTS); k++)
        fprintf(stderr, "shearcell:   also disc %lld: %s (%.6g)\n", (long long)cres->fault_gid[k],
                fault_name(cres->fault_kind[k]), cres->fault_value[k]);
    snprintf(s->fault_text, sizeof s->fault_text, "%lld fault(s) in all ranks", (long long)n_all);
}

/* On a sample step the bulk sums start with the discs' own terms; NULL on other steps. */
static sample_accum *sample_begin(simulation *s, const step_controls *ctl)
{
    if (!ctl->sample) return NULL;
    double lo, hi;
    sim_bulk_region(s, &lo, &hi);
    sample_clear(&s->sample, lo, hi);
    sample_add_discs(&s->sample, &s->d);
    return &s->sample;
}

/* The move's parameters for this step: imposed flow, drag, walls, the runaway bound. */
static overdamped_params step_params(const simulation *s, const step_controls *ctl, double H)
{
    const walls *wl = &s->wl;
    overdamped_params op = {
        .dt = s->sched.dt,
        .gdot = ctl->gdot,
        .y_mid = 0.5 * (wl->y[0] + wl->y[1]),
        .zeta = s->zeta,
        .zeta_r_coeff = 4.0 * M_PI / (1.0 - s->cfg.phi0),
        .y_min = wl->y[0],
        .y_max = wl->y[1],
        .max_step = runaway_step(&s->cfg),
    };
    if (ctl->compaction) {
        /* prescribed walls: their set speed; walls under pressure: their
         * speed in the last step (the affine flow follows the walls) */
        const double *vw = ctl->walls_follow_pressure ? wl->vy : ctl->wall_vy;
        op.compaction_y0 = wl->y[0];
        op.compaction_v0 = vw[0];
        op.compaction_rate = (vw[1] - vw[0]) / H;
    }
    return op;
}

/* Forces and move; moved[0], moved[1]: the largest displacement and departure from the walls'
 * affine map since the build (the rebuild trigger). */
static void forces_and_move(simulation *s, const step_controls *ctl, const overdamped_params *op,
                            sample_accum *sample, contact_result *cres, integrate_result *ires, double moved[2])
{
    disc_arrays *d = &s->d;
    const int lubricated = s->cfg.scheme == SCHEME_LUBRICATION && !ctl->force_overdamped;
    timers_start(&s->tm, TIMER_FORCE);
    if (!sample && s->cp.branch_free && !lubricated) {
        /* scheme 1 between samples: forces, move and trigger in one sweep */
        contact_move mv = {.op = *op};
        walls_affine_since_build(s, mv.affine);
        contact_forces_and_move(d, &s->nl, &s->cp, &mv, cres);
        *ires = mv.result;
        moved[0] = sqrt(mv.a2);
        moved[1] = sqrt(mv.e2);
        timers_stop(&s->tm, TIMER_FORCE);
        return;
    }
    contact_forces(d, &s->nl, &s->cp, sample, cres);
    timers_stop(&s->tm, TIMER_FORCE);
    timers_start(&s->tm, TIMER_INTEGRATE);
    if (lubricated)
        sim_lubrication_step(s, ctl, op, cres, sample, ires); /* scheme 2 */
    else
        integrate_overdamped(d, op, ires);
    timers_stop(&s->tm, TIMER_INTEGRATE);
    timers_start(&s->tm, TIMER_COMM);
    double affine[5], a2, e2;
    walls_affine_since_build(s, affine);
    neighbor_largest_departure(d->n_owned, affine, d->x, d->y, d->x_build, d->y_build, &a2, &e2);
    moved[0] = sqrt(a2);
    moved[1] = sqrt(e2);
    timers_stop(&s->tm, TIMER_COMM);
}

int sim_step(simulation *s, const step_controls *ctl)
{
    disc_arrays *d = &s->d;
    walls *wl = &s->wl;
    int escaped = 0;
    s->cp.friction = ctl->friction && s->cp.mu_p > 0;
    if (s->need_rebuild) rebuild(s, &escaped);
    else walls_update_images(wl, d);

    sample_accum *sample = sample_begin(s, ctl);
    const double H = walls_height(wl);
    const overdamped_params op = step_params(s, ctl, H);
    contact_result cres;
    integrate_result ires;
    double moved[3]; /* largest displacement and departure since the build, largest overlap */
    forces_and_move(s, ctl, &op, sample, &cres, &ires, moved);
    /* The branch-free loop evaluates every list entry; the scalar one skips
     * entries out of contact but mispredicts where contacts and gaps mix.
     * Measured (docs/performance.md): branch-free is faster in the dense
     * phi 0.8 packing, slower in the default scene (phi ~ 0.70); half the
     * entries in contact is a threshold between the two, not a measured
     * crossover.  Both give the same bits, so the choice may follow the packing.
     * Scheme 2's contact lists are scheme 1's (its lubrication partners have
     * lists of their own), so the same choice serves both. */
    s->cp.branch_free = 2 * cres.n_contacts > (int64_t)s->nl.start[d->n_owned];

    /* one exact reduction: wall forces, fault count, largest displacement;
     * the ghost refresh (this step's positions) runs while it is in flight */
    timers_start(&s->tm, TIMER_COMM);
    int overflow = cres.overflow || (sample && sample->overflow);
    int64_t sums[5] = {cres.wall_force[0], cres.wall_force[1], cres.wall_force[2],
                       cres.wall_force[3], cres.n_faults + ires.n_faults + escaped + overflow};
    moved[2] = cres.max_overlap; /* the step's largest overlap, all ranks */
    par_step_reduce_start(sums, 5, moved, 3);
    halo_update(&s->halo, d);
    par_step_reduce_finish(sums, 5, moved, 3);
    timers_stop(&s->tm, TIMER_COMM);
    for (int k = 0; k < 4; k++) s->wall_force[k] = fixed_to_double(sums[k]);

    if (sums[4] > 0) {
        report_faults(s, &cres, &ires, escaped, overflow, sums[4]);
        return EXIT_NUMERICAL;
    }

    const double step_w = walls_advance(wl, ctl->gdot, H, s->wall_force, s->p_ext * s->length_x,
                                        ctl->walls_follow_pressure, ctl->wall_vy, s->sched.dt);
    if (neighbor_rebuild_due(moved[1], step_w, walls_strain_since_build(wl), s->halo_width, s->cfg.skin,
                             moved[0], s->length_x / par_size(), par_size()))
        s->need_rebuild = 1;
    s->max_overlap = moved[2];
    if (moved[2] > s->max_overlap_run) s->max_overlap_run = moved[2];
    return 0;
}

int sim_create(simulation *s, const sc_config *c)
{
    scene sc;
    int failed = scene_generate(c, &sc);
    if (failed) {
        if (par_rank() == 0)
            fprintf(stderr, "shearcell: the scene generator could not place %lld discs without "
                            "overlap\n", (long long)c->n_discs);
        scene_free(&sc);
        return EXIT_RUNTIME;
    }
    sim_setup_walls(s, c, sc.n, sc.wall_diam[0], sc.n_wall[0], sc.wall_diam[1], sc.n_wall[1],
                    sc.y_bottom, sc.y_top);
    /* the discs arrive in chunks of ids (scene.h), each rank keeping its strip's */
    int64_t first, m;
    const double *x, *y, *rad;
    while ((m = scene_next_chunk(&sc, &first, &x, &y, &rad)) > 0)
        for (int64_t i = 0; i < m; i++) sim_add_disc(s, first + i, x[i], y[i], rad[i]);
    double h_target = sc.height_target;
    scene_free(&sc);

    /* compress to the start packing fraction, walls approaching symmetrically */
    step_controls ctl = {.gdot = 0, .walls_follow_pressure = 0, .compaction = 1, .friction = 0,
                         .force_overdamped = 1};
    /* disc area, from the scene's h_target = (area / phi_start + wall area) / L_x */
    const double disc_area = config_phi_start(c) * (c->length_x * h_target - walls_inner_area(&s->wl));
    s->max_overlap_run = 0;
    while (walls_height(&s->wl) > h_target) {
        double remaining = walls_height(&s->wl) - h_target;
        double dh = PREP_DH_PER_STEP * (c->dt_over_t0 / PREP_DT_OVER_T0) * walls_height(&s->wl);
        double v = remaining < dh ? 0.5 * remaining / s->sched.dt : 0.5 * dh / s->sched.dt;
        ctl.wall_vy[0] = v;
        ctl.wall_vy[1] = -v;
        int rc = sim_step(s, &ctl);
        if (rc) return rc;
        if (remaining < dh) break;
        /* A phi_start above jamming: the walls meet a solid packing and every
         * further step only deepens the overlaps, until safety.max_overlap
         * stops the run.  Stop compressing once the packing resists (wall
         * pressure PREP_JAM_PRESSURE P_ext) and its largest overlap reached
         * PREP_JAM_OVERLAP of safety.max_overlap; shear under P_ext then lets
         * the walls push out (docs/stability.md).  Both values are all-rank
         * reductions, so every rank stops at the same step. */
        const double p_walls = (s->wall_force[3] - s->wall_force[1]) / (2.0 * s->length_x);
        if (p_walls > PREP_JAM_PRESSURE && s->max_overlap > PREP_JAM_OVERLAP * c->max_overlap) {
            s->prep_jammed = 1;
            break;
        }
    }
    s->prep_phi = disc_area / (s->length_x * walls_height(&s->wl) - walls_inner_area(&s->wl));
    if (s->prep_jammed && par_rank() == 0)
        fprintf(stderr, "shearcell: note: system.phi_start = %.4g lies above the jamming point of this "
                        "packing: compression stopped at phi = %.4g, where the wall pressure reached "
                        "%.3g P_ext and the largest overlap %.3g d (%.0f%% of safety.max_overlap = %g); "
                        "under P_ext the walls push out\n",
                config_phi_start(c), s->prep_phi,
                (s->wall_force[3] - s->wall_force[1]) / (2.0 * s->length_x), s->max_overlap,
                100 * PREP_JAM_OVERLAP, c->max_overlap);
    step_controls relax = {.gdot = 0, .walls_follow_pressure = 0, .compaction = 0, .friction = 0,
                           .force_overdamped = 1};
    const long relax_steps = lround(PREP_RELAX_STEPS * (PREP_DT_OVER_T0 / c->dt_over_t0));
    for (long k = 0; k < relax_steps; k++) {
        int rc = sim_step(s, &relax);
        if (rc) return rc;
    }
    return 0;
}
