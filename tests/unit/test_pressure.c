/* test_pressure.c: a static packing under P_ext reaches wall force balance
 * and the bulk stress of MODEL.md (sigma_yy = -P_ext); the preparation
 * reaches phi_start whatever the time step. */
#include "test_support.h"

#ifndef PRESSURE_VERBOSE
#define PRESSURE_VERBOSE 0
#endif

typedef struct {
    double wall_bot_fy, wall_top_fy, syy, P, phi, H, Z;
} relax_state;

/* Relaxes a fresh scene at gdot = 0 with the walls following P_ext, then
 * averages the last n_avg sampled steps (one every `every`). */
static relax_state relax(double mu_p, double kn_over_P, double phi_start, int n_relax, int n_avg,
                         int every)
{
    sc_config c = ts_default_config();
    c.n_discs = 320;
    c.length_x = 16;
    c.mu_p = mu_p;
    c.kn_over_P = kn_over_P;
    c.phi_start = phi_start;
    simulation s;
    assert_int_equal(sim_create(&s, &c), 0);
    const double L = s.length_x;
    const int nb = s.sample.n_bins;
    double *fab = malloc(3 * (size_t)nb * sizeof *fab);
    sample_values sv = {.fabric_count = fab, .fabric_fn = fab + nb, .fabric_ft = fab + 2 * nb};
    relax_state acc = {0};
    int n_samples = 0;
    for (int n = 0; n < n_relax + n_avg; n++) {
        int sample = n >= n_relax && (n - n_relax) % every == 0;
        int diag = PRESSURE_VERBOSE && n % 1000 == 0;
        step_controls ctl = {.gdot = 0, .walls_follow_pressure = 1, .friction = 1,
                             .sample = sample || diag};
        assert_int_equal(sim_step(&s, &ctl), 0);
        if (!ctl.sample) continue;
        par_sum_i64(s.sample.v, s.sample.n_values);
        sample_finish(&s.sample, L, &sv);
        if (diag)
            fprintf(stderr, "step %6d H %.5f wall fy %+.5f %+.5f (P L = %g) P_bulk %.4f phi %.4f Z %.3f\n",
                    n, walls_height(&s.wl), s.wall_force[1], s.wall_force[3], L, sv.P, sv.phi, sv.Z);
        if (!sample) continue;
        acc.wall_bot_fy += s.wall_force[1];
        acc.wall_top_fy += s.wall_force[3];
        acc.syy += sv.syy;
        acc.P += sv.P;
        acc.phi += sv.phi;
        acc.Z += sv.Z;
        acc.H += walls_height(&s.wl);
        n_samples++;
    }
    acc.wall_bot_fy /= n_samples;
    acc.wall_top_fy /= n_samples;
    acc.syy /= n_samples;
    acc.P /= n_samples;
    acc.phi /= n_samples;
    acc.Z /= n_samples;
    acc.H /= n_samples;
    free(fab);
    sim_free(&s);
    return acc;
}

/* Frictional packing (mu_p = 0.4), N = 320 in L_x = 16 (H ~ 20.6, bulk ~ 10.6
 * high), compressed by sim_create to phi_start = 0.80, then 8000 steps with
 * the walls following P_ext and no shear, then 2000 steps averaged (a
 * sample every 10 steps).
 *
 * k_n/P = 1e3 instead of the default 3e4: in units of t_0 the relaxation does
 * not depend on k_n, but the pressure error left by an imperfect start
 * packing (~ k_n * (phi_start - phi_eq)) is 30 times smaller, so the packing
 * settles within the step budget (at 3e4 the bulk P was still 5% high after
 * 16000 steps; frictionless packings kept creeping, bulk P ~0.8).
 *
 * Measured (seeds 1-5): wall forces within 0.2% of P_ext L_x = 16, bulk
 * P = 1.000 .. 1.023.  What is left is the slow expansion of the packing:
 * the drag on the moving discs carries the difference between the wall
 * load and the bulk stress, about (N/4)/N_w ~ 5 times the wall's own
 * imbalance, plus the sampling noise of a ~10 d high virial region.
 * Tolerances: wall forces 1% (0.16, five times the worst measured), bulk
 * P 5% (twice the worst measured); a sign error, a missing factor, a wrong
 * region area or a wrong P_ext in the wall law would be off by O(1). */
static void test_static_packing_pressure(void **state)
{
    (void)state;
    const double L = 16.0;
    relax_state r = relax(0.4, 1e3, 0.80, 8000, 2000, 10);
    TS_ASSERT_CLOSE(r.wall_bot_fy, -1.0 * L, 0.01 * L); /* discs push the bottom wall down */
    TS_ASSERT_CLOSE(r.wall_top_fy, +1.0 * L, 0.01 * L); /* and the top wall up */
    TS_ASSERT_CLOSE(r.wall_top_fy + r.wall_bot_fy, 0.0, 0.01 * L);
    TS_ASSERT_CLOSE(r.syy, -1.0, 0.05);
    TS_ASSERT_CLOSE(r.P, -r.syy, 1e-12);
    /* a dense packing, contacts present */
    assert_true(r.phi > 0.78 && r.phi < 0.86);
    assert_true(r.Z > 2.5 && r.Z < 4.5);
}

/* The preparation compresses at a speed set in units of t_0, not per step:
 * at dt/t_0 = 0.02 a fixed fraction of H per step compressed 5 times faster
 * than at the default 0.1, the wall pressure reached 484 P_ext and the
 * jammed-start rule stopped it at phi 0.755 instead of phi_start = 0.78
 * (N = 250, L_x = 16).  Both steps must now reach phi_start unjammed. */
static void test_preparation_independent_of_dt(void **state)
{
    (void)state;
    const double dts[2] = {0.02, 0.1};
    for (int k = 0; k < 2; k++) {
        sc_config c = ts_default_config();
        c.n_discs = 250;
        c.length_x = 16;
        c.phi_start = 0.78;
        c.dt_over_t0 = dts[k];
        simulation s;
        assert_int_equal(sim_create(&s, &c), 0);
        assert_int_equal(s.prep_jammed, 0);
        TS_ASSERT_CLOSE(s.prep_phi, 0.78, 1e-3);
        sim_free(&s);
    }
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_static_packing_pressure),
        cmocka_unit_test(test_preparation_independent_of_dt),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
