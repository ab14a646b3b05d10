/* test_contact.c: the contact law of MODEL.md "Contacts", pair by pair and
 * summed over neighbour lists. */
#include "test_support.h"

/* Hand-computed geometry (numbers chosen so the arithmetic is short):
 * a_i = 0.5, a_j = 0.45, centre distance 0.9 along n = (0.6, 0.8), so
 * delta = 0.05, t = (-0.8, 0.6); k_n = 1000, k_t = 500, mu_p = 0.4, dt = 0.01;
 * u_i = (0.3, -0.2), w_i = 0.7, u_j = (-0.1, 0.4), w_j = -0.2:
 * v_t = (0.4, -0.6).t + 0.5*0.7 + 0.45*(-0.2) = -0.68 + 0.26 = -0.42.
 * Every expected value below follows from a handful of roundings of numbers
 * of order 1..50, so 1e-12 relative is ~1e3 ulps of slack, while any wrong
 * sign, factor or term would miss by O(1). */
#define AI 0.5
#define AJ 0.45
#define DX (0.9 * 0.6)
#define DY (0.9 * 0.8)
#define HAND_TOL(v) (1e-12 * (fabs((double)(v)) + 1.0))

static contact_params hand_params(void)
{
    contact_params p = {.kn = 1000, .kt = 500, .mu_p = 0.4, .dt = 0.01, .length_x = 100,
                        .friction = 1, .first_wall_gid = INT64_MAX, .first_top_gid = INT64_MAX,
                        .max_overlap = 1};
    return p;
}

static void test_normal_force_hand(void **state)
{
    (void)state;
    contact_params p = hand_params();
    pair_force pf;
    /* frictionless (xi == NULL): only -k_n delta n on i, even with velocities */
    assert_int_equal(contact_pair(&p, DX, DY, AI, AJ, 0.3, -0.2, 0.7, -0.1, 0.4, -0.2, NULL, &pf), 1);
    TS_ASSERT_CLOSE(pf.delta, 0.05, HAND_TOL(0.05));
    TS_ASSERT_CLOSE(pf.nx, 0.6, HAND_TOL(0.6));
    TS_ASSERT_CLOSE(pf.ny, 0.8, HAND_TOL(0.8));
    TS_ASSERT_CLOSE(pf.fn, 50.0, HAND_TOL(50));
    TS_ASSERT_CLOSE(pf.fx, -30.0, HAND_TOL(30));
    TS_ASSERT_CLOSE(pf.fy, -40.0, HAND_TOL(40));
    /* no tangential part at all: exactly zero */
    assert_true(pf.ft == 0.0);
    assert_true(pf.torque_i == 0.0 && pf.torque_j == 0.0);
    assert_int_equal(pf.sliding, 0);
    /* magnitude k_n delta, repulsive (force on i points from j to i) */
    TS_ASSERT_CLOSE(hypot(pf.fx, pf.fy), p.kn * pf.delta, HAND_TOL(50));
    assert_true(pf.fx * DX + pf.fy * DY < 0);
}

static void test_tangential_spring_hand(void **state)
{
    (void)state;
    contact_params p = hand_params();
    pair_force pf;
    double xi = 0.002; /* existing spring: xi -> 0.002 - 0.42 * 0.01 = -0.0022 */
    assert_int_equal(contact_pair(&p, DX, DY, AI, AJ, 0.3, -0.2, 0.7, -0.1, 0.4, -0.2, &xi, &pf), 1);
    TS_ASSERT_CLOSE(xi, -0.0022, 1e-15);
    assert_int_equal(pf.sliding, 0); /* cap mu_p k_n delta / k_t = 0.04 > 0.0022 */
    TS_ASSERT_CLOSE(pf.ft, 1.1, HAND_TOL(1.1));                   /* -k_t xi */
    TS_ASSERT_CLOSE(pf.fx, -30.0 + 1.1 * -0.8, HAND_TOL(31));     /* -k_n delta n + ft t */
    TS_ASSERT_CLOSE(pf.fy, -40.0 + 1.1 * 0.6, HAND_TOL(40));
    TS_ASSERT_CLOSE(pf.torque_i, 0.55, HAND_TOL(0.55));           /* -a_i k_t xi */
    TS_ASSERT_CLOSE(pf.torque_j, 0.495, HAND_TOL(0.495));         /* -a_j k_t xi */

    /* a fresh spring from rest is xi = v_t dt; pure rotation of i alone:
     * v_t = a_i w_i, so w_i > 0 (counter-clockwise) gives xi > 0 and a
     * negative (restoring) torque on i */
    xi = 0;
    contact_pair(&p, DX, DY, AI, AJ, 0, 0, 2.0, 0, 0, 0, &xi, &pf);
    TS_ASSERT_CLOSE(xi, AI * 2.0 * 0.01, 1e-15);
    assert_true(pf.torque_i < 0 && pf.torque_j < 0);
    /* pure translation along t: v_t = (u_i - u_j).t */
    xi = 0;
    contact_pair(&p, DX, DY, AI, AJ, -0.8, 0.6, 0, 0, 0, 0, &xi, &pf);
    TS_ASSERT_CLOSE(xi, 1.0 * 0.01, 1e-15);
}

