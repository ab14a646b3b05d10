/* equilibrate.c: run.equilibrate, the steady-state test of the trailing
 * window and the decision when to measure (docs/model.md "Automatic
 * equilibration").  The statistics mirror post/shearcell_post/steady.py. */
#include "equilibrate.h"

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

#define ROUNDING_FLOOR 1e-10 /* a drift below this fraction of the mean is rounding */

static const char *const Q_NAME[EQUIL_N_Q] = {"H", "phi", "P"};
static const double DRIFT_TOL[EQUIL_N_Q] = {EQUIL_DRIFT_TOL_H, EQUIL_DRIFT_TOL_PHI, EQUIL_DRIFT_TOL_P};

void equil_drift_test(const double *values, const double *times, int64_t n, const int64_t *edges, int nb,
                      double alpha, double rel_tol, equil_drift *out)
{
    double *m = sc_malloc(2 * (size_t)nb * sizeof *m), *t = m + nb;
    double sum = 0, m_mean = 0, t_mean = 0;
    for (int64_t i = 0; i < n; i++) sum += values[i];
    for (int b = 0; b < nb; b++) {
        double sv = 0, st = 0;
        for (int64_t i = edges[b]; i < edges[b + 1]; i++) {
            sv += values[i];
            st += times[i];
        }
        const double cnt = (double)(edges[b + 1] - edges[b]);
        m[b] = sv / cnt;
        t[b] = st / cnt;
        m_mean += m[b];
        t_mean += t[b];
    }
    m_mean /= nb;
    t_mean /= nb;
    *out = (equil_drift){.mean = sum / (double)n, .n_blocks = nb, .block_err = NAN, .drift = NAN,
                         .drift_err = NAN, .t_ratio = NAN, .t_crit = NAN};
    out->tol = rel_tol * fabs(out->mean);
    if (nb > 1) {
        double ss = 0;
        for (int b = 0; b < nb; b++) ss += (m[b] - m_mean) * (m[b] - m_mean);
        out->block_err = sqrt(ss / (nb - 1)) / sqrt((double)nb);
    }
    if (nb >= EQUIL_MIN_BLOCKS) {
        /* the window's length: first to last sample plus one spacing */
        const double span = times[n - 1] - times[0] + (n > 1 ? times[1] - times[0] : 0.0);
        double sxx = 0, sxy = 0, rss = 0;
        for (int b = 0; b < nb; b++) {
            sxx += (t[b] - t_mean) * (t[b] - t_mean);
            sxy += (t[b] - t_mean) * (m[b] - m_mean);
        }
        const double slope = sxy / sxx;
        for (int b = 0; b < nb; b++) {
            const double r = m[b] - m_mean - slope * (t[b] - t_mean);
            rss += r * r;
        }
        const int dof = nb - 2;
        out->drift = slope * span;
        out->drift_err = sqrt(rss / dof / sxx) * span;
        out->t_crit = gsl_cdf_tdist_Pinv(1.0 - alpha / 2.0, dof);
        if (fabs(out->drift) <= ROUNDING_FLOOR * fmax(fabs(out->mean), 1e-300)) out->t_ratio = 0;
        else if (out->drift_err == 0) out->t_ratio = INFINITY;
        else out->t_ratio = fabs(out->drift) / out->drift_err;
        out->ok = out->t_ratio <= out->t_crit || fabs(out->drift) <= out->tol;
    }
    free(m);
}

int equil_pressure_ok(double mean, double err, double p_ext, double *limit)
{
    if (!isfinite(err)) {
        *limit = NAN;
        return 0;
    }
    *limit = fmax(EQUIL_P_Z * err, EQUIL_P_TOL * p_ext);
    return fabs(mean - p_ext) <= *limit;
}

/* Edges of nb blocks over n units, numpy.linspace(0, n, nb + 1).round()
 * (half to even, as rint; the last edge exactly n), times `unit` samples. */
static void linspace_edges(int64_t n, int nb, int64_t unit, int64_t *edges)
{
    const double step = (double)n / nb;
    for (int b = 0; b <= nb; b++) edges[b] = (b == nb ? n : (int64_t)rint(b * step)) * unit;
}

