/* test_lubrication.c: scheme 2 (docs/lubrication.md).
 * - two discs pushed together by a constant force follow the analytic 2D
 *   lubrication law h(t) = (h0^-1/2 + F t/(2 c R^3/2))^-2, c = 3 sqrt(2) pi,
 *   then approach at the constant rate F/A(h_min) below h_min until contact;
 *   the error is first order in dt (measured order printed and checked);
 * - the pair law, one test per mode, against the formulas of docs/lubrication.md
 *   ("Tangential lubrication") written out here, at the velocities the step
 *   solved for (backward Euler: m (u^1 - u^0)/dt is the force at u^1):
 *   squeeze (normal), shear (relative tangential translation, equal and
 *   unequal radii), counter-rotation (rolling: s = 0, torques +-C G, no
 *   force), co-rotation (pure slip), the plane limit a_j -> inf (Jeffrey and
 *   Onishi 1981: translation 2 sqrt(2) pi (a/h)^1/2, rotation no force,
 *   torque 2 sqrt(2) pi a^2 (a/h)^1/2) and the dissipated power
 *   -(A v_n^2 + B s^2 + C G^2) <= 0 for a general oblique pair;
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
    neighbor_build_pairs(&p->nl, 2); /* the solver works the pairs from the half list */
}

static void pair_free(pair_scene *p)
{
    discs_free(&p->d);
    neighbor_release_pairs(&p->nl);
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

/* ---- The pair law by modes: the expected loads from docs/lubrication.md's formulas. ---- */

/* Velocities (vx, vy, w) of discs i and j, and the loads (fx, fy, torque) on them. */
typedef struct {
    double u[2][3];
} pair_state;

typedef struct {
    double A, B, C, s, G, vn;
    double f[2][3];
} pair_law;

/* The leading-order 2D pair law at gap h > h_min (so h_e = h), n from i to j, t = (-n_y, n_x). */
static pair_law expected_law(double ai, double aj, double h, double nx, double ny, const pair_state *v)
{
    pair_law L;
    const double R = ai * aj / (ai + aj), tx = -ny, ty = nx;
    L.A = 3.0 * M_SQRT2 * M_PI * pow(R / h, 1.5);
    L.B = M_SQRT2 * M_PI * sqrt(R / h);
    L.C = 4.0 * M_SQRT2 * M_PI * R * R * sqrt(R / h);
    const double dx = v->u[0][0] - v->u[1][0], dy = v->u[0][1] - v->u[1][1];
    const double wi = v->u[0][2], wj = v->u[1][2];
    L.vn = dx * nx + dy * ny;
    const double ut = dx * tx + dy * ty;
    L.s = ut + ai * wi + aj * wj;
    L.G = 0.5 * (ut * (1.0 / ai - 1.0 / aj) + (aj * wj - ai * wi) / R);
    const double ft = -(L.B * L.s + 0.5 * L.C * (1.0 / ai - 1.0 / aj) * L.G); /* t-force on i */
    L.f[0][0] = -L.A * L.vn * nx + ft * tx;
    L.f[0][1] = -L.A * L.vn * ny + ft * ty;
    L.f[1][0] = -L.f[0][0];
    L.f[1][1] = -L.f[0][1];
    L.f[0][2] = -ai * L.B * L.s + L.C * L.G * ai / (2.0 * R);
    L.f[1][2] = -aj * L.B * L.s - L.C * L.G * aj / (2.0 * R);
    return L;
}

/* One implicit step (no drag, no contacts) of discs i (radius ai) and j (aj) at gap h along
 * the direction theta, from the velocities v0; returns the solved velocities in *v1 and the
 * loads on both discs, m (u^1 - u^0)/dt and I (w^1 - w^0)/dt, in *f. */
static void pair_step(double ai, double aj, double h, double theta, const pair_state *v0,
                      pair_state *v1, double f[2][3], double *nx, double *ny)
{
    const double rho = 1.0, dt = 1e-2, r = ai + aj + h;
    disc_arrays d;
    discs_init(&d);
    *nx = cos(theta);
    *ny = sin(theta);
    ts_push_disc(&d, 0, 10.0, 5.0, ai, 0, 0);
    ts_push_disc(&d, 1, 10.0 + r * *nx, 5.0 + r * *ny, aj, 1, 0);
    d.n_owned = 2;
    int start[3] = {0, 1, 2}, idx[2] = {1, 0};
    neighbor_list nl = {.n_owned = 2, .start = start, .idx = idx};
    neighbor_build_pairs(&nl, 2);
    for (int k = 0; k < 2; k++) {
        d.vx[k] = v0->u[k][0];
        d.vy[k] = v0->u[k][1];
        d.w[k] = v0->u[k][2];
    }
    /* the direction the code sees (positions rounded), before the step moves the discs */
    const double ex = d.x[1] - d.x[0], ey = d.y[1] - d.y[0], rr = hypot(ex, ey);
    *nx = ex / rr;
    *ny = ey / rr;
    lub_workspace w;
    memset(&w, 0, sizeof w);
    lub_params lp = pair_params(dt, rho);
    lp.length_x = 1e12; /* no periodic image in the way, even for the plane limit */
    lp.tol = 1e-14; /* the velocity error bound: the force balance on each disc to ~1e-12 */
    lp.max_iter = 1000;
    lub_result res;
    integrate_lubrication(&d, &nl, &lp, &w, NULL, &res);
    assert_true(res.converged);
    assert_int_equal(res.n_pairs, 2);
    const double rad[2] = {ai, aj};
    for (int k = 0; k < 2; k++) {
        const double m = rho * M_PI * rad[k] * rad[k], I = 0.5 * m * rad[k] * rad[k];
        v1->u[k][0] = d.vx[k];
        v1->u[k][1] = d.vy[k];
        v1->u[k][2] = d.w[k];
        f[k][0] = m * (d.vx[k] - v0->u[k][0]) / dt;
        f[k][1] = m * (d.vy[k] - v0->u[k][1]) / dt;
        f[k][2] = I * (d.w[k] - v0->u[k][2]) / dt;
    }
    discs_free(&d);
    lub_workspace_free(&w);
    neighbor_release_pairs(&nl);
}

/* Runs the step and checks the loads on the first n_checked discs (2: all six) against the
 * formulas at the solved velocities; returns the law there (s, G, coefficients) and the
 * measured loads.  A disc's load is its momentum change, m (u^1 - u^0)/dt, so it is as exact as
 * the solve's force balance on it; the solve bounds velocity errors, residual / (m/dt), so on a
 * disc of huge mass (the plane limit's) the load is not held to the law. */
static pair_law check_mode_of(const char *name, double ai, double aj, double h, double theta,
                              const pair_state *v0, double f[2][3], pair_state *v1, int n_checked)
{
    double nx, ny;
    pair_step(ai, aj, h, theta, v0, v1, f, &nx, &ny);
    pair_law L = expected_law(ai, aj, h, nx, ny, v1);
    double scale = 0;
    for (int k = 0; k < 2; k++)
        for (int c = 0; c < 3; c++) scale = fmax(scale, fabs(L.f[k][c]));
    fprintf(stderr, "%s: a_i %g a_j %g h %g: s %.6g G %.6g; F_i (%.9g, %.9g) T_i %.9g, "
                    "F_j (%.9g, %.9g) T_j %.9g\n", name, ai, aj, h, L.s, L.G, f[0][0], f[0][1],
            f[0][2], f[1][0], f[1][1], f[1][2]);
    for (int k = 0; k < n_checked; k++)
        for (int c = 0; c < 3; c++) TS_ASSERT_CLOSE(f[k][c], L.f[k][c], 1e-8 * scale);
    return L;
}

static pair_law check_mode(const char *name, double ai, double aj, double h, double theta,
                           const pair_state *v0, double f[2][3], pair_state *v1)
{
    return check_mode_of(name, ai, aj, h, theta, v0, f, v1, 2);
}

static void test_pair_squeeze(void **state)
{
    (void)state;
    const double a = 0.5, h = 0.01, V = 0.3;
    pair_state v0 = {{{V, 0, 0}, {0, 0, 0}}}, v1;
    double f[2][3];
    /* approach along n = +x at V: F on i = -A V n with A = 3 sqrt(2) pi (R/h)^3/2, no torque */
    pair_law L = check_mode("squeeze", a, a, h, 0.0, &v0, f, &v1);
    TS_ASSERT_CLOSE(L.A, 3.0 * M_SQRT2 * M_PI * pow(0.25 / h, 1.5), 1e-12 * L.A);
    TS_ASSERT_CLOSE(f[0][0] / (-L.A * (v1.u[0][0] - v1.u[1][0])), 1.0, 1e-8);
    TS_ASSERT_CLOSE(f[0][1], 0.0, 1e-9 * L.A);
    TS_ASSERT_CLOSE(f[0][2], 0.0, 1e-9 * L.A);
    TS_ASSERT_CLOSE(f[1][2], 0.0, 1e-9 * L.A);
}

static void test_pair_shear(void **state)
{
    (void)state;
    const double h = 0.01, V = 0.3;
    /* equal radii: i slides along t past j, no spin: G = 0 (to the solve's spin-up), F = -B s t */
    pair_state v0 = {{{0, V, 0}, {0, 0, 0}}}, v1; /* n = +x, t = +y */
    double f[2][3];
    pair_law L = check_mode("shear, equal radii", 0.5, 0.5, h, 0.0, &v0, f, &v1);
    TS_ASSERT_CLOSE(L.B, M_SQRT2 * M_PI * sqrt(0.25 / h), 1e-12 * L.B);
    TS_ASSERT_CLOSE(f[0][1] / (-L.B * L.s), 1.0, 1e-8);
    TS_ASSERT_CLOSE(f[0][2] / (-0.5 * L.B * L.s + L.C * L.G), 1.0, 1e-8);
    assert_true(f[0][1] < 0 && f[1][1] > 0 && f[0][2] < 0 && f[1][2] < 0);
    /* unequal radii along an oblique line: both modes, G = (1/a_i - 1/a_j) ut/2 + ... */
    pair_state v2 = {{{0.2, -0.1, 0}, {-0.05, 0.1, 0}}};
    L = check_mode("shear, unequal radii", 0.6, 0.25, 0.02, 0.7, &v2, f, &v1);
    assert_true(fabs(L.C * L.G * L.G) > 1e-3 * L.B * L.s * L.s); /* the rolling mode is there */
}

static void test_pair_counter_rotation(void **state)
{
    (void)state;
    const double a = 0.5, h = 0.01, W = 0.4;
    /* w_j = -w_i: the surfaces move together (s = 0), G = w_j - w_i; torques +-C G, no force */
    pair_state v0 = {{{0, 0, W}, {0, 0, -W}}}, v1;
    double f[2][3];
    pair_law L = check_mode("counter-rotation", a, a, h, 0.3, &v0, f, &v1);
    const double Cx = 4.0 * M_SQRT2 * M_PI * 0.0625 * sqrt(0.25 / h);
    TS_ASSERT_CLOSE(L.C, Cx, 1e-12 * Cx);
    TS_ASSERT_CLOSE(L.s, 0.0, 1e-12);
    TS_ASSERT_CLOSE(L.G, v1.u[1][2] - v1.u[0][2], 1e-12);
    TS_ASSERT_CLOSE(f[0][2], Cx * L.G, 1e-8 * fabs(Cx * L.G));
    TS_ASSERT_CLOSE(f[1][2], -Cx * L.G, 1e-8 * fabs(Cx * L.G));
    for (int k = 0; k < 2; k++)
        for (int c = 0; c < 2; c++) TS_ASSERT_CLOSE(f[k][c], 0.0, 1e-9 * fabs(Cx * L.G));
    assert_true(f[0][2] < 0 && f[1][2] > 0); /* it opposes the counter-rotation */
}

static void test_pair_co_rotation(void **state)
{
    (void)state;
    const double a = 0.5, h = 0.01, W = 0.4;
    /* w_i = w_j: G = 0, pure slip s = 2 a w: F_i = -B s t, T_i = T_j = -a B s */
    pair_state v0 = {{{0, 0, W}, {0, 0, W}}}, v1;
    double f[2][3];
    pair_law L = check_mode("co-rotation", a, a, h, 1.1, &v0, f, &v1);
    TS_ASSERT_CLOSE(L.G, 0.0, 1e-12);
    const double nx = cos(1.1), ny = sin(1.1);
    TS_ASSERT_CLOSE(f[0][0], L.B * L.s * ny, 1e-7 * L.B * fabs(L.s));
    TS_ASSERT_CLOSE(f[0][1], -L.B * L.s * nx, 1e-7 * L.B * fabs(L.s));
    TS_ASSERT_CLOSE(f[0][2], -a * L.B * L.s, 1e-8 * L.B * fabs(L.s));
    TS_ASSERT_CLOSE(f[1][2], -a * L.B * L.s, 1e-8 * L.B * fabs(L.s));
}

static void test_pair_plane_limit(void **state)
{
    (void)state;
    /* a_j = 1e6: a plane (it barely moves).  Jeffrey and Onishi (1981): a cylinder translating
     * along a plane feels 2 sqrt(2) pi (a/h)^1/2 U and no torque; rotating, no force and the
     * torque 2 sqrt(2) pi a^2 (a/h)^1/2 w (translation and rotation decouple at this order) */
    const double a = 0.5, aj = 1e6, h = 0.01;
    const double Kt = 2.0 * M_SQRT2 * M_PI * sqrt(a / h), Kr = Kt * a * a;
    pair_state v0 = {{{0, 0.3, 0}, {0, 0, 0}}}, v1;
    double f[2][3];
    check_mode_of("plane, translation", a, aj, h, 0.0, &v0, f, &v1, 1); /* the plane's own load: see check_mode_of */
    const double U = v1.u[0][1] - v1.u[1][1];
    TS_ASSERT_CLOSE(f[0][1] / (-Kt * U), 1.0, 1e-5);
    TS_ASSERT_CLOSE(f[0][2], 0.0, 1e-5 * Kt * fabs(U) * a);
    pair_state v2 = {{{0, 0, 0.4}, {0, 0, 0}}};
    check_mode_of("plane, rotation", a, aj, h, 0.0, &v2, f, &v1, 1);
    const double w = v1.u[0][2];
    TS_ASSERT_CLOSE(f[0][2] / (-Kr * w), 1.0, 1e-5);
    TS_ASSERT_CLOSE(f[0][1], 0.0, 1e-5 * Kt * fabs(w) * a);
    TS_ASSERT_CLOSE(f[0][0], 0.0, 1e-5 * Kt * fabs(w) * a);
}

static void test_pair_power(void **state)
{
    (void)state;
    /* a general oblique pair of unequal discs: the loads' power at the solved velocities is
     * -(A v_n^2 + B s^2 + C G^2) <= 0, and the force pair conserves momentum */
    pair_state v0 = {{{0.3, -0.2, 0.7}, {-0.1, 0.25, -0.4}}}, v1;
    double f[2][3];
    pair_law L = check_mode("general", 0.55, 0.35, 0.015, 2.3, &v0, f, &v1);
    double P = 0;
    for (int k = 0; k < 2; k++)
        for (int c = 0; c < 3; c++) P += f[k][c] * v1.u[k][c];
    const double D = L.A * L.vn * L.vn + L.B * L.s * L.s + L.C * L.G * L.G;
    fprintf(stderr, "power %.12g, -(A vn^2 + B s^2 + C G^2) = %.12g\n", P, -D);
    TS_ASSERT_CLOSE(P, -D, 1e-8 * D);
    assert_true(P < 0);
    TS_ASSERT_CLOSE(f[0][0] + f[1][0], 0.0, 1e-9 * L.A);
    TS_ASSERT_CLOSE(f[0][1] + f[1][1], 0.0, 1e-9 * L.A);
}

/* One step of disc 0 with two lubricated partners (discs 1, 2) and n_far more list entries
 * out of reach (ghosts far away) before them; returns the owned velocities (3 discs x 3). */
static void long_list_step(int n_far, double out[9])
{
    enum { N_FAR_MAX = 80 };
    disc_arrays d;
    discs_init(&d);
    /* the far ghosts have the smaller ids, so disc 0's pairs are its list's last entries */
    int k = ts_push_disc(&d, 0, 10.0, 5.0, 0.5, 0, 0);
    k = ts_push_disc(&d, k, 11.03, 5.1, 0.45, 100, 0); /* gap ~0.09 */
    k = ts_push_disc(&d, k, 9.6, 6.02, 0.55, 101, 0);  /* gap ~0.05 */
    for (int q = 0; q < n_far; q++) k = ts_push_disc(&d, k, 40.0 + 2.0 * q, 5.0, 0.5, 1 + q, 0);
    d.n_owned = 3;
    d.n_ghost = n_far;
    d.fx[1] = -0.3, d.fy[1] = 0.2, d.fx[2] = 0.25, d.fy[2] = -0.4, d.tq[0] = 0.05;
    int start[4], idx[2 + N_FAR_MAX + 2];
    int e = 0;
    start[0] = e;
    for (int q = 0; q < n_far; q++) idx[e++] = 3 + q;
    idx[e++] = 1, idx[e++] = 2;
    start[1] = e, idx[e++] = 0;
    start[2] = e, idx[e++] = 0;
    start[3] = e;
    neighbor_list nl = {.n_owned = 3, .start = start, .idx = idx};
    neighbor_build_pairs(&nl, k);
    lub_workspace w;
    memset(&w, 0, sizeof w);
    lub_params lp = pair_params(1e-3, 1e-2);
    lp.zeta = 39.27;
    lub_result res;
    integrate_lubrication(&d, &nl, &lp, &w, NULL, &res);
    assert_true(res.converged);
    assert_int_equal(res.n_pairs, 4); /* (0, 1) and (0, 2), from both sides */
    for (int i = 0; i < 3; i++) out[3 * i] = d.vx[i], out[3 * i + 1] = d.vy[i], out[3 * i + 2] = d.w[i];
    neighbor_release_pairs(&nl);
    lub_workspace_free(&w);
    discs_free(&d);
}

static void test_long_list(void **state)
{
    (void)state;
    /* a disc whose pairs come after 70 list entries out of reach: the same pairs and the same
     * bits as with the short list */
    double short_list[9], long_list[9];
    long_list_step(0, short_list);
    long_list_step(70, long_list);
    for (int q = 0; q < 9; q++) assert_memory_equal(&short_list[q], &long_list[q], sizeof(double));
    assert_true(short_list[3] != 0.0 && short_list[7] != 0.0); /* the pairs moved the discs */
}

/* A zigzag chain of NC unequal discs at gaps 0.002 .. 0.02 (pairs far stiffer than the inertia;
 * the zigzag keeps every other disc beyond h_max),
 * pushed by forces and torques from velocities v0, solved once to the velocity tolerance tol;
 * the velocities come back in u (3 per disc: u_x, u_y and the surface velocity a w), the CG
 * iterations in *its. */
enum { NC = 24 };
static void chain_solve(double tol, double u[3 * NC], int *its)
{
    disc_arrays d;
    discs_init(&d);
    const double gaps[5] = {0.002, 0.01, 0.004, 0.02, 0.003};
    double rad[NC], x = 10.0, y = 5.0;
    int k = 0;
    for (int i = 0; i < NC; i++) rad[i] = 0.42 + 0.16 * fmod(0.618034 * i, 1.0);
    for (int i = 0; i < NC; i++) {
        if (i > 0) {
            const double r = rad[i - 1] + rad[i] + gaps[i % 5], th = (i % 2 ? 0.35 : -0.3);
            x += r * cos(th), y += r * sin(th);
        }
        k = ts_push_disc(&d, k, x, y, rad[i], i, 0);
        d.fx[i] = 0.3 * cos(1.7 * i), d.fy[i] = 0.2 * sin(2.3 * i + 1), d.tq[i] = 0.05 * cos(i);
        d.vx[i] = 0.1 * sin(i), d.vy[i] = -0.05 * i, d.w[i] = 0.2 * cos(3.0 * i);
    }
    d.n_owned = NC;
    int start[NC + 1], idx[NC * (NC - 1)], e = 0;
    for (int i = 0; i < NC; i++) {
        start[i] = e;
        for (int j = 0; j < NC; j++)
            if (j != i) idx[e++] = j;
    }
    start[NC] = e;
    neighbor_list nl = {.n_owned = NC, .start = start, .idx = idx};
    neighbor_build_pairs(&nl, k);
    lub_workspace w;
    memset(&w, 0, sizeof w);
    /* inertia and drag far below 1 (the bound's D_min ~ 0.01: with D_min left out of the stop,
     * the solve at 1e-3 ends with an error of 1.2e-3 and the test fails), the pairs 10^3 .. 10^5
     * times stiffer */
    lub_params lp = pair_params(1e-2, 1e-3);
    lp.zeta = 0.01;
    lp.zeta_r_coeff = 0.01;
    lp.tol = tol;
    lp.max_iter = 1000;
    lub_result res;
    integrate_lubrication(&d, &nl, &lp, &w, NULL, &res);
    assert_true(res.converged);
    assert_int_equal(res.n_pairs, 2 * (NC - 1));
    *its = res.iterations;
    for (int i = 0; i < NC; i++) u[3 * i] = d.vx[i], u[3 * i + 1] = d.vy[i], u[3 * i + 2] = rad[i] * d.w[i];
    neighbor_release_pairs(&nl);
    lub_workspace_free(&w);
    discs_free(&d);
}

static void test_stop_bounds_velocity_error(void **state)
{
    (void)state;
    /* the solve stops on a bound of the root mean square velocity error (docs/lubrication.md,
     * "Solver"): against a solve converged to round-off, the error of a loose solve is below its
     * tolerance, and the loose solve did stop before converging */
    double ref[3 * NC], u[3 * NC];
    int its_ref, its;
    chain_solve(1e-13, ref, &its_ref);
    for (double tol = 1e-2; tol >= 1e-6; tol /= 10) {
        chain_solve(tol, u, &its);
        double e2 = 0;
        for (int q = 0; q < 3 * NC; q++) e2 += (u[q] - ref[q]) * (u[q] - ref[q]);
        const double rms = sqrt(e2 / (3 * NC));
        fprintf(stderr, "tol %.0e: %d CG iterations (%d to round-off), rms velocity error %.3g\n", tol, its,
                its_ref, rms);
        assert_true(rms <= tol);
        assert_true(its < its_ref);
        assert_true(rms > 0);
    }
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
 * a sign error in that known part (fixed 2026-12-13) breaks the balance.
 * A wall disc of another radius (aj != a) brings in the rolling mode (the
 * wall disc a disc of radius aj without spin). */
static void wall_balance(double aj)
{
    const double a = 0.5, h = 0.02, dt = 1e-3, rho = 1e-2, zeta_w = 40.0;
    disc_arrays d;
    discs_init(&d);
    const double c = (a + aj + h) / M_SQRT2; /* centres along the diagonal */
    ts_push_disc(&d, 0, 10.0 + c, 5.0 + c, a, 0, 0); /* the flowing disc */
    ts_push_disc(&d, 1, 10.0, 5.0, aj, 1, 0);        /* a bottom-wall disc */
    d.n_owned = 1;
    d.n_wall = 1;
    d.vx[0] = 0.2;
    d.vy[0] = -0.1;
    int start[2] = {0, 1}, idx[1] = {1};
    neighbor_list nl = {.n_owned = 1, .start = start, .idx = idx};
    neighbor_build_pairs(&nl, 1); /* local 1 is the wall disc */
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
    double A, B, C;
    assert_true(h > lp.hmin && h < lp.hmax); /* lubricated, unregularised */
    lub_resistances(h, 0.5 * (1.0 / a + 1.0 / aj), &A, &B, &C);
    const double R = a * aj / (a + aj);
    TS_ASSERT_CLOSE(B, M_SQRT2 * M_PI * sqrt(R / h), 1e-12 * B);
    TS_ASSERT_CLOSE(C, 4.0 * M_SQRT2 * M_PI * R * R * sqrt(R / h), 1e-12 * C);
    /* n from i (the disc) to j (the wall disc) points down-left; t = (-n_y, n_x) */
    const double n_x = -M_SQRT1_2, n_y = -M_SQRT1_2, t_x = -n_y, t_y = n_x;
    const double V = res.wall_vy[0];
    const double ex = d.vx[0] - lp.wall_vx[0], ey = d.vy[0] - V; /* u_i - u_j */
    const double vn = -(ex * n_x + ey * n_y);                      /* (u_j - u_i).n */
    const double ut = ex * t_x + ey * t_y, sl = ut + a * d.w[0];    /* w_j = 0 */
    const double G = 0.5 * (ut * (1.0 / a - 1.0 / aj) - a * d.w[0] / R);
    const double ft = B * sl + 0.5 * C * (1.0 / a - 1.0 / aj) * G;
    const double fi_y = A * vn * n_y - ft * t_y; /* lubrication force on the disc */
    fprintf(stderr, "wall balance: zeta_w V %.10g, F_lub,wall + rhs %.10g, wall_force %.10g\n",
            zeta_w * V, -fi_y + lp.wall_rhs[0], fixed_to_double(res.wall_force[1]));
    /* CG to 1e-12 of the preconditioned residual: 1e-8 of the terms (A ~ 1e2) */
    TS_ASSERT_CLOSE(zeta_w * V, -fi_y + lp.wall_rhs[0], 1e-8 * (A + zeta_w));
    TS_ASSERT_CLOSE(fixed_to_double(res.wall_force[1]), -fi_y, 1e-8 * A);
    assert_true(fabs(V) > 1e-3); /* the known x-velocity does push the wall */
    /* and the disc's own equations, with the wall disc's known x-velocity on the right:
     * m (u^1 - u^0)/dt = F_lub - zeta u^1 (no flow), I w^1/dt = T_lub (no rotational drag) */
    const double fi_x = A * vn * n_x - ft * t_x;
    const double Ti = -a * B * sl + C * G * a / (2.0 * R);
    const double m = rho * M_PI * a * a, I = 0.5 * m * a * a, tol = 1e-8 * (A + lp.zeta + m / dt);
    TS_ASSERT_CLOSE(m * (d.vx[0] - 0.2) / dt, fi_x - lp.zeta * d.vx[0], tol);
    TS_ASSERT_CLOSE(m * (d.vy[0] + 0.1) / dt, fi_y - lp.zeta * d.vy[0], tol);
    TS_ASSERT_CLOSE(I * d.w[0] / dt, Ti, tol * a);
    TS_ASSERT_CLOSE(fixed_to_double(res.wall_force[0]), -fi_x, 1e-8 * A);
    assert_true(fabs(d.w[0]) > 1e-3); /* the sliding wall spins the disc */
    discs_free(&d);
    lub_workspace_free(&w);
    neighbor_release_pairs(&nl);
}

static void test_wall_balance_oblique(void **state)
{
    (void)state;
    wall_balance(0.5);
    wall_balance(0.4);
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

/* The limit St -> 0 with the lubrication cut off (h_max 1e-9 d: no pair is ever that close
 * without touching): scheme 2 is then inertia + drag, and must tend to scheme 1 (overdamped).
 * Both start from the same packing (the preparation is scheme 1's in both) and shear for
 * n_steps; the largest distance between a disc's two positions is the lag of the velocity
 * relaxation, O(m / zeta) = O(St): it must fall 10-fold per decade of St (measured order
 * within 0.8..1.2) and be, at the smallest St, far below the distance each disc moved.  500
 * steps: over 4000 the packing rearranges and the difference of the two trajectories is no
 * longer linear in St (order 0.39 between 1e-2 and 1e-3, docs/lubrication.md). */
static double distance_to_overdamped(double St, long n_steps, double *moved)
{
    simulation s[2];
    for (int k = 0; k < 2; k++) {
        sc_config c = ts_default_config();
        c.n_discs = 50;
        c.length_x = 6;
        c.mode = SHEAR_STEADY;
        c.J = 1e-2;
        c.phi_start = 0.78;
        c.lub_hmin = 1e-10;
        c.lub_hmax = 1e-9;
        c.lub_tol = 1e-12;
        c.stokes = St;
        c.scheme = k ? SCHEME_LUBRICATION : SCHEME_OVERDAMPED;
        assert_int_equal(sim_create(&s[k], &c), 0);
    }
    assert_int_equal(s[0].d.n_owned, s[1].d.n_owned);
    const int n = s[0].d.n_owned;
    double *x0 = calloc((size_t)n, sizeof(double)), *y0 = calloc((size_t)n, sizeof(double));
    for (int i = 0; i < n; i++) {
        assert_true(s[0].d.gid[i] >= 0 && s[0].d.gid[i] < n);
        x0[s[0].d.gid[i]] = s[0].d.x[i];
        y0[s[0].d.gid[i]] = s[0].d.y[i];
    }
    for (int i = 0; i < n; i++) { /* the same packing to start from */
        assert_true(x0[s[1].d.gid[i]] == s[1].d.x[i]);
        assert_true(y0[s[1].d.gid[i]] == s[1].d.y[i]);
    }
    for (long t = 0; t < n_steps; t++)
        for (int k = 0; k < 2; k++) {
            step_controls ctl = {.gdot = s[k].sched.gdot0, .walls_follow_pressure = 1, .friction = 1};
            if (sim_step(&s[k], &ctl)) fail_msg("St %g, step %ld: %s", St, t, s[k].fault_text);
        }
    double *x1 = calloc((size_t)n, sizeof(double)), *y1 = calloc((size_t)n, sizeof(double));
    for (int i = 0; i < n; i++) {
        x1[s[0].d.gid[i]] = s[0].d.x[i];
        y1[s[0].d.gid[i]] = s[0].d.y[i];
    }
    double dmax = 0;
    *moved = 0;
    for (int i = 0; i < n; i++) {
        const int64_t g = s[1].d.gid[i];
        const double dd = hypot(s[1].d.x[i] - x1[g], s[1].d.y[i] - y1[g]);
        const double mv = hypot(x1[g] - x0[g], y1[g] - y0[g]);
        if (dd > dmax) dmax = dd;
        if (mv > *moved) *moved = mv;
    }
    free(x0), free(y0), free(x1), free(y1);
    sim_free(&s[0]);
    sim_free(&s[1]);
    return dmax;
}

static void test_small_stokes_limit(void **state)
{
    (void)state;
    const double St[4] = {1e-2, 1e-3, 1e-4, 1e-5};
    double D[4], moved = 0;
    for (int k = 0; k < 4; k++) {
        D[k] = distance_to_overdamped(St[k], 500, &moved);
        fprintf(stderr, "St %g: largest distance to scheme 1 after 500 steps %.4g d (discs moved up to %.4g d)\n",
                St[k], D[k], moved);
    }
    for (int k = 0; k < 3; k++) {
        const double order = log10(D[k] / D[k + 1]);
        fprintf(stderr, "order between St %g and %g: %.3f\n", St[k], St[k + 1], order);
        assert_true(order > 0.8 && order < 1.2);
    }
    assert_true(D[3] < 1e-3 * moved);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_disc_approach),
        cmocka_unit_test(test_pair_squeeze),
        cmocka_unit_test(test_pair_shear),
        cmocka_unit_test(test_pair_counter_rotation),
        cmocka_unit_test(test_pair_co_rotation),
        cmocka_unit_test(test_pair_plane_limit),
        cmocka_unit_test(test_pair_power),
        cmocka_unit_test(test_long_list),
        cmocka_unit_test(test_stop_bounds_velocity_error),
        cmocka_unit_test(test_wall_balance_oblique),
        cmocka_unit_test(test_hard_inertial_fast),
        cmocka_unit_test(test_hard_jammed),
        cmocka_unit_test(test_hard_stiff_lubrication),
        cmocka_unit_test(test_hard_jammed_light),
        cmocka_unit_test(test_small_stokes_limit),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc;
}
