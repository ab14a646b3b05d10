/* test_geometry.c: periodic helpers, the disc area cut by a band and the
 * order-independent fixed-point sums. */
#include "test_support.h"

/* periodic_dx(-dx) is exactly -periodic_dx(dx), and the pair difference
 * from either side gives opposite bits, which is what lets two ranks agree
 * on a pair; the result is a minimum image (|dx| <= L/2, dx - result a
 * multiple of L up to rounding). */
static void test_periodic_dx_antisymmetric(void **state)
{
    (void)state;
    ts_rng r = {11};
    const double Ls[3] = {32.0, 16.7, 1e3 / 3};
    for (int k = 0; k < 3; k++) {
        double L = Ls[k];
        for (int q = 0; q < 200000; q++) {
            double xi = ts_range(&r, -L, 2 * L), xj = ts_range(&r, -L, 2 * L);
            double a = periodic_dx(xj - xi, L), b = periodic_dx(xi - xj, L);
            assert_true(a == -b);
            assert_true(fabs(a) <= 0.5 * L);
            double m = (xj - xi - a) / L;
            TS_ASSERT_CLOSE(m, rint(m), 1e-12);
        }
        /* the exact half-length: both signs stay within [-L/2, L/2], antisymmetric */
        assert_true(periodic_dx(0.5 * L, L) == -periodic_dx(-0.5 * L, L));
        assert_true(periodic_dx(0.0, L) == 0.0);
        assert_true(periodic_dx(L, L) == 0.0);
    }
    /* periodic_wrap lands in [0, L) */
    for (int q = 0; q < 100000; q++) {
        double x = ts_range(&r, -100, 100), w = periodic_wrap(x, 16.0);
        assert_true(w >= 0.0 && w < 16.0);
        double m = (x - w) / 16.0;
        TS_ASSERT_CLOSE(m, rint(m), 1e-12);
    }
    assert_true(periodic_wrap(-1e-300, 16.0) < 16.0);
}

/* Exact circle segment of height h (0 <= h <= 2a):
 * A = a^2 acos((a - h)/a) - (a - h) sqrt(2 a h - h^2). */
static double segment(double a, double h)
{
    return a * a * acos((a - h) / a) - (a - h) * sqrt(2 * a * h - h * h);
}

/* Each expected area is one closed-form evaluation; the code evaluates the
 * same quantities by another formula (cap below a height), so they agree
 * to a few ulps of pi a^2: tolerance 1e-13 a^2.  Exception: a band edge
 * that coincides with the disc's edge (y + a computed with rounding, then
 * differenced) sits where acos(-h/a) has an infinite derivative, so one
 * rounding of h/a (1e-16) costs sqrt(2e-16) ~ 1.5e-8 of a^2 (measured
 * 3.3e-9): tolerance 1e-7 a^2 there, still far below any physical effect. */
static void test_disc_area_between(void **state)
{
    (void)state;
    const double y = 3.7;
    const double radii[3] = {0.4, 0.5, 0.6};
    for (int k = 0; k < 3; k++) {
        double a = radii[k], tol = 1e-13 * a * a, tol_edge = 1e-7 * a * a, full = M_PI * a * a;
        TS_ASSERT_CLOSE(disc_area_between(y, a, y - 2 * a, y + 2 * a), full, tol); /* whole disc */
        TS_ASSERT_CLOSE(disc_area_between(y, a, y - a, y + a), full, tol_edge);    /* band = disc */
        TS_ASSERT_CLOSE(disc_area_between(y, a, y, y + 5), 0.5 * full, tol);       /* upper half */
        TS_ASSERT_CLOSE(disc_area_between(y, a, y - 5, y), 0.5 * full, tol);       /* lower half */
        /* band touching the disc from above / below: (near) nothing */
        TS_ASSERT_CLOSE(disc_area_between(y, a, y + a, y + 9), 0.0, tol_edge);
        TS_ASSERT_CLOSE(disc_area_between(y, a, y - 9, y - a), 0.0, tol_edge);
        /* clear of the disc: exactly nothing */
        assert_true(disc_area_between(y, a, y + 2 * a, y + 9) == 0.0);
        assert_true(disc_area_between(y, a, y - 9, y - 2 * a) == 0.0);
        for (int q = 1; q < 20; q++) {
            double h = q * 2 * a / 20;
            /* cap of height h at the top, and at the bottom */
            TS_ASSERT_CLOSE(disc_area_between(y, a, y + a - h, y + 10), segment(a, h), tol);
            TS_ASSERT_CLOSE(disc_area_between(y, a, y - 10, y - a + h), segment(a, h), tol);
            /* a band is the difference of two caps, and bands add up */
            double lo = y - a + 0.3 * h, hi = y - a + h;
            TS_ASSERT_CLOSE(disc_area_between(y, a, lo, hi), segment(a, h) - segment(a, 0.3 * h), tol);
            double mid = 0.5 * (lo + hi);
            TS_ASSERT_CLOSE(disc_area_between(y, a, lo, mid) + disc_area_between(y, a, mid, hi),
                            disc_area_between(y, a, lo, hi), tol);
        }
    }
}