/* The drift blocks of a window of W samples, as shearcell-post forms them
 * (averages.py select_window, block_strain 1): oscillatory, error blocks of
 * whole periods, as many as cover 1 absolute strain (one period for
 * gamma0 >= 0.25), drift blocks the half periods when that is one period
 * and samples_per_period is even, else the error blocks; steady, error
 * blocks of about 1 strain.  Returns nb and, when edges is not NULL, the
 * nb + 1 edges (malloc'd); *unit gets the samples of one period
 * (oscillatory) or one error block (steady). */
static int window_blocks(const sc_config *c, int64_t W, int64_t **edges, int64_t *unit)
{
    int nb;
    int64_t n, per; /* n units of `per` samples ... */
    if (c->mode == SHEAR_OSCILLATORY) {
        const int64_t spp = c->samples_per_period, k = W / spp;
        int64_t periods = (int64_t)ceil(1.0 / (4.0 * c->gamma0) - 1e-9);
        if (periods < 1) periods = 1;
        if (unit) *unit = spp;
        if (periods == 1 && spp % 2 == 0) { /* half periods */
            nb = (int)(2 * k);
            if (edges) {
                *edges = sc_malloc(((size_t)nb + 1) * sizeof **edges);
                for (int b = 0; b <= nb; b++) (*edges)[b] = b * (spp / 2);
            }
            return nb;
        }
        n = k;
        per = spp;
        nb = (int)(k / periods);
    } else {
        int64_t width = (int64_t)rint(1.0 / c->sample_strain);
        if (width < 1) width = 1;
        if (unit) *unit = width;
        n = W;
        per = 1;
        nb = (int)(W / width);
    }
    if (nb < 1) nb = 1;
    if (edges) {
        *edges = sc_malloc(((size_t)nb + 1) * sizeof **edges);
        linspace_edges(n, nb, per, *edges);
    }
    return nb;
}

/* The shortest run.strain whose window has EQUIL_MIN_BLOCKS drift blocks. */
static double min_window_strain(const sc_config *c)
{
    if (c->mode != SHEAR_OSCILLATORY) {
        int64_t width = (int64_t)rint(1.0 / c->sample_strain);
        return EQUIL_MIN_BLOCKS * (double)(width < 1 ? 1 : width) * c->sample_strain;
    }
    int64_t periods = (int64_t)ceil(1.0 / (4.0 * c->gamma0) - 1e-9);
    if (periods < 1) periods = 1;
    const int64_t need = periods == 1 && c->samples_per_period % 2 == 0 ? EQUIL_MIN_BLOCKS / 2
                                                                          : EQUIL_MIN_BLOCKS * periods;
    return (double)need * 4.0 * c->gamma0;
}

void equil_validate(const sc_config *c, config_errors *errs)
{
    if (!c->equilibrate) return;
    if (c->pre_strain_max < c->pre_strain)
        config_errors_add(errs, "run.pre_strain_max = %g is below run.pre_strain = %g (allowed: >= run.pre_strain: "
                                "the cap of the pre-shear that run.pre_strain starts)", c->pre_strain_max,
                          c->pre_strain);
    if (c->pressure_step_strain > 0)
        config_errors_add(errs, "run.equilibrate = true with a pressure step (pressure.step_strain = %g) is not "
                                "allowed: the steady-state test compares the bulk P with the initial P_ext "
                                "(allowed: pressure.step_strain = 0)", c->pressure_step_strain);
    shear_schedule sc;
    shear_schedule_init(&sc, c);
    int nb = window_blocks(c, sc.n_samples - sc.n_pre_samples, NULL, NULL);
    if (nb < EQUIL_MIN_BLOCKS)
        config_errors_add(errs, "run.equilibrate = true: run.strain = %g gives a window of %d drift block(s); the "
                                "steady-state test needs %d (allowed: run.strain >= %.6g here: blocks of whole "
                                "periods covering 1 strain, half periods when one period does and "
                                "samples_per_period is even; steady, blocks of 1 strain)", c->strain, nb,
                          EQUIL_MIN_BLOCKS, min_window_strain(c));
}

