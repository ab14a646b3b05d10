/* test_flow.c: the imposed flow and the drag law (MODEL.md "Imposed flow",
 * "Fluid drag", "Scheme 1"). */
#include "test_support.h"

/* Three discs far from each other and from the walls (no contacts) in
 * shear flow gdot: each moves with u_f = gdot (y - y_mid) and turns at
 * omega_f = -gdot/2.  With zero contact force the velocity is that one
 * product, so it is checked to 1 ulp-scale (4e-16 relative); the position
 * after n steps is n additions of the same increment, checked to n ulps. */
static void test_free_disc_follows_flow(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.length_x = 16;
    const double L = 16, y_bot = 0, y_top = 20, y_mid = 10, gdot = 0.37;
    const double x[3] = {2.0, 7.5, 13.0}, y[3] = {3.0, 10.0, 16.5}, diam[3] = {1.0, 0.9, 1.15};
    double *wall = ts_wall_row(L, 16);
    simulation s;
    sim_setup_direct(&s, &c, 3, x, y, diam, wall, 16, wall, 16, y_bot, y_top);
    const double dt = s.sched.dt;
    step_controls ctl = {.gdot = gdot, .walls_follow_pressure = 0, .friction = 1};
    const int n_steps = 50;
    for (int n = 0; n < n_steps; n++) assert_int_equal(sim_step(&s, &ctl), 0);
    for (int64_t g = 0; g < 3; g++) {
        int i = ts_find_owned(&s.d, g);
        assert_true(i >= 0);
        double u = gdot * (y[g] - y_mid);
        assert_true(s.d.fx[i] == 0.0 && s.d.fy[i] == 0.0 && s.d.tq[i] == 0.0);
        TS_ASSERT_CLOSE(s.d.vx[i], u, 4e-16 * fabs(u));
        assert_true(s.d.vy[i] == 0.0);
        TS_ASSERT_CLOSE(s.d.w[i], -gdot / 2, 4e-16 * gdot);
        assert_true(s.d.y[i] == y[g]);
        TS_ASSERT_CLOSE(s.d.x[i], x[g] + n_steps * u * dt, n_steps * 4e-16 * (fabs(x[g]) + 1));
    }
    /* the disc above the middle moves along +x, the one below along -x,
     * the one on the middle line stays; all turn clockwise */
    assert_true(s.d.vx[ts_find_owned(&s.d, 0)] < 0 && s.d.vx[ts_find_owned(&s.d, 2)] > 0);
    assert_true(s.d.vx[ts_find_owned(&s.d, 1)] == 0.0);
    assert_true(s.d.w[0] < 0);
    /* walls move at -/+ gdot H / 2: relative velocity gdot H */
    TS_ASSERT_CLOSE(s.wl.vx[WALL_BOTTOM], -gdot * (y_top - y_bot) / 2, 1e-15);
    TS_ASSERT_CLOSE(s.wl.vx[WALL_TOP], +gdot * (y_top - y_bot) / 2, 1e-15);
    assert_true(s.wl.y[0] == y_bot && s.wl.y[1] == y_top);
    sim_free(&s);
    free(wall);
}

/* integrate_overdamped alone: u = u_f + F/zeta, w = omega_f + T/zeta_r with
 * zeta = 3 pi/(1 - phi0) and zeta_r = pi d^2/(1 - phi0) (eta_f = 1), then
 * one explicit Euler step.  Expected values are written from MODEL.md's
 * formulas, not from the code's; 1e-14 relative covers a few roundings. */
static void test_drag_coefficients(void **state)
{
    (void)state;
    const double phi0 = 0.76;
    disc_arrays d;
    discs_init(&d);
    /* two discs, diameters 1 and 1.2: the rotational drag scales as d^2 */
    ts_push_disc(&d, 0, 1.0, 2.0, 0.5, 0, 0);
    ts_push_disc(&d, 1, 4.0, 6.0, 0.6, 1, 0);
    d.n_owned = 2;
    const double F[2][2] = {{2.5, -1.0}, {-0.3, 0.7}}, T[2] = {0.3, -0.45};
    for (int i = 0; i < 2; i++) {
        d.fx[i] = F[i][0];
        d.fy[i] = F[i][1];
        d.tq[i] = T[i];
    }
    sc_config c = ts_default_config();
    c.phi0 = phi0;
    const double zeta = 3 * M_PI / (1 - phi0);
    TS_ASSERT_CLOSE(config_zeta(&c), zeta, 1e-14 * zeta);
    for (int with_flow = 0; with_flow < 2; with_flow++) {
        const double gdot = with_flow ? 0.2 : 0.0, y_mid = 3.0, dt = 1e-3;
        overdamped_params p = {
            .dt = dt, .gdot = gdot, .y_mid = y_mid, .zeta = config_zeta(&c),
            /* what sim.c passes: coeff * a^2 must equal pi d^2/(1 - phi0) */
            .zeta_r_coeff = 4.0 * M_PI / (1.0 - phi0),
            .y_min = -100, .y_max = 100, .max_step = 1.0,
        };
        double x0[2] = {d.x[0], d.x[1]}, y0[2] = {d.y[0], d.y[1]};
        integrate_result res;
        integrate_overdamped(&d, &p, &res);
        assert_int_equal(res.n_faults, 0);
        for (int i = 0; i < 2; i++) {
            double di = 2 * d.rad[i], zeta_r = M_PI * di * di / (1 - phi0);
            double ux = gdot * (y0[i] - y_mid) + F[i][0] / zeta, uy = F[i][1] / zeta;
            double w = -gdot / 2 + T[i] / zeta_r;
            TS_ASSERT_CLOSE(d.vx[i], ux, 1e-14 * (fabs(ux) + 1e-3));
            TS_ASSERT_CLOSE(d.vy[i], uy, 1e-14 * fabs(uy));
            TS_ASSERT_CLOSE(d.w[i], w, 1e-14 * fabs(w));
            TS_ASSERT_CLOSE(d.x[i], x0[i] + ux * dt, 1e-14 * fabs(x0[i]));
            TS_ASSERT_CLOSE(d.y[i], y0[i] + uy * dt, 1e-14 * fabs(y0[i]));
        }
    }
    discs_free(&d);
}

