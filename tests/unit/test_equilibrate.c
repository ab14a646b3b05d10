/* test_equilibrate.c: run.equilibrate's statistics (steady.py's drift and
 * pressure tests, hand-computed series) and its decision (which window,
 * the cap, the state a checkpoint carries).  tests/mpi/test_equilibrate_stats.sh
 * compares the same functions with shearcell-post's steady.py on many series. */
#include "test_support.h"

#include "equilibrate.h"

/* 6 blocks of 2 samples at t = 0..11 with block means 1, 2, 3, 4, 5, 7: by
 * hand, block centres 0.5 + 2b (centred -5, -3, -1, 1, 3, 5; Sxx = 70),
 * slope 40/70 = 4/7, residual sum of squares 10/21, window 12, so drift
 * 48/7, its error sqrt(10/21/4/70) * 12, t = 8 sqrt(3) = 13.86 > t(0.995, 4) = 4.604. */
static void test_linear_drift_detected(void **state)
{
    (void)state;
    const double m[6] = {1, 2, 3, 4, 5, 7};
    double v[12], t[12];
    int64_t edges[7];
    for (int b = 0; b < 6; b++) {
        v[2 * b] = m[b] - 0.5;
        v[2 * b + 1] = m[b] + 0.5;
        edges[b] = 2 * b;
    }
    edges[6] = 12;
    for (int k = 0; k < 12; k++) t[k] = k;
    equil_drift d;
    equil_drift_test(v, t, 12, edges, 6, EQUIL_ALPHA, 0.0, &d);
    TS_ASSERT_CLOSE(d.mean, 22.0 / 6, 1e-15);
    TS_ASSERT_CLOSE(d.drift, 48.0 / 7, 1e-13);
    TS_ASSERT_CLOSE(d.drift_err, sqrt(10.0 / 21 / 4 / 70) * 12, 1e-13);
    TS_ASSERT_CLOSE(d.t_ratio, 8 * sqrt(3.0), 1e-12);
    TS_ASSERT_CLOSE(d.t_crit, 4.604094871349992, 1e-9); /* scipy.stats.t.ppf(0.995, 4) */
    /* std(means, ddof 1)/sqrt(6): squares about 11/3 sum to 70/3, so sqrt(70/3/5/6) = sqrt(7)/3 */
    TS_ASSERT_CLOSE(d.block_err, sqrt(7.0) / 3, 1e-14);
    assert_int_equal(d.n_blocks, 6);
    assert_false(d.ok);
}

/* 8 blocks alternating 1.1, 0.9 (no trend, pure noise): t = 0.548 < 3.707 passes. */
static void test_noise_passes(void **state)
{
    (void)state;
    double v[16], t[16];
    int64_t edges[9];
    for (int k = 0; k < 16; k++) {
        v[k] = (k / 2) % 2 ? 0.9 : 1.1;
        t[k] = k;
    }
    for (int b = 0; b <= 8; b++) edges[b] = 2 * b;
    equil_drift d;
    equil_drift_test(v, t, 16, edges, 8, EQUIL_ALPHA, 0.0, &d);
    TS_ASSERT_CLOSE(d.mean, 1.0, 1e-15);
    TS_ASSERT_CLOSE(d.t_ratio, 0.5477225575051661, 1e-12);
    TS_ASSERT_CLOSE(d.t_crit, 3.7074280213248065, 1e-9);
    TS_ASSERT_CLOSE(d.drift, -0.07619047619047621, 1e-13);
    assert_true(d.ok);
    /* a constant: no drift at all (rounding floor), block error 0 */
    for (int k = 0; k < 16; k++) v[k] = 0.75;
    equil_drift_test(v, t, 16, edges, 8, EQUIL_ALPHA, 0.0, &d);
    assert_true(d.t_ratio == 0 && d.ok && d.block_err == 0);
    /* fewer than EQUIL_MIN_BLOCKS blocks: never steady */
    int64_t three[4] = {0, 5, 10, 16};
    equil_drift_test(v, t, 16, three, 3, EQUIL_ALPHA, 0.0, &d);
    assert_false(d.ok);
    assert_true(isnan(d.drift) && isnan(d.t_ratio));
}

/* A drift of 1e-6 of the mean over a window whose blocks scatter by 1e-9 (a packing
 * that retraces itself each period): t ~ 1e3 fails the t-test, but under the
 * tolerance of 1e-4 of the mean it counts as none; 10 times the tolerance fails. */
