/* test_neighbor.c: Verlet lists from the cell grid against the O(N^2) scan. */
#include "test_support.h"

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* For every owned disc: the list holds exactly the partners the brute force
 * finds (each gid once, a_i + a_j + skin, minimum image), strictly sorted by
 * gid.  Membership is an exact test: both use the same distance expression
 * with the same bits, so there is no tolerance.  Returns the number of list
 * entries that cross the periodic seam (partner's stored x more than L/2
 * away), so callers can insist the seam was exercised. */
static int check_lists(const disc_arrays *d, const neighbor_list *nl, double L, double skin,
                       int *n_wall_partners)
{
    int64_t bf[512];
    int n_cross = 0;
    *n_wall_partners = 0;
    assert_int_equal(nl->n_owned, d->n_owned);
    for (int i = 0; i < d->n_owned; i++) {
        int nb = neighbor_brute_force(d, i, L, skin, bf, 512);
        assert_true(nb < 512);
        qsort(bf, (size_t)nb, sizeof bf[0], cmp_i64);
        int n_list = nl->start[i + 1] - nl->start[i];
        if (n_list != nb)
            fail_msg("disc gid %lld: list has %d partners, brute force %d", (long long)d->gid[i],
                     n_list, nb);
        for (int q = 0; q < nb; q++) {
            int j = nl->idx[nl->start[i] + q];
            assert_true(j >= 0 && j < discs_n_local(d));
            assert_true(d->gid[j] == bf[q]);
            assert_true(d->gid[j] != d->gid[i]); /* never the disc itself */
            if (q > 0) assert_true(d->gid[nl->idx[nl->start[i] + q - 1]] < d->gid[j]);
            if (fabs(d->x[j] - d->x[i]) > L / 2) n_cross++;
            if (d->wall_index[j] >= 0) (*n_wall_partners)++;
        }
    }
    return n_cross;
}

/* A hand-built 1-rank layout: random polydisperse owned discs (overlaps
 * allowed), their ghost images across x = 0 / L, and both wall rows. */
static void test_lists_hand_built(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.length_x = 12;
    c.skin = 0.15; /* wide enough for wall and cross-boundary partners among these random discs */
    const double L = c.length_x, halo = config_halo_width(&c), H = 9;
    for (uint64_t seed = 1; seed <= 5; seed++) {
        const int n = 110; /* number density ~1 per d^2: ~10 partners within the skin */
        disc_arrays d;
        ts_random_discs(&d, n, L, 0.5, H - 0.5, c.polydispersity, 0.0, seed);
        const double yw[2] = {0.0, H};
        ts_add_ghosts_and_walls(&d, L, halo, 12, yw, n);
        assert_true(d.n_ghost > 0);
        neighbor_list nl;
        neighbor_init(&nl, 1);
        neighbor_grid g = {.length_x = L, .x_lo = -halo, .x_hi = L + halo, .y_lo = -halo,
                           .y_hi = H + halo, .cell_size = halo, .skin = c.skin};
        neighbor_build(&nl, &d, &g, NULL);
        int n_wall = 0;
        int n_cross = check_lists(&d, &nl, L, c.skin, &n_wall);
        assert_true(n_cross > 0);
        assert_true(n_wall > 0);
        /* no history given: every spring starts at zero */
        for (int k = 0; k < nl.start[n]; k++) assert_true(nl.xi[k] == 0.0);
        neighbor_free(&nl);
        discs_free(&d);
    }
}

/* History travels with its list entry: springs stored for some partners
 * come back on exactly those entries after a rebuild. */
