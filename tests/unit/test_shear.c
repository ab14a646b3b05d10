/* test_shear.c: gdot(t), gamma(t), |strain| and the sampling schedule. */
#include "test_support.h"

static sc_config osc_config(double J, double gamma0, int64_t spp, double pre, double strain)
{
    sc_config c = ts_default_config();
    c.mode = SHEAR_OSCILLATORY;
    c.J = J;
    c.gamma0 = gamma0;
    c.samples_per_period = spp;
    c.pre_strain = pre;
    c.strain = strain;
    return c;
}

/* Integral of |gdot| by the midpoint rule (reference for shear_abs_strain). */
static double abs_strain_numeric(const shear_schedule *s, double t, int n)
{
    double h = t / n, sum = 0;
    for (int k = 0; k < n; k++) sum += fabs(shear_rate(s, (k + 0.5) * h));
    return sum * h;
}

/* The time step: at most dt_over_t0 * t_0 (4 ulps of slack for the
 * division t_sample / steps), and not shortened by more than one step's
 * worth (the schedule takes the fewest steps per sample that fit). */
static void check_dt(const shear_schedule *s, const sc_config *c, double t_sample)
{
    double dt_max = c->dt_over_t0 * config_t0(c);
    assert_true(s->dt > 0);
    assert_true(s->dt <= dt_max * (1 + 4 * DBL_EPSILON));
    assert_true(s->steps_per_sample >= 1);
    if (s->steps_per_sample > 1) assert_true(s->dt > dt_max * (s->steps_per_sample - 1) / s->steps_per_sample);
    /* samples fall on steps: steps_per_sample steps are one sample interval
     * (relative 1e-13: one multiplication of a ~1e5-step count) */
    TS_ASSERT_CLOSE(s->steps_per_sample * s->dt, t_sample, 1e-13 * t_sample);
}

static void test_oscillatory_schedule(void **state)
{
    (void)state;
    const double J[3] = {1e-2, 1e-3, 1e-1}, g0[3] = {1.0, 0.05, 3.0};
    for (int k = 0; k < 3; k++) {
        sc_config c = osc_config(J[k], g0[k], 60, 2.0, 8.0);
        shear_schedule s;
        shear_schedule_init(&s, &c);
        assert_int_equal(s.mode, SHEAR_OSCILLATORY);
        TS_ASSERT_CLOSE(s.gdot0, J[k], 1e-15);             /* eta_f = P_ext = 1 */
        TS_ASSERT_CLOSE(s.gdot0, s.gamma0 * s.omega, 1e-15 * J[k]);
        TS_ASSERT_CLOSE(s.period, 2 * M_PI * g0[k] / J[k], 1e-13 * s.period);
        check_dt(&s, &c, s.period / 60);
        /* 60 samples per period land on the period: sample 60 is at t = T */
        TS_ASSERT_CLOSE((double)(60 * s.steps_per_sample) * s.dt, s.period, 1e-13 * s.period);
        /* measured samples cover whole periods, at least `strain` of |strain|
         * (4 gamma0 per period), with the fewest periods that do */
        int64_t meas = s.n_samples - s.n_pre_samples;
        assert_true(meas > 0 && meas % 60 == 0);
        int64_t periods = meas / 60;
        assert_true(periods * 4 * g0[k] >= c.strain - 1e-9);
        if (periods > 1) assert_true((periods - 1) * 4 * g0[k] < c.strain);
        /* pre-shear: the fewest samples that reach pre_strain */
        double t_s = s.period / 60;
        assert_true(shear_abs_strain(&s, s.n_pre_samples * t_s) >= c.pre_strain - 1e-9);
        if (s.n_pre_samples > 0)
            assert_true(shear_abs_strain(&s, (s.n_pre_samples - 1) * t_s) < c.pre_strain);
        /* gdot and gamma */
        for (int q = 0; q < 7; q++) {
            double t = q * s.period / 7.3;
            TS_ASSERT_CLOSE(shear_rate(&s, t), J[k] * cos(s.omega * t), 1e-15 * J[k]);
            TS_ASSERT_CLOSE(shear_strain(&s, t), g0[k] * sin(s.omega * t), 1e-15 * g0[k]);
        }
    }
}

/* |strain| is 4 gamma0 per period (gamma0 per quarter), monotone, and the
 * integral of |gdot|: against a 2e5-point midpoint rule (error ~ h^2 plus
 * the kinks of |cos|, ~1e-9 of gamma0; tolerance 1e-7 gamma0). */
static void test_abs_strain(void **state)
{
    (void)state;
    sc_config c = osc_config(1e-2, 0.8, 60, 2.0, 8.0);
    shear_schedule s;
    shear_schedule_init(&s, &c);
    const double T = s.period, g0 = 0.8;
    TS_ASSERT_CLOSE(shear_abs_strain(&s, 0.0), 0.0, 1e-15);
    TS_ASSERT_CLOSE(shear_abs_strain(&s, T / 4), g0, 1e-12);
    TS_ASSERT_CLOSE(shear_abs_strain(&s, T / 2), 2 * g0, 1e-12);
    TS_ASSERT_CLOSE(shear_abs_strain(&s, T), 4 * g0, 1e-12);
    TS_ASSERT_CLOSE(shear_abs_strain(&s, 3 * T), 12 * g0, 1e-11);
    /* over any whole period, wherever it starts */
    for (int q = 0; q < 10; q++) {
        double t0 = q * 0.137 * T;
        TS_ASSERT_CLOSE(shear_abs_strain(&s, t0 + T) - shear_abs_strain(&s, t0), 4 * g0, 1e-11);
    }
    double prev = -1;
    for (int q = 0; q <= 400; q++) {
        double t = q * 2.5 * T / 400;
        double a = shear_abs_strain(&s, t);
        assert_true(a >= prev - 1e-15);
        prev = a;
        if (q % 37 == 0) TS_ASSERT_CLOSE(a, abs_strain_numeric(&s, t, 200000), 1e-7 * g0);
    }
}

static void test_steady_schedule(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.mode = SHEAR_STEADY;
    c.J = 3e-3;
    c.sample_strain = 0.01;
    c.pre_strain = 2.0;
    c.strain = 8.0;
    shear_schedule s;
    shear_schedule_init(&s, &c);
    const double gdot = 3e-3;
    TS_ASSERT_CLOSE(s.gdot0, gdot, 1e-18);
    check_dt(&s, &c, c.sample_strain / gdot);
    assert_int_equal(s.n_pre_samples, 200);
    assert_int_equal(s.n_samples - s.n_pre_samples, 800);
    for (int q = 0; q < 9; q++) {
        double t = q * 123.4;
        TS_ASSERT_CLOSE(shear_rate(&s, t), gdot, 1e-18);
        TS_ASSERT_CLOSE(shear_strain(&s, t), gdot * t, 1e-15 * (gdot * t + 1));
        TS_ASSERT_CLOSE(shear_abs_strain(&s, t), gdot * t, 1e-15 * (gdot * t + 1));
    }
    /* each sample interval is sample_strain of strain */
    TS_ASSERT_CLOSE(shear_strain(&s, s.steps_per_sample * s.dt), c.sample_strain, 1e-13);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_oscillatory_schedule),
        cmocka_unit_test(test_abs_strain),
        cmocka_unit_test(test_steady_schedule),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