static void test_drift_below_tolerance_passes(void **state)
{
    (void)state;
    double v[16], t[16];
    int64_t edges[9];
    for (int b = 0; b <= 8; b++) edges[b] = 2 * b;
    for (int k = 0; k < 16; k++) {
        t[k] = k;
        v[k] = 30.0 * (1 - 1e-6 * k / 16.0) + ((k / 2) % 2 ? 1e-9 : -1e-9);
    }
    equil_drift d;
    equil_drift_test(v, t, 16, edges, 8, EQUIL_ALPHA, 0.0, &d);
    assert_true(d.t_ratio > 100 && !d.ok);
    equil_drift_test(v, t, 16, edges, 8, EQUIL_ALPHA, EQUIL_DRIFT_TOL_H, &d);
    TS_ASSERT_CLOSE(d.tol, EQUIL_DRIFT_TOL_H * d.mean, 1e-15);
    assert_true(d.t_ratio > 100 && d.ok);
    for (int k = 0; k < 16; k++) v[k] = 30.0 * (1 - 1e-3 * k / 16.0) + ((k / 2) % 2 ? 1e-9 : -1e-9);
    equil_drift_test(v, t, 16, edges, 8, EQUIL_ALPHA, EQUIL_DRIFT_TOL_H, &d);
    assert_false(d.ok);
}

/* |<P> - 1| <= max(3 err, 0.01) */
static void test_pressure_offset(void **state)
{
    (void)state;
    double limit;
    assert_false(equil_pressure_ok(0.95, 0.005, 1.0, &limit)); /* offset 0.05 > 0.015 */
    TS_ASSERT_CLOSE(limit, 0.015, 1e-15);
    assert_true(equil_pressure_ok(0.995, 0.001, 1.0, &limit)); /* within the 0.01 floor */
    TS_ASSERT_CLOSE(limit, 0.01, 1e-15);
    assert_true(equil_pressure_ok(1.04, 0.02, 1.0, &limit)); /* within 3 err = 0.06 */
    assert_false(equil_pressure_ok(1.0, NAN, 1.0, &limit));  /* no error bar: not shown */
}

/* The default oscillatory scene's plan: 60 samples per period, 2 measured
 * periods (W = 120, 4 half-period blocks), run.pre_strain = 1 is half a
 * period, so the first window starts at the next period (sample 60), tests
 * every period (a quarter window is less), the cap at 10 strain = 5 periods. */
static equilibrator *default_plan(double cap, shear_schedule *sc)
{
    sc_config c = ts_default_config();
    c.equilibrate = 1;
    c.pre_strain_max = cap;
    shear_schedule_init(sc, &c);
    sc->steps_per_sample = 1; /* times = sample numbers (the tests are scale-free) */
    sc->dt = 1.0;
    equilibrator *e = equil_create(&c, sc);
    assert_int_equal(e->window, 120);
    assert_int_equal(e->nb, 4);
    assert_int_equal(e->edges[1], 30);
    assert_int_equal(e->n_min_pre, 30);
    assert_int_equal(e->first_start, 60);
    assert_int_equal(e->every, 60);
    return e;
}

/* H relaxes linearly by `slope` per sample until sample K, then stays;
 * phi and P carry small noise (the same numbers as tests/mpi's python). */
static void feed(equilibrator *e, int64_t from, int64_t to, int64_t K, double slope, ts_rng *r, int *decided_at)
{
    for (int64_t k = from; k < to && *decided_at < 0; k++) {
        double H = 10 + slope * (double)(K > k ? K - k : 0) + 1e-4 * (ts_uniform(r) - 0.5);
        double phi = 0.8 + 1e-4 * (ts_uniform(r) - 0.5);
        double P = 1 + 0.01 * (ts_uniform(r) - 0.5);
        if (equil_add(e, H, phi, P)) *decided_at = (int)k;
    }
}

/* The drift stops at sample 600: the tests of windows from 60, 120, ...
 * fail on H until the window from 540 (its first half period still
 * drifting, but with 4 blocks t(0.995, 2) = 9.92 is lenient: steady.py on
 * these numbers decides the same). */
static void test_decides_first_steady_window(void **state)
{
    (void)state;
    shear_schedule sc;
    equilibrator *e = default_plan(150, &sc);
    assert_int_equal(e->last_start, 4500);
    ts_rng r = {7};
    int at = -1;
    feed(e, 0, 100000, 600, 0.01, &r, &at);
    assert_int_equal(at, 540 + 120 - 1);
    assert_true(e->decided && e->equilibrated);
    assert_int_equal(e->window_start, 540);
    assert_int_equal(e->n_tests, 9);
    equil_schedule(e, &sc);
    assert_int_equal(sc.n_pre_samples, 540);
    assert_int_equal(sc.n_samples, 660);
    char text[512];
    equil_failures(e, text, sizeof text);
    assert_string_equal(text, "");
    equil_free(e);
}

