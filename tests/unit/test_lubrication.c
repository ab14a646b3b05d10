/* test_lubrication.c: scheme 2 (docs/lubrication.md).
 * - two discs pushed together by a constant force follow the analytic 2D
 *   lubrication law h(t) = (h0^-1/2 + F t/(2 c R^3/2))^-2, c = 3 sqrt(2) pi,
 *   then approach at the constant rate F/A(h_min) below h_min until contact;
 *   the error is first order in dt (measured order printed and checked);
 * - two discs sliding past each other feel -B s t and torques -a B s;
 * - hard cases (the four corners St 1e-3 / 0.4, J 1e-4 / 0.1) run 10^5
 *   steps with bounded overlap and velocity. */
#include "test_support.h"

#include "lubrication.h"

#define C_N (3.0 * M_SQRT2 * M_PI)

/* Two owned discs on the x axis, lists by hand (each the other's partner). */
typedef struct {
    disc_arrays d;
    neighbor_list nl;
    lub_workspace w;
    int start[3], idx[2];
} pair_scene;

static void pair_init(pair_scene *p, double a, double h0)
{
    memset(p, 0, sizeof *p);
    discs_init(&p->d);
    ts_push_disc(&p->d, 0, 10.0, 5.0, a, 0, 0);
    ts_push_disc(&p->d, 1, 10.0 + 2 * a + h0, 5.0, a, 1, 0);
    p->d.n_owned = 2;
    p->start[0] = 0; p->start[1] = 1; p->start[2] = 2;
    p->idx[0] = 1; p->idx[1] = 0;
    p->nl.n_owned = 2;
    p->nl.start = p->start;
    p->nl.idx = p->idx;
}

static void pair_free(pair_scene *p)
{
    discs_free(&p->d);
    lub_workspace_free(&p->w);
}

static lub_params pair_params(double dt, double rho)
{
    lub_params lp = {.dt = dt, .rho = rho, .hmin = 1e-3, .hmax = 0.2, .length_x = 100,
                     .first_wall_gid = INT64_MAX, .first_top_gid = INT64_MAX,
                     .y_min = -1e9, .y_max = 1e9, .max_step = 1e9, .tol = 1e-12, .max_iter = 100};
    return lp; /* no drag: zeta = zeta_r = 0 */
}

static double analytic_h(double h0, double F, double R, double t)
{
    double s = 1.0 / sqrt(h0) + F * t / (2.0 * C_N * pow(R, 1.5));
    return 1.0 / (s * s);
}

/* Pushes the pair together with force F on each until the gap is below
 * h_stop; returns the time, and the gap error at time t_cmp in *err. */
static double approach(double dt, double t_cmp, double *err, double *h_cmp, double h_stop)
{
    const double a = 0.5, R = 0.25, F = 1.0, h0 = 0.1;
    pair_scene p;
    pair_init(&p, a, h0);
    lub_params lp = pair_params(dt, 1e-7);
    double t = 0;
    int done_cmp = 0;
    *err = NAN;
    for (long n = 0; n < 100000000L; n++) {
        double h = p.d.x[1] - p.d.x[0] - 2 * a;
        if (!done_cmp && t >= t_cmp - 1e-12) {
            *h_cmp = h;
            *err = h - analytic_h(h0, F, R, t);
            done_cmp = 1;
        }
        if (h < h_stop) break;
        p.d.fx[0] = F;
        p.d.fx[1] = -F;
        lub_result res;
        integrate_lubrication(&p.d, &p.nl, &lp, &p.w, NULL, &res);
        assert_true(res.converged);
        t = (n + 1) * dt;
    }
    pair_free(&p);
    return t;
}

static void test_two_disc_approach(void **state)
{
    (void)state;
    const double R = 0.25, F = 1.0, h0 = 0.1, hmin = 1e-3;
    double err = NAN, hc = NAN;
    /* the analytic law down to h_min, then the constant rate below */
    double t_hmin = 2.0 * C_N * pow(R, 1.5) * (1.0 / sqrt(hmin) - 1.0 / sqrt(h0)) / F;
    double t_contact = t_hmin + hmin * C_N * pow(R / hmin, 1.5) / F;
    double t = approach(2e-3, 20.0, &err, &hc, 0.0);
    fprintf(stderr, "h(20) = %.8f (analytic %.8f), contact at t = %.4f (analytic %.4f)\n", hc,
            analytic_h(h0, F, R, 20.0), t, t_contact);
    TS_ASSERT_CLOSE(err / hc, 0.0, 1e-3);
    TS_ASSERT_CLOSE(t / t_contact, 1.0, 2e-3);
    /* order of accuracy: gap error at t = 20 against dt */
    double dts[4] = {0.8, 0.4, 0.2, 0.1}, e[4];
    for (int k = 0; k < 4; k++) {
        approach(dts[k], 20.0, &e[k], &hc, 1e-4);
        fprintf(stderr, "dt %.3f  gap error at t = 20: %.4e\n", dts[k], e[k]);
    }
    for (int k = 1; k < 4; k++) {
        double order = log2(fabs(e[k - 1] / e[k]));
        fprintf(stderr, "observed order %.3f\n", order);
        assert_true(order > 0.85 && order < 1.15);
    }
}