equilibrator *equil_create(const sc_config *c, const shear_schedule *sc)
{
    equilibrator *e = sc_calloc(1, sizeof *e);
    e->oscillatory = c->mode == SHEAR_OSCILLATORY;
    e->window = sc->n_samples - sc->n_pre_samples;
    e->n_min_pre = sc->n_pre_samples;
    e->steps_per_sample = sc->steps_per_sample;
    e->dt = sc->dt;
    int64_t unit;
    e->nb = window_blocks(c, e->window, &e->edges, &unit);
    /* tests at whole periods (oscillatory) or error blocks (steady), and at
     * least a quarter window apart: few looks, so the first pass is not
     * mostly a chance pass of a drifting window (docs/model.md) */
    int64_t units = e->window / unit;
    e->every = unit * ((units + 3) / 4 > 1 ? (units + 3) / 4 : 1);
    e->first_start = e->oscillatory ? (e->n_min_pre + unit - 1) / unit * unit : e->n_min_pre;
    int64_t k_cap = shear_samples_to(sc, c, c->pre_strain_max);
    if (k_cap < e->first_start) k_cap = e->first_start;
    e->last_start = e->first_start + (k_cap - e->first_start + e->every - 1) / e->every * e->every;
    e->ring = sc_calloc((size_t)(EQUIL_N_Q * e->window), sizeof *e->ring);
    e->scratch = sc_malloc((size_t)((EQUIL_N_Q + 1) * e->window) * sizeof *e->scratch);
    return e;
}

void equil_free(equilibrator *e)
{
    if (!e) return;
    free(e->edges);
    free(e->ring);
    free(e->scratch);
    free(e);
}

void equil_schedule(const equilibrator *e, shear_schedule *sc)
{
    sc->n_pre_samples = e->decided ? e->window_start : e->last_start;
    sc->n_samples = sc->n_pre_samples + e->window;
}

/* The test of the window of samples [start, start + window). */
static void test_window(equilibrator *e, int64_t start)
{
    const int64_t W = e->window;
    double *times = e->scratch + EQUIL_N_Q * W;
    for (int64_t i = 0; i < W; i++) times[i] = (double)((start + i) * e->steps_per_sample) * e->dt;
    equil_test *t = &e->last;
    for (int q = 0; q < EQUIL_N_Q; q++) {
        double *v = e->scratch + q * W;
        for (int64_t i = 0; i < W; i++) v[i] = e->ring[q * W + (start + i) % W];
        equil_drift_test(v, times, W, e->edges, e->nb, EQUIL_ALPHA, DRIFT_TOL[q], &t->q[q]);
    }
    t->p_ok = equil_pressure_ok(t->q[2].mean, t->q[2].block_err, 1.0, &t->p_limit);
    t->ok = t->p_ok;
    for (int q = 0; q < EQUIL_N_Q; q++) t->ok = t->ok && t->q[q].ok;
    e->have_last = 1;
}

int equil_add(equilibrator *e, double H, double phi, double P)
{
    const int64_t W = e->window, k = e->n_seen++;
    const double v[EQUIL_N_Q] = {H, phi, P};
    for (int q = 0; q < EQUIL_N_Q; q++) e->ring[q * W + k % W] = v[q];
    e->tested_now = 0;
    const int64_t start = k + 1 - W;
    if (e->decided || start < e->first_start || start > e->last_start || (start - e->first_start) % e->every)
        return 0;
    test_window(e, start);
    e->tested_now = 1;
    e->n_tests++;
    if (!e->last.ok && start < e->last_start) return 0;
    e->decided = 1;
    e->equilibrated = e->last.ok;
    e->window_start = start;
    return 1;
}

int equil_tested_now(const equilibrator *e) { return e->tested_now; }

int64_t equil_next_start(const equilibrator *e)
{
    if (e->decided) return -1;
    int64_t start = e->n_seen + 1 - e->window; /* the window the next sample completes */
    if (start <= e->first_start) return e->first_start;
    return e->first_start + (start - e->first_start + e->every - 1) / e->every * e->every;
}

static size_t append(char *out, size_t n, size_t at, const char *text)
{
    if (at < n) snprintf(out + at, n - at, "%s%s", at ? "; " : "", text);
    return at + strlen(text) + (at ? 2 : 0);
}