static void test_coulomb_cap_hand(void **state)
{
    (void)state;
    contact_params p = hand_params();
    pair_force pf;
    const double cap = 0.4 * 1000 * 0.05 / 500; /* 0.04 */
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        /* xi = +-0.05 + v_t dt -> +0.0458 / -0.0542: beyond the cap, sign kept */
        double xi = sgn * 0.05;
        contact_pair(&p, DX, DY, AI, AJ, 0.3, -0.2, 0.7, -0.1, 0.4, -0.2, &xi, &pf);
        assert_int_equal(pf.sliding, 1);
        TS_ASSERT_CLOSE(xi, sgn * cap, 1e-15);
        TS_ASSERT_CLOSE(fabs(pf.ft), p.mu_p * pf.fn, HAND_TOL(20)); /* k_t |xi| = mu_p k_n delta */
        TS_ASSERT_CLOSE(pf.ft, -sgn * 20.0, HAND_TOL(20));
        TS_ASSERT_CLOSE(pf.torque_i, -AI * p.kt * xi, HAND_TOL(10));
        TS_ASSERT_CLOSE(pf.torque_j, -AJ * p.kt * xi, HAND_TOL(10));
    }
    /* just inside the cap: not sliding */
    double xi = 0.039 + 0.0042;
    contact_pair(&p, DX, DY, AI, AJ, 0.3, -0.2, 0.7, -0.1, 0.4, -0.2, &xi, &pf);
    assert_int_equal(pf.sliding, 0);
    TS_ASSERT_CLOSE(xi, 0.039, 1e-15);
    /* mu_p = 0 with a spring pointer still caps at zero */
    p.mu_p = 0;
    xi = 0.01;
    contact_pair(&p, DX, DY, AI, AJ, 0.3, -0.2, 0.7, -0.1, 0.4, -0.2, &xi, &pf);
    assert_true(xi == 0.0 && pf.ft == 0.0);
}

static void test_apart_and_touching(void **state)
{
    (void)state;
    contact_params p = hand_params();
    pair_force pf;
    double xi = 0.01;
    /* apart: no contact, the spring is deleted */
    assert_int_equal(contact_pair(&p, 0.96, 0, AI, AJ, 1, 0, 0, 0, 0, 0, &xi, &pf), 0);
    assert_true(xi == 0.0);
    /* exactly touching (0.5 + 0.25 = 0.75, all exact): delta = 0, no contact */
    xi = 0.01;
    assert_int_equal(contact_pair(&p, 0.0, 0.75, 0.5, 0.25, 0, 0, 0, 0, 0, 0, &xi, &pf), 0);
    assert_true(xi == 0.0);
    assert_int_equal(contact_pair(&p, 0.0, 0.75, 0.5, 0.25, 0, 0, 0, 0, 0, 0, NULL, &pf), 0);
}

/* Newton's third law: the pair seen from j (dx, dy negated, the discs
 * swapped) gives exactly the opposite force, the same spring and the
 * torques swapped -- bitwise, since the ranks that own i and j must agree. */
