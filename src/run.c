/* run.c: the shear loop: imposed flow, samples on schedule, progress line. */
#include "run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <math.h>

#include "checkpoint_io.h"
#include "diagnostics_run.h"
#include "error.h"
#include "parallel.h"
#include "signals.h"

/* Flushes the time series (rank 0) and writes the checkpoint for the state
 * after s->step steps, n_rows samples. */
static int write_checkpoint(simulation *s, timeseries_writer *tw, const char *out_dir, int64_t n_rows,
                            const snapshot_catalog *cat, run_stats *st)
{
    timers_start(&s->tm, TIMER_OUTPUT);
    const double t0 = par_wtime();
    int rc = par_agree_status(par_rank() == 0 && timeseries_flush(tw) ? EXIT_RUNTIME : 0);
    double bytes = 0;
    if (!rc) rc = checkpoint_write(s, out_dir, n_rows, cat, &bytes);
    st->checkpoint_seconds += par_wtime() - t0;
    st->checkpoint_bytes += bytes;
    st->n_checkpoints++;
    timers_stop(&s->tm, TIMER_OUTPUT);
    return rc;
}

/* At the sample boundary after step n: a snapshot when the absolute strain
 * crossed a multiple of output.snapshot_strain since the previous sample
 * (so the schedule needs no state and survives a restart), and a
 * checkpoint when a signal arrived on any rank or rank 0's clock says so. */
static int sample_boundary_output(simulation *s, timeseries_writer *tw, const char *out_dir, int64_t n,
                                  snapshot_catalog *cat, run_stats *st, double *last_checkpoint)
{
    const shear_schedule *sc = &s->sched;
    const int64_t sps = sc->steps_per_sample;
    const double ss = s->cfg.snapshot_strain;
    int rc = 0;
    if (ss > 0) {
        int64_t idx = (int64_t)floor(shear_abs_strain(sc, (double)(n + 1) * sc->dt) / ss + 1e-9);
        int64_t prev = n >= sps
            ? (int64_t)floor(shear_abs_strain(sc, (double)(n + 1 - sps) * sc->dt) / ss + 1e-9) : -1;
        if (idx > prev) {
            timers_start(&s->tm, TIMER_OUTPUT);
            const double t0 = par_wtime();
            double bytes = 0;
            rc = snapshot_write(s, out_dir, idx, cat, &bytes);
            st->snapshot_seconds += par_wtime() - t0;
            st->snapshot_bytes += bytes;
            st->n_snapshots++;
            timers_stop(&s->tm, TIMER_OUTPUT);
            if (rc) return rc;
        }
    }
    int64_t flags[2] = {signals_pending() != 0, 0};
    if (par_rank() == 0 && s->cfg.checkpoint_minutes > 0 &&
        par_wtime() - *last_checkpoint >= 60.0 * s->cfg.checkpoint_minutes)
        flags[1] = 1;
    par_sum_i64(flags, 2);
    if (flags[0] || flags[1]) {
        rc = write_checkpoint(s, tw, out_dir, n / sps + 1, cat, st);
        *last_checkpoint = par_wtime();
        if (!rc && flags[0]) {
            if (par_rank() == 0)
                fprintf(stderr, "shearcell: signal received: checkpoint written at step %lld (absolute strain %.6g); "
                                "stopping with exit code %d (restart with --restart %s/%s)\n",
                        (long long)s->step, shear_abs_strain(sc, (double)s->step * sc->dt), EXIT_CHECKPOINTED,
                        out_dir, CHECKPOINT_NAME);
            rc = EXIT_CHECKPOINTED;
        }
    }
    return rc;
}

void run_fault_dump(simulation *s, const char *out_dir, long long step, int shearing)
{
    const shear_schedule *sc = &s->sched;
    char where[256], note[1024];
    if (shearing)
        snprintf(where, sizeof where, "at step %lld, time %.6g, absolute strain %.6g", step,
                 (double)step * sc->dt, shear_abs_strain(sc, (double)step * sc->dt));
    else
        snprintf(where, sizeof where, "while preparing the packing (before shear, strain 0)");
    snprintf(note, sizeof note, "run stopped %s: %s (the discs are named on stderr)", where, s->fault_text);
    int drc = snapshot_write_fault(s, out_dir, note);
    if (par_rank() == 0)
        fprintf(stderr, "shearcell: run stopped %s: %s; %s %s/%s\n", where, s->fault_text,
                drc ? "could not write the fault snapshot" : "state of every disc in", out_dir,
                SNAPSHOT_FAULT_NAME);
}

/* Test hook (docs/reliability.md): SHEARCELL_TEST_INJECT_NAN=STEP[:GID] sets
 * x of disc GID (default 0) to NaN just before shear step STEP, so that the
 * numerical-fault path can be tested deterministically.  Not for production. */
