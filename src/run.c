/* run.c: the shear loop: imposed flow, samples on schedule, progress line. */
#include "run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "parallel.h"

static void format_hms(double seconds, char *out, size_t n)
{
    if (seconds < 0 || seconds > 1e8) seconds = 0;
    long s = (long)(seconds + 0.5);
    snprintf(out, n, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
}

int run_shear(simulation *s, timeseries_writer *tw, const char *out_dir, run_stats *stats)
{
    const shear_schedule *sc = &s->sched;
    const int64_t sps = sc->steps_per_sample;
    const int64_t total_steps = (sc->n_samples - 1) * sps + 1;
    const int nb = s->sample.n_bins;
    const double strain_total = shear_abs_strain(sc, (double)(total_steps - 1) * sc->dt);
    double *fabric = sc_malloc(3 * (size_t)nb * sizeof(double));
    sample_values sv = {.fabric_count = fabric, .fabric_fn = fabric + nb, .fabric_ft = fabric + 2 * nb};
    memset(&s->tm, 0, sizeof s->tm); /* time the shear loop only */
    const double t0 = par_wtime();
    double last_progress = t0;
    int rc = 0;
    int64_t n;
    for (n = 0; n < total_steps; n++) {
        const double t = (double)n * sc->dt;
        const int is_sample = n % sps == 0;
        step_controls ctl = {.gdot = shear_rate(sc, t), .walls_follow_pressure = 1,
                             .compaction = 0, .friction = 1, .sample = is_sample};
        const double H = walls_height(&s->wl);
        rc = sim_step(s, &ctl);
        if (rc) break;
        s->step = n + 1;
        if (is_sample) {
            timers_start(&s->tm, TIMER_SAMPLE);
            par_sum_i64(s->sample.v, s->sample.n_values);
            sample_finish(&s->sample, s->length_x, &sv);
            timers_stop(&s->tm, TIMER_SAMPLE);
            if (tw) {
                timers_start(&s->tm, TIMER_OUTPUT);
                timeseries_row row = {
                    .time = t, .gamma = shear_strain(sc, t), .gdot = ctl.gdot,
                    .strain_abs = shear_abs_strain(sc, t),
                    .measuring = n / sps >= sc->n_pre_samples,
                    .sxx = sv.sxx, .sxy = sv.sxy, .syx = sv.syx, .syy = sv.syy, .P = sv.P,
                    .phi = sv.phi, .Z = sv.Z, .Z_s = sv.Z_s, .n_bulk = sv.n_bulk, .H = H,
                    .wall = {s->wall_force[0], s->wall_force[1], s->wall_force[2], s->wall_force[3]},
                    .fabric_count = sv.fabric_count, .fabric_fn = sv.fabric_fn, .fabric_ft = sv.fabric_ft,
                };
                if (timeseries_append(tw, &row)) rc = EXIT_RUNTIME;
                timers_stop(&s->tm, TIMER_OUTPUT);
            }
            par_bcast_int(&rc); /* an output failure on rank 0 stops everyone */
            if (rc) break;
        }
        if (par_rank() == 0 && s->cfg.progress_seconds > 0 && (n & 63) == 0) {
            double now = par_wtime();
            if (now - last_progress >= s->cfg.progress_seconds) {
                double done = shear_abs_strain(sc, t), frac = done / (strain_total > 0 ? strain_total : 1);
                double rate = (double)n / (now - t0);
                char eta[32];
                format_hms((double)(total_steps - n) / (rate > 0 ? rate : 1), eta, sizeof eta);
                fprintf(stderr, "shearcell: strain %.3f/%.3f (%4.1f%%)  %.3g steps/s  %.3g particle-steps/s  ETA %s  H %.3f\n",
                        done, strain_total, 100 * frac, rate, rate * (double)s->cfg.n_discs, eta, H);
                last_progress = now;
            }
        }
    }
    const double seconds = par_wtime() - t0;
    free(fabric);
    if (rc == EXIT_NUMERICAL) {
        char path[1200];
        snprintf(path, sizeof path, "%s/fault-dump.rank%d.txt", out_dir, par_rank());
        sim_dump(s, path);
        if (par_rank() == 0)
            fprintf(stderr, "shearcell: run stopped at step %lld, time %.6g, absolute strain %.6g: %s; "
                            "disc dumps in %s/fault-dump.rank*.txt\n",
                    (long long)n, (double)n * sc->dt, shear_abs_strain(sc, (double)n * sc->dt),
                    s->fault_text, out_dir);
    }
    stats->loop_seconds = seconds;
    stats->steps = (long long)n;
    stats->particle_steps_per_second = seconds > 0 ? (double)s->cfg.n_discs * (double)n / seconds : 0;
    return rc;
}