static void test_history_merge(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.length_x = 12;
    const double L = c.length_x, halo = config_halo_width(&c), H = 9;
    const int n = 110;
    disc_arrays d;
    ts_random_discs(&d, n, L, 0.5, H - 0.5, c.polydispersity, 0.0, 99);
    const double yw[2] = {0.0, H};
    ts_add_ghosts_and_walls(&d, L, halo, 12, yw, n);
    neighbor_grid g = {.length_x = L, .x_lo = -halo, .x_hi = L + halo, .y_lo = -halo,
                       .y_hi = H + halo, .cell_size = halo, .skin = c.skin};
    neighbor_list nl;
    neighbor_init(&nl, 1);
    neighbor_build(&nl, &d, &g, NULL);
    /* a spring value that encodes the pair: gid_i * 1000 + gid_j + 1, on every other entry */
    for (int i = 0; i < n; i++)
        for (int k = nl.start[i]; k < nl.start[i + 1]; k++)
            nl.xi[k] = (k % 2) ? 0.0 : (double)(d.gid[i] * 1000 + d.gid[nl.idx[k]] + 1);
    contact_history h;
    history_init(&h);
    neighbor_extract_history(&nl, &d, &h);
    neighbor_list nl2;
    neighbor_init(&nl2, 1);
    neighbor_build(&nl2, &d, &g, &h);
    assert_int_equal(nl2.start[n], nl.start[n]);
    for (int k = 0; k < nl.start[n]; k++) {
        assert_int_equal(nl2.idx[k], nl.idx[k]);
        assert_true(nl2.xi[k] == nl.xi[k]);
    }
    history_free(&h);
    neighbor_free(&nl);
    neighbor_free(&nl2);
    discs_free(&d);
}

/* The engine's own layout: sim_setup_direct + one sim_step builds ghosts
 * (1-rank self-exchange), wall images and lists.  A loose non-overlapping
 * packing under no shear does not move (zero force, zero flow), so the lists
 * and the positions after the step still belong together. */
static void test_lists_via_sim(void **state)
{
    (void)state;
    sc_config c = ts_default_config();
    c.length_x = 12;
    c.skin = 0.5;
    const double L = c.length_x, H = 14;
    ts_rng r = {2024};
    const int n_try = 400;
    double *x = malloc(n_try * sizeof *x), *y = malloc(n_try * sizeof *y);
    double *diam = malloc(n_try * sizeof *diam);
    int n = 0;
    /* random sequential addition with a small minimum gap, away from the walls */
    for (int attempt = 0; attempt < 200000 && n < n_try; attempt++) {
        double dm = ts_range(&r, 1 - c.polydispersity, 1 + c.polydispersity);
        double xx = ts_range(&r, 0, L), yy = ts_range(&r, 1.3, H - 1.3);
        int ok = 1;
        for (int q = 0; q < n && ok; q++) {
            double dx = periodic_dx(x[q] - xx, L), dy = y[q] - yy, rs = 0.5 * (dm + diam[q]) + 1e-3;
            ok = dx * dx + dy * dy > rs * rs;
        }
        if (!ok) continue;
        x[n] = xx;
        y[n] = yy;
        diam[n] = dm;
        n++;
    }
    assert_true(n > 100);
    double *wall = ts_wall_row(L, 12);
    simulation s;
    sim_setup_direct(&s, &c, n, x, y, diam, wall, 12, wall, 12, 0.0, H);
    step_controls ctl = {.gdot = 0, .walls_follow_pressure = 0, .friction = 1};
    assert_int_equal(sim_step(&s, &ctl), 0);
    assert_true(s.d.n_ghost > 0 && s.d.n_wall > 0);
    for (int i = 0; i < s.d.n_owned; i++) {
        /* static: nothing moved */
        assert_true(s.d.vx[i] == 0.0 && s.d.vy[i] == 0.0);
        assert_true(s.d.x[i] == s.d.x_build[i] && s.d.y[i] == s.d.y_build[i]);
    }
    int n_wall = 0;
    int n_cross = check_lists(&s.d, &s.nl, L, c.skin, &n_wall);
    assert_true(n_cross > 0);
    /* discs start >= 1.3 from the wall lines, so within 0.5 skin: some wall partners */
    assert_true(n_wall > 0);
    sim_free(&s);
    free(wall); free(x); free(y); free(diam);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lists_hand_built),
        cmocka_unit_test(test_history_merge),
        cmocka_unit_test(test_lists_via_sim),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