static void test_newton_third_law_bitwise(void **state)
{
    (void)state;
    contact_params p = hand_params();
    ts_rng r = {42};
    int n_contacts = 0, n_sliding = 0;
    for (int k = 0; k < 20000; k++) {
        double ai = ts_range(&r, 0.4, 0.6), aj = ts_range(&r, 0.4, 0.6);
        double ang = ts_range(&r, 0, 2 * M_PI), dist = ts_range(&r, 0.7, 1.25);
        double dx = dist * cos(ang), dy = dist * sin(ang);
        double v[6];
        for (int q = 0; q < 6; q++) v[q] = ts_range(&r, -3, 3);
        double xi0 = ts_range(&r, -0.05, 0.05);
        double xi_i = xi0, xi_j = xi0;
        pair_force a, b;
        int ca = contact_pair(&p, dx, dy, ai, aj, v[0], v[1], v[2], v[3], v[4], v[5], &xi_i, &a);
        int cb = contact_pair(&p, -dx, -dy, aj, ai, v[3], v[4], v[5], v[0], v[1], v[2], &xi_j, &b);
        assert_int_equal(ca, cb);
        assert_true(xi_i == xi_j);
        if (!ca) continue;
        n_contacts++;
        n_sliding += a.sliding;
        assert_int_equal(a.sliding, b.sliding);
        assert_true(b.fx == -a.fx);
        assert_true(b.fy == -a.fy);
        assert_true(b.torque_i == a.torque_j);
        assert_true(b.torque_j == a.torque_i);
        assert_true(a.fn > 0 && a.fn == b.fn);
        /* repulsive: normal component of the force on i points away from j */
        assert_true(a.fx * a.nx + a.fy * a.ny < 0);
        /* the Coulomb cap always holds */
        assert_true(fabs(a.ft) <= p.mu_p * a.fn * (1 + 1e-14));
    }
    /* the sample covers contacts, sliding and sticking ones */
    assert_true(n_contacts > 5000);
    assert_true(n_sliding > 100 && n_sliding < n_contacts - 100);
}

/* A dense random polydisperse packing, periodic in x, with both walls: the
 * neighbour-list sum equals the O(N^2) reference (fresh springs), and the
 * wall forces balance the net force on the flowing discs. */
static void check_lists_vs_brute(int friction)
{
    sc_config c = ts_default_config();
    c.length_x = 16;
    c.skin = 0.15; /* enough listed pairs out of contact and across the boundary among these random discs */
    if (!friction) c.mu_p = 0;
    const double L = c.length_x, halo = config_halo_width(&c), H = 10;
    const int n = 200; /* 200 discs of mean area ~0.8 in 16 x 10: phi ~ 1, many contacts */
    disc_arrays d;
    ts_random_discs(&d, n, L, 0.3, H - 0.3, c.polydispersity, 1.0, 7 + (uint64_t)friction);
    const double yw[2] = {0.0, H};
    const int n_wall = 16;
    ts_add_ghosts_and_walls(&d, L, halo, n_wall, yw, n);
    contact_params p = ts_contact_params(&c, 1e-3);
    p.first_wall_gid = n;
    p.first_top_gid = n + n_wall;
    p.max_overlap = 2.0;

    neighbor_list nl;
    neighbor_init(&nl, friction);
    neighbor_grid g = {.length_x = L, .x_lo = -halo, .x_hi = L + halo, .y_lo = -halo,
                       .y_hi = H + halo, .cell_size = halo, .skin = c.skin};
    neighbor_build(&nl, &d, &g, NULL); /* no history: every spring starts at 0 */
    contact_result res;
    contact_forces(&d, &nl, &p, NULL, &res);

    double *fx = malloc((size_t)n * sizeof *fx), *fy = malloc((size_t)n * sizeof *fy);
    double *tq = malloc((size_t)n * sizeof *tq);
    contact_forces_brute_force(&d, &p, fx, fy, tq);

    /* Tolerance 1e-12 relative to the disc's force scale (sum of |terms| ~
     * k_n delta ~ 1e3..1e4): the two sums add the same ~6 terms in another
     * order, a few ulps each; a missed or doubled partner would be off by a
     * whole term.  Cross-boundary pairs are counted to show they occur. */
    int n_cross = 0;
    double sum_fx = 0, sum_fy = 0, scale = 0;
    for (int i = 0; i < n; i++) {
        double s_f = 1.0, s_t = 1.0;
        for (int k = nl.start[i]; k < nl.start[i + 1]; k++) {
            int j = nl.idx[k];
            double dx = periodic_dx(d.x[j] - d.x[i], L), dy = d.y[j] - d.y[i];
            double rs = d.rad[i] + d.rad[j];
            if (dx * dx + dy * dy < rs * rs) {
                double delta = rs - sqrt(dx * dx + dy * dy);
                s_f += p.kn * delta * (1 + p.mu_p);
                s_t += d.rad[i] * p.kn * delta * p.mu_p;
                if (fabs(d.x[j] - d.x[i]) > L / 2) n_cross++;
            }
        }
        TS_ASSERT_CLOSE(d.fx[i], fx[i], 1e-12 * s_f);
        TS_ASSERT_CLOSE(d.fy[i], fy[i], 1e-12 * s_f);
        TS_ASSERT_CLOSE(d.tq[i], tq[i], 1e-12 * s_t);
        if (!friction) assert_true(d.tq[i] == 0.0);
        sum_fx += d.fx[i];
        sum_fy += d.fy[i];
        scale += s_f;
    }
    assert_true(n_cross > 0);
    assert_int_equal(res.n_faults, 0);
    assert_int_equal(res.overflow, 0);
    /* Newton's third law overall: pair forces between flowing discs cancel,
     * so the force on the walls is minus the net force on the discs.  Each
     * wall term is rounded to 2^-32 in fixed point (~100 terms: 3e-8) on top
     * of the double rounding (1e-12 of the force scale). */
    double wall_fx = fixed_to_double(res.wall_force[0]) + fixed_to_double(res.wall_force[2]);
    double wall_fy = fixed_to_double(res.wall_force[1]) + fixed_to_double(res.wall_force[3]);
    TS_ASSERT_CLOSE(sum_fx + wall_fx, 0.0, 1e-12 * scale + 1e-7);
    TS_ASSERT_CLOSE(sum_fy + wall_fy, 0.0, 1e-12 * scale + 1e-7);
    /* the walls are pushed outwards */
    assert_true(fixed_to_double(res.wall_force[1]) < 0 && fixed_to_double(res.wall_force[3]) > 0);

    free(fx); free(fy); free(tq);
    neighbor_free(&nl);
    discs_free(&d);
}