/* A window that never settles: the test at the cap (window from sample 300,
 * 10 strain) decides, not steady, and names H. */
static void test_cap(void **state)
{
    (void)state;
    shear_schedule sc;
    equilibrator *e = default_plan(10, &sc);
    assert_int_equal(e->last_start, 300);
    equil_schedule(e, &sc); /* undecided: the cap's schedule */
    assert_int_equal(sc.n_pre_samples, 300);
    assert_int_equal(sc.n_samples, 420);
    ts_rng r = {7};
    int at = -1;
    feed(e, 0, 100000, 100000, 0.001, &r, &at);
    assert_int_equal(at, 419);
    assert_true(e->decided && !e->equilibrated);
    assert_int_equal(e->window_start, 300);
    assert_int_equal(e->n_tests, 5);
    char text[512];
    equil_failures(e, text, sizeof text);
    assert_non_null(strstr(text, "H drifts by -"));
    assert_null(strstr(text, "phi"));
    equil_free(e);
}

/* The checkpoint's state (the last W samples and the counters) restored
 * into a new equilibrator continues to the same decision, bit for bit. */
static void test_restore_continues(void **state)
{
    (void)state;
    shear_schedule sc;
    equilibrator *a = default_plan(150, &sc), *b = default_plan(150, &sc);
    ts_rng ra = {7}, rb = {7};
    int at_a = -1, at_b = -1;
    feed(a, 0, 100000, 600, 0.01, &ra, &at_a);
    feed(b, 0, 250, 600, 0.01, &rb, &at_b); /* 2 tests done (windows from 60, 120), mid-window */
    assert_int_equal(b->n_tests, 2);
    const int64_t m = equil_saved_rows(b);
    assert_int_equal(m, 120);
    double *rows[EQUIL_N_Q];
    for (int q = 0; q < EQUIL_N_Q; q++) {
        rows[q] = malloc((size_t)m * sizeof(double));
        equil_copy_rows(b, q, rows[q]);
    }
    equilibrator *c = default_plan(150, &sc);
    char msg[512];
    assert_int_equal(equil_restore(c, 120, b->n_seen, b->decided, b->equilibrated, b->n_tests, b->window_start, rows,
                                   m, msg, sizeof msg), 0);
    feed(c, 250, 100000, 600, 0.01, &rb, &at_b);
    assert_int_equal(at_b, at_a);
    assert_int_equal(c->window_start, a->window_start);
    assert_int_equal(c->n_tests, a->n_tests);
    assert_memory_equal(&c->last.q, &a->last.q, sizeof a->last.q);
    /* another window length before the decision is refused */
    assert_int_equal(equil_restore(c, 180, b->n_seen, 0, 0, 3, 0, rows, m, msg, sizeof msg), 1);
    assert_non_null(strstr(msg, "run.strain cannot change"));
    for (int q = 0; q < EQUIL_N_Q; q++) free(rows[q]);
    equil_free(a);
    equil_free(b);
    equil_free(c);
}

/* A decided run extended with --restart --set run.strain (the window grows
 * from 120 to 240 samples) and stopped again half-way: its checkpoint holds
 * fewer samples than window_start + window, and restoring it continues the
 * extension to the end of the grown window. A window start beyond the
 * samples seen is still refused. */
static void test_restore_mid_extension(void **state)
{
    (void)state;
    shear_schedule sc;
    equilibrator *a = default_plan(150, &sc);
    ts_rng r = {7};
    int at = -1;
    feed(a, 0, 100000, 600, 0.01, &r, &at);
    assert_true(a->decided && a->equilibrated);
    sc_config c = ts_default_config();
    c.equilibrate = 1;
    c.pre_strain_max = 150;
    c.strain *= 2;
    shear_schedule_init(&sc, &c);
    sc.steps_per_sample = 1;
    sc.dt = 1.0;
    equilibrator *ext = equil_create(&c, &sc);
    assert_int_equal(ext->window, 240);
    const int64_t n_seen = a->window_start + 180, m = 240; /* 60 samples short of the grown window's end */
    double *rows[EQUIL_N_Q];
    for (int q = 0; q < EQUIL_N_Q; q++) rows[q] = calloc((size_t)m, sizeof(double));
    char msg[512];
    assert_int_equal(equil_restore(ext, 240, n_seen, 1, 1, a->n_tests, a->window_start, rows, m, msg, sizeof msg), 0);
    equil_schedule(ext, &sc);
    assert_int_equal(sc.n_pre_samples, a->window_start);
    assert_int_equal(sc.n_samples, a->window_start + 240);
    assert_int_equal(equil_restore(ext, 240, n_seen, 1, 1, a->n_tests, n_seen + 1, rows, m, msg, sizeof msg), 1);
    assert_non_null(strstr(msg, "inconsistent"));
    for (int q = 0; q < EQUIL_N_Q; q++) free(rows[q]);
    equil_free(a);
    equil_free(ext);
}