/* Fixed-point sums give the same bits in any order (the property that makes
 * wall forces and samples independent of the rank layout), while plain
 * double sums of the same terms do not. */
static void test_fixed_point_order_independent(void **state)
{
    (void)state;
    ts_rng r = {5};
    enum { N = 20000 };
    static double v[N];
    static int perm[N];
    for (int i = 0; i < N; i++) {
        /* mixed magnitudes and signs, as contact forces and virials are */
        v[i] = ts_range(&r, -1, 1) * pow(10.0, ts_range(&r, -6, 4));
        perm[i] = i;
    }
    int overflow = 0;
    int64_t fwd = 0, rev = 0;
    double dfwd = 0, drev = 0;
    for (int i = 0; i < N; i++) {
        fwd += fixed_from_double(v[i], &overflow);
        dfwd += v[i];
    }
    for (int i = N - 1; i >= 0; i--) {
        rev += fixed_from_double(v[i], &overflow);
        drev += v[i];
    }
    assert_int_equal(overflow, 0);
    assert_true(fwd == rev);
    for (int trial = 0; trial < 20; trial++) {
        for (int i = N - 1; i > 0; i--) {
            int j = (int)(ts_uniform(&r) * (i + 1));
            int t = perm[i];
            perm[i] = perm[j];
            perm[j] = t;
        }
        int64_t shuf = 0;
        for (int i = 0; i < N; i++) shuf += fixed_from_double(v[perm[i]], &overflow);
        assert_true(shuf == fwd);
        /* and split into "ranks" summed separately, then reduced */
        int64_t part[7] = {0};
        for (int i = 0; i < N; i++) part[perm[i] % 7] += fixed_from_double(v[perm[i]], &overflow);
        int64_t tot = 0;
        for (int p = 6; p >= 0; p--) tot += part[p];
        assert_true(tot == fwd);
    }
    /* the fixed-point total is the true sum to the resolution 2^-32 per term */
    TS_ASSERT_CLOSE(fixed_to_double(fwd), dfwd, N * 0x1.0p-33 + 1e-9 * fabs(dfwd) + 1e-8);
    /* (the double sums of these terms generally differ by order; not asserted,
     * shown only when they do) */
    if (dfwd != drev) print_message("double sums differ by order: %.3g\n", dfwd - drev);
    /* par_sum_i64 on one rank keeps the bits */
    int64_t vals[3] = {fwd, -fwd, 42};
    par_sum_i64(vals, 3);
    if (par_size() == 1) assert_true(vals[0] == fwd && vals[1] == -fwd && vals[2] == 42);
    /* out of range or NaN: flagged, not wrapped */
    overflow = 0;
    assert_true(fixed_from_double(FIXED_LIMIT * 1.5, &overflow) == 0 && overflow == 1);
    overflow = 0;
    assert_true(fixed_from_double(NAN, &overflow) == 0 && overflow == 1);
    overflow = 0;
    assert_true(fixed_from_double(-1.25, &overflow) == -(int64_t)(1.25 * FIXED_SCALE) && !overflow);
    TS_ASSERT_BITS(fixed_to_double(fixed_from_double(0.5, &overflow)), 0.5);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_periodic_dx_antisymmetric),
        cmocka_unit_test(test_disc_area_between),
        cmocka_unit_test(test_fixed_point_order_independent),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