static void test_lists_equal_brute_force_friction(void **state)
{
    (void)state;
    check_lists_vs_brute(1);
}

static void test_lists_equal_brute_force_frictionless(void **state)
{
    (void)state;
    check_lists_vs_brute(0);
}

/* The stepping kernel (no sample) and the sampling loop compute the same
 * forces, torques, springs, wall sums, largest overlap and faults, bit for
 * bit: they are two codings of one force law, and which one runs depends
 * only on whether the step samples.  Random velocities and springs (some
 * beyond the Coulomb cap, some on pairs out of contact) exercise every
 * branch of the scalar loop; max_overlap is set so that some contacts fault. */
static void check_stepping_equals_sampling(int friction)
{
    sc_config c = ts_default_config();
    c.length_x = 16;
    c.skin = 0.15; /* enough listed pairs out of contact and across the boundary among these random discs */
    if (!friction) c.mu_p = 0;
    const double L = c.length_x, halo = config_halo_width(&c), H = 10;
    const int n = 200, n_wall = 16;
    disc_arrays d;
    ts_random_discs(&d, n, L, 0.3, H - 0.3, c.polydispersity, 1.0, 11 + (uint64_t)friction);
    const double yw[2] = {0.0, H};
    ts_add_ghosts_and_walls(&d, L, halo, n_wall, yw, n);
    ts_rng rng = {5};
    for (int i = 0; i < discs_n_local(&d); i++) {
        d.vx[i] = ts_uniform(&rng) - 0.5;
        d.vy[i] = ts_uniform(&rng) - 0.5;
        d.w[i] = ts_uniform(&rng) - 0.5;
    }
    contact_params p = ts_contact_params(&c, 1e-3);
    p.first_wall_gid = n;
    p.first_top_gid = n + n_wall;
    p.max_overlap = 0.2;
    neighbor_list nl;
    neighbor_init(&nl, friction);
    neighbor_grid g = {.length_x = L, .x_lo = -halo, .x_hi = L + halo, .y_lo = -halo,
                       .y_hi = H + halo, .cell_size = halo, .skin = c.skin};
    neighbor_build(&nl, &d, &g, NULL);
    const int n_entries = nl.start[n];
    double *xi0 = NULL;
    if (friction) {
        xi0 = malloc((size_t)n_entries * sizeof *xi0);
        for (int k = 0; k < n_entries; k++) nl.xi[k] = 0.1 * (ts_uniform(&rng) - 0.5);
        /* a pair's two springs are equal in a run (both sides compute the
         * same value): the stepping kernel reads the lower index's copy */
        for (int i = 0; i < n; i++)
            for (int k = nl.start[i]; k < nl.start[i + 1]; k++) {
                const int j = nl.idx[k];
                if (j <= i || j >= n) continue;
                for (int m = nl.start[j]; m < nl.start[j + 1]; m++)
                    if (nl.idx[m] == i) nl.xi[m] = nl.xi[k];
            }
        memcpy(xi0, nl.xi, (size_t)n_entries * sizeof *xi0);
    }
    contact_result a, b;
    p.branch_free = 1; /* the stepping kernel */
    contact_forces(&d, &nl, &p, NULL, &a);
    p.branch_free = 0;
    int n_mirrored = 0, n_single = 0; /* the half list holds both kinds of pair */
    for (int q = 0; q < nl.n_pairs; q++) {
        n_mirrored += nl.pair_m[q] >= 0;
        n_single += nl.pair_m[q] < 0;
    }
    assert_true(n_mirrored > 100 && n_single > 10);
    double *f = malloc(3 * (size_t)n * sizeof *f), *xi_a = NULL;
    memcpy(f, d.fx, (size_t)n * sizeof *f);
    memcpy(f + n, d.fy, (size_t)n * sizeof *f);
    memcpy(f + 2 * n, d.tq, (size_t)n * sizeof *f);
    if (friction) {
        xi_a = malloc((size_t)n_entries * sizeof *xi_a);
        memcpy(xi_a, nl.xi, (size_t)n_entries * sizeof *xi_a);
        memcpy(nl.xi, xi0, (size_t)n_entries * sizeof *xi0);
    }
    sample_accum sample;
    sample_init(&sample, 8);
    sample_clear(&sample, 2.0, H - 2.0);
    contact_forces(&d, &nl, &p, &sample, &b);
    for (int i = 0; i < n; i++) {
        assert_memory_equal(&f[i], &d.fx[i], sizeof(double));
        assert_memory_equal(&f[n + i], &d.fy[i], sizeof(double));
        assert_memory_equal(&f[2 * n + i], &d.tq[i], sizeof(double));
    }
    int n_sliding = 0;
    for (int k = 0; friction && k < n_entries; k++) {
        assert_true(xi_a[k] == nl.xi[k]);
        n_sliding += xi0[k] != 0 && nl.xi[k] != 0 && fabs(nl.xi[k] - xi0[k]) > 0.01;
    }
    if (friction) assert_true(n_sliding > 10); /* the cap was hit */
    for (int w = 0; w < 4; w++) assert_true(a.wall_force[w] == b.wall_force[w]);
    assert_true(a.wall_force[1] != 0 && a.wall_force[3] != 0);
    assert_true(a.max_overlap == b.max_overlap);
    assert_true(a.n_contacts > 0 && a.n_contacts == b.n_contacts);
    assert_true(a.n_faults > 0 && a.n_faults == b.n_faults);
    for (int q = 0; q < CONTACT_MAX_FAULTS && q < a.n_faults; q++) {
        assert_true(a.fault_gid[q] == b.fault_gid[q] && a.fault_kind[q] == b.fault_kind[q]);
        assert_true(a.fault_value[q] == b.fault_value[q]);
    }
    sample_free(&sample);
    free(f); free(xi0); free(xi_a);
    neighbor_free(&nl);
    discs_free(&d);
}