/* Steady shear: error blocks of ~1 strain as numpy.linspace(0, W, nb+1).round()
 * (half to even): W = 450 samples of 0.01 gives 4 blocks at 0, 112, 225, 338, 450. */
static void test_steady_blocks(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.mode = SHEAR_STEADY;
    c.equilibrate = 1;
    c.strain = 4.5;
    c.pre_strain = 2;
    c.pre_strain_max = 20;
    shear_schedule sc;
    shear_schedule_init(&sc, &c);
    equilibrator *e = equil_create(&c, &sc);
    assert_int_equal(e->window, 450);
    assert_int_equal(e->nb, 4);
    const int64_t want[5] = {0, 112, 225, 338, 450};
    assert_memory_equal(e->edges, want, sizeof want);
    assert_int_equal(e->first_start, 200);
    assert_int_equal(e->every, 100); /* one error block: a quarter window is 1 */
    assert_int_equal(e->last_start, 2000);
    equil_free(e);
    config_errors errs = {0};
    c.strain = 3.5; /* 3 blocks: refused */
    equil_validate(&c, &errs);
    assert_int_equal(errs.count, 1);
    assert_non_null(strstr(errs.lines[0], "needs 4"));
    config_errors_free(&errs);
    c.strain = 4;
    c.pre_strain_max = 1; /* below pre_strain */
    c.pressure_step_strain = 3;
    c.pressure_step_factor = 2;
    equil_validate(&c, &errs);
    assert_int_equal(errs.count, 2);
    assert_non_null(strstr(errs.lines[0], "run.pre_strain_max = 1 is below run.pre_strain = 2"));
    assert_non_null(strstr(errs.lines[1], "pressure.step_strain"));
    config_errors_free(&errs);
    /* oscillatory at gamma0 = 0.05: error blocks of 5 periods (1 strain), so
     * 2 strain is 2 blocks; 4 strain is the least */
    c = ts_default_config();
    c.equilibrate = 1;
    c.gamma0 = 0.05;
    c.strain = 2;
    equil_validate(&c, &errs);
    assert_int_equal(errs.count, 1);
    assert_non_null(strstr(errs.lines[0], "run.strain >= 4 here"));
    config_errors_free(&errs);
    c.strain = 4;
    equil_validate(&c, &errs);
    assert_int_equal(errs.count, 0);
}

/* shear_samples_to (the pre-shear and the cap in samples) starts its search
 * a period below the answer: the same as counting from 0. */
static void test_samples_to_strain(void **state)
{
    (void)state;
    const double g0[3] = {0.5, 0.0033, 3.3};
    for (int g = 0; g < 3; g++) {
        sc_config c = ts_default_config();
        c.gamma0 = g0[g];
        shear_schedule sc;
        shear_schedule_init(&sc, &c);
        const double t_sample = sc.period / (double)c.samples_per_period;
        for (int i = 0; i <= 40; i++) {
            const double strain = i * 0.37 * g0[g];
            int64_t k = 0;
            while (shear_abs_strain(&sc, (double)k * t_sample) < strain - 1e-12) k++;
            assert_int_equal(shear_samples_to(&sc, &c, strain), k);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_drift_detected),
        cmocka_unit_test(test_noise_passes),
        cmocka_unit_test(test_drift_below_tolerance_passes),
        cmocka_unit_test(test_pressure_offset),
        cmocka_unit_test(test_decides_first_steady_window),
        cmocka_unit_test(test_cap),
        cmocka_unit_test(test_restore_continues),
        cmocka_unit_test(test_restore_mid_extension),
        cmocka_unit_test(test_steady_blocks),
        cmocka_unit_test(test_samples_to_strain),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