static void parse_nan_hook(long long *step, long long *gid)
{
    const char *e = getenv("SHEARCELL_TEST_INJECT_NAN");
    *step = -1;
    *gid = 0;
    if (!e || !*e) return;
    char *end;
    *step = strtoll(e, &end, 10);
    if (*end == ':') *gid = strtoll(end + 1, NULL, 10);
}

/* Imposed wall pressure for the step starting at time t: P_ext = 1 until the
 * absolute strain reaches pressure.step_strain, pressure.step_factor from
 * then on (docs/model.md).  A function of t alone, so a restart needs no state. */
static double run_p_ext(const simulation *s, double t)
{
    const sc_config *c = &s->cfg;
    if (!(c->pressure_step_strain > 0)) return 1.0;
    return shear_abs_strain(&s->sched, t) >= c->pressure_step_strain - 1e-12 ? c->pressure_step_factor : 1.0;
}

/* The absolute strain of sample k. */
static double sample_strain_abs(const shear_schedule *sc, int64_t k)
{
    return shear_abs_strain(sc, (double)(k * sc->steps_per_sample) * sc->dt);
}

/* run.equilibrate, after sample k is written: feeds it (every rank the same
 * reduced values, so every rank decides alike); a test is reported on
 * stderr, and the decision ends the run with this sample: rank 0 flags the
 * window's rows, *total_steps becomes this step + 1. */
static int equil_sample(simulation *s, timeseries_writer *tw, int64_t k, double H, const sample_values *sv,
                        int64_t *total_steps)
{
    equilibrator *e = s->eq;
    const int decided = equil_add(e, H, sv->phi, sv->P);
    if (!equil_tested_now(e)) return 0;
    shear_schedule *sc = &s->sched;
    const int64_t start = k + 1 - e->window;
    char why[1024];
    const int root = par_rank() == 0;
    if (!decided) {
        equil_summary(e, why, sizeof why);
        if (root)
            fprintf(stderr, "shearcell: run.equilibrate: test %d (window from strain %.4g to %.4g) not steady: %s; "
                            "next test at strain %.4g\n", e->n_tests, sample_strain_abs(sc, start),
                    sample_strain_abs(sc, k), why, sample_strain_abs(sc, equil_next_start(e) + e->window - 1));
        return 0;
    }
    equil_failures(e, why, sizeof why);
    equil_schedule(e, sc);
    *total_steps = (sc->n_samples - 1) * sc->steps_per_sample + 1;
    const double eq_strain = sample_strain_abs(sc, start);
    int rc = 0;
    if (root) {
        if (e->equilibrated)
            fprintf(stderr, "shearcell: run.equilibrate: steady after %.4g strain of pre-shear (test %d): measured "
                            "window from strain %.4g to %.4g; the run ends here\n", eq_strain, e->n_tests, eq_strain,
                    sample_strain_abs(sc, k));
        else
            fprintf(stderr, "shearcell: run.equilibrate: not steady after %.4g strain (cap run.pre_strain_max = %g): "
                            "%s; the window is flagged; raise the cap or start closer (system.start_from)\n",
                    eq_strain, s->cfg.pre_strain_max, why);
        const double t_sample = sc->dt * (double)sc->steps_per_sample;
        if (tw && timeseries_mark_window(tw, start, k + 1, t_sample * (double)start, t_sample * (double)k,
                                         e->equilibrated, eq_strain, e->n_tests, why))
            rc = EXIT_RUNTIME;
    }
    return par_agree_status(rc);
}