static void test_stepping_kernel_equals_sampling_friction(void **state)
{
    (void)state;
    check_stepping_equals_sampling(1);
}

static void test_stepping_kernel_equals_sampling_frictionless(void **state)
{
    (void)state;
    check_stepping_equals_sampling(0);
}

/* The stepping step of scheme 1 in one sweep (contact_forces_and_move:
 * the half list in blocks, the pair forces in a ring, each block moved once
 * summed) against the three calls it replaces, contact_forces,
 * integrate_overdamped and the rebuild trigger's scan: the same positions,
 * velocities, springs, wall sums, contacts, overlaps and faults, bit for bit.
 * The discs are in cell order, as in a run, over enough blocks that the
 * ring is reused (n_slots < n_pairs); overlaps beyond max_overlap (named in
 * the same order), and moves beyond max_step in one of the two cases, make
 * both kinds of fault. */
static int check_fused_equals_separate(int friction, int move_faults, double length_x, double density)
{
    sc_config c = ts_default_config();
    c.length_x = length_x;
    c.skin = 0.15;
    if (!friction) c.mu_p = 0;
    const int n = 2600, n_wall = (int)length_x;
    const double L = c.length_x, halo = config_halo_width(&c), H = n / (L * density);
    disc_arrays d;
    ts_random_discs(&d, n, L, 0.3, H - 0.3, c.polydispersity, 1.0, 21 + (uint64_t)friction);
    neighbor_list nl;
    neighbor_init(&nl, friction);
    neighbor_grid g = {.length_x = L, .x_lo = -halo, .x_hi = L + halo, .y_lo = -halo,
                       .y_hi = H + halo, .cell_size = halo, .skin = c.skin};
    contact_history hist, scratch;
    history_init(&hist);
    history_init(&scratch);
    history_reserve(&hist, n, 0);
    memset(hist.start, 0, (size_t)(n + 1) * sizeof(int));
    hist.n_discs = n;
    neighbor_sort_owned(&nl, &d, &g, &hist, &scratch); /* cell order, as rebuild() leaves it */
    ts_rng rng = {7};
    for (int i = 0; i < n; i++) { /* positions at the last build: a little behind */
        d.x_build[i] = d.x[i] - 0.02 * (ts_uniform(&rng) - 0.5);
        d.y_build[i] = d.y[i] - 0.02 * (ts_uniform(&rng) - 0.5);
    }
    const double yw[2] = {0.0, H};
    ts_add_ghosts_and_walls(&d, L, halo, n_wall, yw, n);
    contact_params p = ts_contact_params(&c, 1e-3);
    p.first_wall_gid = n;
    p.first_top_gid = n + n_wall;
    p.max_overlap = 0.45;
    p.branch_free = 1;
    neighbor_build(&nl, &d, &g, NULL);
    const int n_local = discs_n_local(&d), n_entries = nl.start[n];
    if (friction) /* equal spring copies on both sides of a pair, as in a run */
        for (int i = 0; i < n; i++)
            for (int k = nl.start[i]; k < nl.start[i + 1]; k++) {
                const int j = nl.idx[k];
                nl.xi[k] = 0.05 * (ts_uniform(&rng) - 0.5);
                if (j >= i || j >= n) continue;
                for (int m = nl.start[j]; m < nl.start[j + 1]; m++)
                    if (nl.idx[m] == i) nl.xi[k] = nl.xi[m];
            }
    /* random overlapping discs: forces of order k_n d/2, moves of order 1e3 dt */
    overdamped_params op = {.dt = move_faults ? 1e-3 : 1e-5, .gdot = 0.3, .y_mid = 0.5 * H, .zeta = config_zeta(&c),
                            .zeta_r_coeff = 4.0 * M_PI / (1.0 - c.phi0), .y_min = 0, .y_max = H,
                            .max_step = move_faults ? 0.02 : 1.0};
    const double affine[5] = {0.0, 0.003, -0.001, 0.02, 0.001};
    /* the state before the step, to run it twice */
    double *saved = malloc(5 * (size_t)n_local * sizeof *saved), *xi0 = malloc(((size_t)n_entries + 1) * sizeof *xi0);
    double *fields[5] = {d.x, d.y, d.vx, d.vy, d.w};
    for (int f = 0; f < 5; f++) memcpy(saved + f * (size_t)n_local, fields[f], (size_t)n_local * sizeof *saved);
    if (friction) memcpy(xi0, nl.xi, (size_t)n_entries * sizeof *xi0);

    contact_result a, b;
    integrate_result ia;
    contact_forces(&d, &nl, &p, NULL, &a);
    integrate_overdamped(&d, &op, &ia);
    double a2, e2;
    neighbor_largest_departure(n, affine, d.x, d.y, d.x_build, d.y_build, &a2, &e2);
    if (L > 4 * halo)
        assert_true(nl.n_blocks >= 5 && nl.n_slots < nl.n_pairs); /* the ring is reused */
    else /* a strip two cells wide: a partner listed through another image in an earlier block */
        assert_true(nl.n_blocks == 1);
    double *after = malloc(5 * (size_t)n_local * sizeof *after), *xi_a = malloc(((size_t)n_entries + 1) * sizeof *xi_a);
    for (int f = 0; f < 5; f++) memcpy(after + f * (size_t)n_local, fields[f], (size_t)n_local * sizeof *after);
    if (friction) memcpy(xi_a, nl.xi, (size_t)n_entries * sizeof *xi_a);

    for (int f = 0; f < 5; f++) memcpy(fields[f], saved + f * (size_t)n_local, (size_t)n_local * sizeof *saved);
    if (friction) memcpy(nl.xi, xi0, (size_t)n_entries * sizeof *xi0);
    contact_move mv = {.op = op};
    memcpy(mv.affine, affine, sizeof affine);
    contact_forces_and_move(&d, &nl, &p, &mv, &b);
    const int width = nl.sum_width;

    for (int f = 0; f < 5; f++)
        assert_memory_equal(after + f * (size_t)n_local, fields[f], (size_t)n * sizeof *after);
    if (friction) assert_memory_equal(xi_a, nl.xi, (size_t)n_entries * sizeof *xi_a);
    assert_memory_equal(&a2, &mv.a2, sizeof a2);
    assert_memory_equal(&e2, &mv.e2, sizeof e2);
    assert_true(a2 > 0 && e2 > 0);
    for (int w = 0; w < 4; w++) assert_true(a.wall_force[w] == b.wall_force[w]);
    assert_true(a.wall_force[1] != 0 && a.wall_force[3] != 0);
    assert_true(a.max_overlap == b.max_overlap);
    assert_true(a.n_contacts > 0 && a.n_contacts == b.n_contacts);
    assert_true(a.n_faults > 2 && a.n_faults == b.n_faults); /* overlaps beyond 0.45 d */
    for (int q = 0; q < CONTACT_MAX_FAULTS && q < a.n_faults; q++) {
        assert_true(a.fault_gid[q] == b.fault_gid[q] && a.fault_kind[q] == b.fault_kind[q]);
        assert_true(a.fault_value[q] == b.fault_value[q]);
    }
    assert_int_equal(ia.n_faults, mv.result.n_faults);
    if (move_faults) {
        assert_true(ia.n_faults > 0);
        assert_true(ia.fault_gid == mv.result.fault_gid && ia.fault_kind == mv.result.fault_kind);
    } else {
        assert_int_equal(ia.n_faults, 0);
    }
    free(saved); free(xi0); free(after); free(xi_a);
    history_free(&hist);
    history_free(&scratch);
    neighbor_free(&nl);
    discs_free(&d);
    return width;
}