void equil_failures(const equilibrator *e, char *out, size_t n)
{
    const equil_test *t = &e->last;
    size_t at = 0;
    char one[160];
    out[0] = 0;
    for (int q = 0; q < EQUIL_N_Q; q++)
        if (!t->q[q].ok) {
            snprintf(one, sizeof one, "%s drifts by %+.3g over the window (t = %.3g, limit %.3g; tolerance %.2g)",
                     Q_NAME[q], t->q[q].drift, t->q[q].t_ratio, t->q[q].t_crit, t->q[q].tol);
            at = append(out, n, at, one);
        }
    if (!t->p_ok) {
        snprintf(one, sizeof one, "bulk P = %.4g +- %.2g differs from P_ext = 1 by more than %.2g", t->q[2].mean,
                 t->q[2].block_err, t->p_limit);
        at = append(out, n, at, one);
    }
}

void equil_summary(const equilibrator *e, char *out, size_t n)
{
    const equil_test *t = &e->last;
    snprintf(out, n, "passed");
    for (int q = EQUIL_N_Q - 1; q >= 0; q--) /* the first failure named: H, then phi, then P */
        if (!t->q[q].ok) snprintf(out, n, "%s drift t=%.3g (limit %.3g)", Q_NAME[q], t->q[q].t_ratio, t->q[q].t_crit);
    if (t->q[0].ok && t->q[1].ok && t->q[2].ok && !t->p_ok)
        snprintf(out, n, "P %.4g (P_ext 1 +- %.2g)", t->q[2].mean, t->p_limit);
}

void equil_progress(const equilibrator *e, const shear_schedule *sc, char *out, size_t n)
{
    out[0] = 0;
    if (e->decided) return;
    const int64_t next = equil_next_start(e) + e->window - 1; /* the sample that completes it */
    const double strain = shear_abs_strain(sc, (double)(next * e->steps_per_sample) * e->dt);
    if (!e->have_last) {
        snprintf(out, n, "  equil: %s test at strain %.4g", e->n_tests ? "next" : "first", strain);
        return;
    }
    char what[96];
    equil_summary(e, what, sizeof what);
    snprintf(out, n, "  equil[%d]: %s, next test at strain %.4g", e->n_tests, what, strain);
}

int64_t equil_saved_rows(const equilibrator *e) { return e->n_seen < e->window ? e->n_seen : e->window; }

void equil_copy_rows(const equilibrator *e, int q, double *out)
{
    const int64_t m = equil_saved_rows(e), W = e->window;
    for (int64_t i = 0; i < m; i++) out[i] = e->ring[q * W + (e->n_seen - m + i) % W];
}

int equil_restore(equilibrator *e, int64_t window, int64_t n_seen, int decided, int equilibrated, int n_tests,
                  int64_t window_start, double *const rows[EQUIL_N_Q], int64_t n_rows, char *msg, size_t msg_len)
{
    if (!decided && window != e->window) {
        snprintf(msg, msg_len, "run.strain cannot change on --restart while run.equilibrate is still looking for "
                               "its window (the checkpoint's window is %lld samples, this configuration's %lld): "
                               "restart with the run's own run.strain", (long long)window, (long long)e->window);
        return 1;
    }
    const int64_t m = n_seen < window ? n_seen : window;
    /* After the decision the window may have grown (--restart --set run.strain) and a
     * checkpoint taken part-way through that extension holds fewer than
     * window_start + window samples: only a start beyond the samples seen is impossible. */
    if (n_rows != m || window_start < 0 || (decided && window_start > n_seen)) {
        snprintf(msg, msg_len, "the checkpoint's run.equilibrate state is inconsistent (%lld rows for %lld samples, "
                               "window %lld from sample %lld)", (long long)n_rows, (long long)n_seen,
                 (long long)window, (long long)window_start);
        return 1;
    }
    e->n_seen = n_seen;
    e->decided = decided;
    e->equilibrated = equilibrated;
    e->n_tests = n_tests;
    e->window_start = window_start;
    if (!decided) /* after the decision the values are not needed (and the window may have grown) */
        for (int q = 0; q < EQUIL_N_Q; q++)
            for (int64_t i = 0; i < m; i++) e->ring[q * e->window + (n_seen - m + i) % e->window] = rows[q][i];
    return 0;
}