int run_shear(simulation *s, timeseries_writer *tw, const char *out_dir, snapshot_catalog *cat,
              run_stats *stats)
{
    long long nan_step, nan_gid;
    parse_nan_hook(&nan_step, &nan_gid);
    const shear_schedule *sc = &s->sched;
    const int64_t sps = sc->steps_per_sample;
    int64_t total_steps = (sc->n_samples - 1) * sps + 1; /* run.equilibrate: shortened at its decision */
    const int nb = s->sample.n_bins;
    const double strain_total = shear_abs_strain(sc, (double)(total_steps - 1) * sc->dt);
    /* run.equilibrate: compaction only during run.pre_strain, before any window may start */
    const int64_t n_compaction = s->eq ? s->eq->n_min_pre : sc->n_pre_samples;
    double *fabric = sc_malloc(3 * (size_t)nb * sizeof(double));
    sample_values sv = {.fabric_count = fabric, .fabric_fn = fabric + nb, .fabric_ft = fabric + 2 * nb};
    memset(&s->tm, 0, sizeof s->tm); /* time the shear loop only */
    memset(stats, 0, sizeof *stats);
    s->max_overlap_run = 0; /* the largest overlap of this run's shear steps */
    const double t0 = par_wtime();
    double last_progress = t0, last_checkpoint = t0;
    int rc = 0;
    const int64_t n_first = s->step; /* 0, or where a checkpoint stopped */
    diag_run *dg = diag_run_create(s, tw, out_dir); /* NULL: every diagnostic off */
    int64_t n;
    for (n = n_first; n < total_steps; n++) {
        const double t = (double)n * sc->dt;
        const int is_sample = n % sps == 0;
        step_controls ctl = {.gdot = shear_rate(sc, t), .walls_follow_pressure = 1,
                             .compaction = s->cfg.pre_shear_compaction && n / sps < n_compaction,
                             .friction = 1, .sample = is_sample};
        const double H = walls_height(&s->wl);
        if (n == nan_step)
            for (int i = 0; i < s->d.n_owned; i++)
                if (s->d.gid[i] == nan_gid) {
                    fprintf(stderr, "shearcell: test hook: x of disc %lld set to NaN before step %lld\n",
                            nan_gid, nan_step);
                    s->d.x[i] = NAN;
                }
        s->p_ext = run_p_ext(s, t);
        rc = sim_step(s, &ctl);
        if (rc) break;
        s->step = n + 1;
        if (s->cfg.scheme == SCHEME_LUBRICATION) {
            stats->lub_iterations += s->lub_last.iterations;
            if (s->lub_last.iterations > stats->lub_max_iterations) stats->lub_max_iterations = s->lub_last.iterations;
        }
        if (is_sample) {
            timers_start(&s->tm, TIMER_SAMPLE);
            par_sum_i64(s->sample.v, s->sample.n_values);
            sample_finish(&s->sample, s->length_x, &sv);
            timers_stop(&s->tm, TIMER_SAMPLE);
            if (dg && (rc = diag_run_sample(dg, s, tw, n, &sv, ctl.gdot))) break;
            if (tw) {
                timers_start(&s->tm, TIMER_OUTPUT);
                timeseries_row row = {
                    .time = t, .gamma = shear_strain(sc, t), .gdot = ctl.gdot,
                    .strain_abs = shear_abs_strain(sc, t),
                    .measuring = n / sps >= sc->n_pre_samples,
                    .sigma_xx = sv.sxx, .sigma_xy = sv.sxy, .sigma_yx = sv.syx, .sigma_yy = sv.syy, .P = sv.P,
                    .phi = sv.phi, .Z = sv.Z, .Z_s = sv.Z_s, .n_bulk = sv.n_bulk, .H = H,
                    .wall_bot_fx = s->wall_force[0], .wall_bot_fy = s->wall_force[1],
                    .wall_top_fx = s->wall_force[2], .wall_top_fy = s->wall_force[3],
                    .fabric_count = sv.fabric_count, .fabric_fn = sv.fabric_fn, .fabric_ft = sv.fabric_ft,
                };
                if (timeseries_append(tw, &row)) rc = EXIT_RUNTIME;
                timers_stop(&s->tm, TIMER_OUTPUT);
            }
            rc = par_agree_status(rc); /* an output failure on rank 0 stops everyone */
            if (!rc && s->eq) rc = equil_sample(s, tw, n / sps, H, &sv, &total_steps);
            const int n_snap = stats->n_snapshots;
            if (!rc) rc = sample_boundary_output(s, tw, out_dir, n, cat, stats, &last_checkpoint);
            if (dg && stats->n_snapshots != n_snap && (!rc || rc == EXIT_CHECKPOINTED)) {
                int drc = diag_run_snapshot(dg, s, cat->index[cat->n - 1]);
                if (drc) rc = drc;
            }
            if (rc) break;
        }
        if (par_rank() == 0 && s->cfg.progress_seconds > 0 && (n & 63) == 0) {
            double now = par_wtime();
            if (now - last_progress >= s->cfg.progress_seconds) {
                double done = shear_abs_strain(sc, t), frac = done / (strain_total > 0 ? strain_total : 1);
                double rate = (double)(n - n_first) / (now - t0);
                char eta[32], equil[160] = "";
                timers_format_hms(rate > 0 ? (double)(total_steps - n) / rate : -1.0, eta, sizeof eta);
                if (s->eq) equil_progress(s->eq, sc, equil, sizeof equil);
                fprintf(stderr, "shearcell: strain %.3f/%.3f%s (%4.1f%%)  %.3g steps/s  %.3g particle-steps/s  ETA %s  H %.3f%s%s\n",
                        done, strain_total, s->eq && !s->eq->decided ? " at most" : "", 100 * frac, rate,
                        rate * (double)s->cfg.n_discs, eta, H, diag_run_progress(dg), equil);
                last_progress = now;
            }
        }
    }
    if (!rc && n == total_steps) rc = write_checkpoint(s, tw, out_dir, sc->n_samples, cat, stats);
    if (dg) {
        int drc = diag_run_finish(dg, s);
        if (!rc) rc = drc;
    }
    const double seconds = par_wtime() - t0;
    free(fabric);
    if (rc == EXIT_NUMERICAL) run_fault_dump(s, out_dir, (long long)n, 1);
    stats->loop_seconds = seconds;
    stats->steps = (long long)(n - n_first);
    stats->particle_steps_per_second = seconds > 0 ? (double)s->cfg.n_discs * (double)(n - n_first) / seconds : 0;
    return rc;
}