static void test_fused_step_equals_separate_friction(void **state)
{
    (void)state;
    check_fused_equals_separate(1, 0, 24, 1.0);
}

static void test_fused_step_equals_separate_frictionless(void **state)
{
    (void)state;
    check_fused_equals_separate(0, 0, 24, 1.0);
}

static void test_fused_step_equals_separate_move_faults(void **state)
{
    (void)state;
    check_fused_equals_separate(1, 1, 24, 1.0);
}

/* Looser packings: pass 2's table is narrower, and its loop then has a
 * constant trip count (contact.c disc_sums_w3 .. w7). */
static void test_fused_step_equals_separate_narrow_tables(void **state)
{
    (void)state;
    int seen = 0; /* the widths met, one bit each */
    for (double density = 0.35; density < 0.75; density += 0.1) seen |= 1 << check_fused_equals_separate(1, 0, 24, density);
    assert_true((seen & 0xf8) == (seen & 0xff) && __builtin_popcount(seen & 0xf8) >= 3); /* 3 of the widths 3..7 */
}

/* A strip narrower than two halos: the blocks cannot be stepped in turn
 * (neighbor.c number_pairs), and the kernel takes one block. */
static void test_fused_step_equals_separate_narrow_strip(void **state)
{
    (void)state;
    check_fused_equals_separate(1, 0, 3.0, 1.0);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normal_force_hand),
        cmocka_unit_test(test_tangential_spring_hand),
        cmocka_unit_test(test_coulomb_cap_hand),
        cmocka_unit_test(test_apart_and_touching),
        cmocka_unit_test(test_newton_third_law_bitwise),
        cmocka_unit_test(test_lists_equal_brute_force_friction),
        cmocka_unit_test(test_lists_equal_brute_force_frictionless),
        cmocka_unit_test(test_stepping_kernel_equals_sampling_friction),
        cmocka_unit_test(test_stepping_kernel_equals_sampling_frictionless),
        cmocka_unit_test(test_fused_step_equals_separate_friction),
        cmocka_unit_test(test_fused_step_equals_separate_frictionless),
        cmocka_unit_test(test_fused_step_equals_separate_move_faults),
        cmocka_unit_test(test_fused_step_equals_separate_narrow_strip),
        cmocka_unit_test(test_fused_step_equals_separate_narrow_tables),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