/* A disc whose x is not finite is a fault even with no force on it (a disc
 * with no partners would otherwise carry the NaN until the next rebuild). */
static void test_nonfinite_position_is_a_fault(void **state)
{
    (void)state;
    disc_arrays d;
    discs_init(&d);
    ts_push_disc(&d, 0, 1.0, 2.0, 0.5, 0, 0);
    ts_push_disc(&d, 1, 4.0, 6.0, 0.5, 1, 0);
    d.n_owned = 2;
    for (int i = 0; i < 2; i++) d.fx[i] = d.fy[i] = d.tq[i] = 0.0;
    d.x[1] = NAN;
    overdamped_params p = {.dt = 1e-3, .zeta = 40.0, .zeta_r_coeff = 50.0, .y_min = -100,
                           .y_max = 100, .max_step = 1.0};
    integrate_result res;
    integrate_overdamped(&d, &p, &res);
    assert_int_equal(res.n_faults, 1);
    assert_int_equal(res.fault_kind, FAULT_NONFINITE_POSITION);
    assert_int_equal(res.fault_gid, 1);
    discs_free(&d);
}

/* The same law inside sim_step, with the engine's own zeta and zeta_r: two
 * overlapping discs (friction on) between far walls, sheared.  After the
 * second step the springs are non-zero (the first step set the discs moving
 * at different u_f), so force and torque are both present; the velocities
 * must be u_f + F/zeta and omega_f + T/zeta_r with F, T the step's contact
 * force and torque (d.fx, d.tq) and y the position before the step. */
static void test_drag_inside_step(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.length_x = 16;
    const double L = 16, y_mid = 10, gdot = 0.05;
    const double x[2] = {8.0, 8.5}, y[2] = {9.6, 10.48}, diam[2] = {1.0, 1.1};
    double *wall = ts_wall_row(L, 16);
    simulation s;
    sim_setup_direct(&s, &c, 2, x, y, diam, wall, 16, wall, 16, 0.0, 20.0);
    /* sampling steps: they keep the step's forces in d.fx, fy, tq (the
     * stepping steps move each block from a buffer; test_contact's
     * test_fused_step_equals_separate_* shows them the same bits) */
    step_controls ctl = {.gdot = gdot, .walls_follow_pressure = 0, .friction = 1, .sample = 1};
    const double zeta = 3 * M_PI / (1 - c.phi0);
    for (int n = 0; n < 3; n++) {
        double yb[2];
        for (int g = 0; g < 2; g++) yb[g] = s.d.y[ts_find_owned(&s.d, g)];
        assert_int_equal(sim_step(&s, &ctl), 0);
        for (int g = 0; g < 2; g++) {
            int i = ts_find_owned(&s.d, g);
            double di = 2 * s.d.rad[i], zeta_r = M_PI * di * di / (1 - c.phi0);
            assert_true(s.d.fx[i] != 0.0);
            if (n > 0) assert_true(s.d.tq[i] != 0.0);
            TS_ASSERT_CLOSE(s.d.vx[i], gdot * (yb[g] - y_mid) + s.d.fx[i] / zeta,
                            1e-13 * (fabs(s.d.vx[i]) + 1e-3));
            TS_ASSERT_CLOSE(s.d.vy[i], s.d.fy[i] / zeta, 1e-13 * fabs(s.d.vy[i]));
            TS_ASSERT_CLOSE(s.d.w[i], -gdot / 2 + s.d.tq[i] / zeta_r, 1e-13 * (fabs(s.d.w[i]) + 1e-3));
        }
        /* Newton's third law through the engine */
        TS_ASSERT_CLOSE(s.d.fx[0] + s.d.fx[1], 0.0, 1e-12 * fabs(s.d.fx[0]));
        TS_ASSERT_CLOSE(s.d.fy[0] + s.d.fy[1], 0.0, 1e-12 * fabs(s.d.fy[0]));
    }
    sim_free(&s);
    free(wall);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_disc_follows_flow),
        cmocka_unit_test(test_drag_coefficients),
        cmocka_unit_test(test_drag_inside_step),
        cmocka_unit_test(test_nonfinite_position_is_a_fault),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