static void test_sliding_pair(void **state)
{
    (void)state;
    const double a = 0.5, h = 0.01, V = 0.3, dt = 1e-4, rho = 1e3;
    pair_scene p;
    pair_init(&p, a, h);
    p.d.vy[0] = V; /* disc 0 slides along +y past disc 1: n = +x, t = +y, s = V */
    lub_params lp = pair_params(dt, rho);
    lub_result res;
    integrate_lubrication(&p.d, &p.nl, &lp, &p.w, NULL, &res);
    const double m = rho * M_PI * a * a, I = 0.5 * m * a * a;
    const double B = 2.0 * M_SQRT2 * M_PI * sqrt(0.25 / h);
    /* force on 0 is -B V t (opposes the slip), on 1 +B V t; both torques -a B V */
    const double dv0 = p.d.vy[0] - V, dv1 = p.d.vy[1];
    fprintf(stderr, "sliding: dv0 %.6e (expect %.6e), dv1 %.6e, w0 %.6e w1 %.6e (expect %.6e)\n",
            dv0, -dt * B * V / m, dv1, p.d.w[0], p.d.w[1], -dt * a * B * V / I);
    TS_ASSERT_CLOSE(dv0 / (-dt * B * V / m), 1.0, 1e-3);
    TS_ASSERT_CLOSE(dv1 / (dt * B * V / m), 1.0, 1e-3);
    TS_ASSERT_CLOSE(p.d.w[0] / (-dt * a * B * V / I), 1.0, 1e-3);
    TS_ASSERT_CLOSE(p.d.w[1] / (-dt * a * B * V / I), 1.0, 1e-3);
    TS_ASSERT_CLOSE(p.d.vx[0], 0.0, 1e-15); /* no normal motion: no normal force */
    pair_free(&p);
    /* normal: approach at speed U feels A U against it */
    pair_init(&p, a, h);
    p.d.vx[0] = V;
    integrate_lubrication(&p.d, &p.nl, &lp, &p.w, NULL, &res);
    const double A = C_N * pow(0.25 / h, 1.5);
    TS_ASSERT_CLOSE((p.d.vx[0] - V) / (-dt * A * V / m), 1.0, 1e-2);
    TS_ASSERT_CLOSE(p.d.vx[1] / (dt * A * V / m), 1.0, 1e-2);
    pair_free(&p);
}

/* A small sheared channel on scheme 2; returns the largest overlap and the
 * largest disc speed relative to the affine flow over n steps. */
static void hard_case(double J, double St, double phi, long n_steps, double max_ovl, double max_v)
{
    sc_config c = ts_default_config();
    c.n_discs = 50;
    c.length_x = 6;
    c.mode = SHEAR_STEADY;
    c.J = J;
    c.stokes = St;
    c.phi_start = phi;
    c.scheme = SCHEME_LUBRICATION;
    simulation s;
    assert_int_equal(sim_create(&s, &c), 0);
    double ovl = 0, vmax = 0, gmin = 1;
    long it = 0;
    for (long n = 0; n < n_steps; n++) {
        step_controls ctl = {.gdot = s.sched.gdot0, .walls_follow_pressure = 1, .friction = 1};
        int rc = sim_step(&s, &ctl);
        if (rc) fail_msg("step %ld: %s", n, s.fault_text);
        if (s.max_overlap > ovl) ovl = s.max_overlap;
        if (s.lub_last.min_gap < gmin) gmin = s.lub_last.min_gap;
        it += s.lub_last.iterations;
        if (n % 100 == 0) {
            double ym = 0.5 * (s.wl.y[0] + s.wl.y[1]);
            for (int i = 0; i < s.d.n_owned; i++) {
                double v = hypot(s.d.vx[i] - J * (s.d.y[i] - ym), s.d.vy[i]);
                if (v > vmax) vmax = v;
            }
        }
    }
    fprintf(stderr, "J %g St %g: %ld steps, max overlap %.3g, max |u - u_f| %.3g, "
                    "smallest gap %.3g (h_min 1e-3), mean CG iterations %.1f, H %.3f\n",
            J, St, n_steps, ovl, vmax, gmin, (double)it / n_steps, walls_height(&s.wl));
    assert_true(ovl < max_ovl);
    assert_true(vmax < max_v);
    sim_free(&s);
}

/* A disc near a free wall (imposed pressure), the wall sliding in x: after
 * the implicit step the wall's y-velocity satisfies its own equation,
 * zeta_w V = (lubrication force of the disc on the wall)_y + rhs, with the
 * force evaluated from the pair law at the solved velocities.  The pair is
 * oblique (n_x n_y != 0), so the wall's known x-velocity pushes it in y:
 * a sign error in that known part (fixed 2026-12-13) breaks the balance. */
static void test_wall_balance_oblique(void **state)
{
    (void)state;
    const double a = 0.5, h = 0.02, dt = 1e-3, rho = 1e-2, zeta_w = 40.0;
    disc_arrays d;
    discs_init(&d);
    const double c = (2 * a + h) / M_SQRT2; /* centres along the diagonal */
    ts_push_disc(&d, 0, 10.0 + c, 5.0 + c, a, 0, 0); /* the flowing disc */
    ts_push_disc(&d, 1, 10.0, 5.0, a, 1, 0);         /* a bottom-wall disc */
    d.n_owned = 1;
    d.n_wall = 1;
    d.vx[0] = 0.2;
    d.vy[0] = -0.1;
    int start[2] = {0, 1}, idx[1] = {1};
    neighbor_list nl = {.n_owned = 1, .start = start, .idx = idx};
    lub_workspace w;
    memset(&w, 0, sizeof w);
    lub_params lp = pair_params(dt, rho);
    lp.zeta = 39.27;
    lp.first_wall_gid = 1;
    lp.first_top_gid = 2;
    lp.wall_vx[0] = 1.5;
    lp.walls_free = 1;
    lp.wall_zeta[0] = lp.wall_zeta[1] = zeta_w;
    lp.wall_rhs[0] = 0.7; /* contact force and load on the bottom wall */
    lub_result res;
    integrate_lubrication(&d, &nl, &lp, &w, NULL, &res);
    assert_true(res.converged);
    double A, B;
    assert_true(lub_pair_coeffs(2 * a + h, a, a, lp.hmin, lp.hmax, &A, &B));
    /* n from i (the disc) to j (the wall disc) points down-left; t = (-n_y, n_x) */
    const double n_x = -M_SQRT1_2, n_y = -M_SQRT1_2, t_x = -n_y, t_y = n_x;
    const double V = res.wall_vy[0];
    const double ex = d.vx[0] - lp.wall_vx[0], ey = d.vy[0] - V; /* u_i - u_j */
    const double vn = -(ex * n_x + ey * n_y);                      /* (u_j - u_i).n */
    const double sl = ex * t_x + ey * t_y + a * d.w[0];
    const double fi_y = A * vn * n_y - B * sl * t_y; /* lubrication force on the disc */
    fprintf(stderr, "wall balance: zeta_w V %.10g, F_lub,wall + rhs %.10g, wall_force %.10g\n",
            zeta_w * V, -fi_y + lp.wall_rhs[0], fixed_to_double(res.wall_force[1]));
    /* CG to 1e-12 of the preconditioned residual: 1e-8 of the terms (A ~ 1e2) */
    TS_ASSERT_CLOSE(zeta_w * V, -fi_y + lp.wall_rhs[0], 1e-8 * (A + zeta_w));
    TS_ASSERT_CLOSE(fixed_to_double(res.wall_force[1]), -fi_y, 1e-8 * A);
    assert_true(fabs(V) > 1e-3); /* the known x-velocity does push the wall */
    discs_free(&d);
    lub_workspace_free(&w);
}

static void test_hard_inertial_fast(void **state)
{
    (void)state;
    hard_case(0.1, 0.4, 0.75, 100000, 0.05, 2.0);
}

static void test_hard_jammed(void **state)
{
    (void)state;
    hard_case(1e-4, 0.4, 0.78, 100000, 0.05, 0.5);
}

static void test_hard_stiff_lubrication(void **state)
{
    (void)state;
    /* contacts carry no lubrication (MODEL.md: 0 < h): a disc released from
     * a contact moves at up to k delta / zeta (~8 at the overlap bound 0.01
     * and k_n/P = 3e4) until the next gap stops it */
    hard_case(0.1, 1e-3, 0.75, 100000, 0.05, 10.0);
}

/* The fourth corner of the range (St 1e-3, J 1e-4): a jammed
 * packing of nearly massless discs, where the lubrication is stiffest
 * against the slow shear. */
static void test_hard_jammed_light(void **state)
{
    (void)state;
    hard_case(1e-4, 1e-3, 0.78, 100000, 0.05, 0.5);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_disc_approach),
        cmocka_unit_test(test_sliding_pair),
        cmocka_unit_test(test_wall_balance_oblique),
        cmocka_unit_test(test_hard_inertial_fast),
        cmocka_unit_test(test_hard_jammed),
        cmocka_unit_test(test_hard_stiff_lubrication),
        cmocka_unit_test(test_hard_jammed_light),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc;
}
