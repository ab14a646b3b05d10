/* test_diagnostics.c: the diagnostic kernels on scenes with known answers. */
#include "test_support.h"

#include <complex.h>

#include "diagnostics.h"

/* Triangular lattice of spacing 1: n_col per row (L = n_col), n_row rows
 * spaced sqrt(3)/2, odd rows shifted by 1/2, first row at y0. */
static int lattice(int n_col, int n_row, double y0, double **x, double **y)
{
    int n = n_col * n_row;
    *x = malloc((size_t)n * sizeof **x);
    *y = malloc((size_t)n * sizeof **y);
    for (int r = 0; r < n_row; r++)
        for (int c = 0; c < n_col; c++) {
            (*x)[r * n_col + c] = c + 0.5 * (r % 2) + 0.25;
            (*y)[r * n_col + c] = y0 + r * sqrt(3.0) / 2;
        }
    return n;
}

static void test_sk_bragg_peaks(void **state)
{
    (void)state;
    const int nc = 16, nr = 16;
    double *x, *y;
    int n = lattice(nc, nr, 0.5, &x, &y);
    const double L = nc, y_lo = 0.0, y_hi = 0.5 + (nr - 1) * sqrt(3.0) / 2 + 0.5;
    diag_sk_plan p;
    diag_sk_plan_init(&p, L, y_hi - y_lo, 0.2);
    int nk = p.mx * (p.my + 1);
    double *S = malloc((size_t)nk * sizeof *S), *Sr = malloc((size_t)p.n_radial * sizeof *Sr);
    double *cnt = malloc((size_t)p.n_radial * sizeof *cnt), *kx = malloc((size_t)p.mx * sizeof *kx);
    double *ky = malloc((size_t)(p.my + 1) * sizeof *ky);
    int used = diag_structure_factor(&p, n, x, y, L, y_lo, y_hi, S, Sr, cnt, kx, ky);
    assert_int_equal(used, n);
    /* first reciprocal shell: |G| = 4 pi / sqrt 3, at (0, +-G) and (+-2 pi, +-G/2) */
    const double G = 4 * M_PI / sqrt(3.0);
    double best = 0, best_kx = 0, best_ky = 0, off_peak = 0;
    for (int i = 0; i < p.mx; i++)
        for (int m = 0; m <= p.my; m++) {
            double k = hypot(kx[i], ky[m]), v = S[i * (p.my + 1) + m];
            if (k < 3 || k > 10) continue;
            if (v > best) { best = v; best_kx = kx[i]; best_ky = ky[m]; }
            /* far from every Bragg peak of the first shell */
            if (fabs(k - G) > 1.0 && v > off_peak) off_peak = v;
        }
    print_message("S(k) peak %.4g at (%.4f, %.4f), |k| %.4f (G = %.4f); largest off-peak %.3g; N %d\n",
                  best, best_kx, best_ky, hypot(best_kx, best_ky), G, off_peak, n);
    TS_ASSERT_CLOSE(hypot(best_kx, best_ky), G, 0.25);
    assert_true(best > 0.2 * n);        /* a Bragg peak scales with N */
    assert_true(off_peak < 0.05 * best); /* Hann side lobes in ky */
    /* exact peak positions: (2 pi, G/2) is on the kx grid, its ky within half a ky step */
    int i2 = -1;
    for (int i = 0; i < p.mx; i++) if (fabs(kx[i] - 2 * M_PI) < 1e-9) i2 = i;
    assert_true(i2 >= 0);
    double m2 = 0.5 * G / ky[1];
    int mlo = (int)floor(m2), mhi = mlo + 1;
    double peak2 = fmax(S[i2 * (p.my + 1) + mlo], S[i2 * (p.my + 1) + mhi]);
    assert_true(peak2 > 0.1 * n);
    /* radial average peaks in the bin holding G */
    int bmax = 0;
    for (int b = 1; b < p.n_radial; b++) if (cnt[b] > 0 && Sr[b] > Sr[bmax]) bmax = b;
    TS_ASSERT_CLOSE((bmax + 1) * p.dk, G, p.dk);
    diag_sk_plan_free(&p);
    free(S); free(Sr); free(cnt); free(kx); free(ky); free(x); free(y);
}

static void test_sk_ideal_gas_near_one(void **state)
{
    (void)state;
    const int n = 4000;
    const double L = 40, H = 40;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    ts_rng r = {7};
    for (int j = 0; j < n; j++) { x[j] = ts_range(&r, 0, L); y[j] = ts_range(&r, 0, H); }
    diag_sk_plan p;
    diag_sk_plan_init(&p, L, H, 0.25);
    double *S = malloc((size_t)p.mx * (p.my + 1) * sizeof *S), *Sr = malloc((size_t)p.n_radial * sizeof *Sr);
    double *cnt = malloc((size_t)p.n_radial * sizeof *cnt), *kx = malloc((size_t)p.mx * sizeof *kx);
    double *ky = malloc((size_t)(p.my + 1) * sizeof *ky);
    diag_structure_factor(&p, n, x, y, L, 0, H, S, Sr, cnt, kx, ky);
    double mean = 0, nm = 0;
    for (int b = 0; b < p.n_radial; b++) {
        if ((b + 1) * p.dk < 2.0 || cnt[b] == 0) continue; /* the window's forward peak */
        mean += Sr[b] * cnt[b];
        nm += cnt[b];
    }
    mean /= nm;
    print_message("ideal gas: <S(k)> = %.4f over %g modes\n", mean, nm);
    TS_ASSERT_CLOSE(mean, 1.0, 0.05);
    diag_sk_plan_free(&p);
    free(S); free(Sr); free(cnt); free(kx); free(ky); free(x); free(y);
}

static void test_pair_correlation(void **state)
{
    (void)state;
    double *x, *y;
    int n = lattice(16, 16, 0.5, &x, &y);
    int nr = 50;
    double g[50];
    diag_pair_correlation(n, x, y, 16, 0.0, 0.5 + 15 * sqrt(3.0) / 2 + 0.5, nr, 0.05, g);
    /* first shell at r = 1 (bin 20), nothing closer */
    for (int b = 0; b < 19; b++) assert_true(g[b] == 0);
    assert_true(g[20] > 5);
    free(x); free(y);
    /* ideal gas: g ~ 1 with the strip edge correction */
    const int m = 3000;
    x = malloc(m * sizeof *x); y = malloc(m * sizeof *y);
    ts_rng r = {11};
    for (int j = 0; j < m; j++) { x[j] = ts_range(&r, 0, 30); y[j] = ts_range(&r, 0, 10); }
    double g2[40];
    diag_pair_correlation(m, x, y, 30, 0, 10, 40, 0.1, g2);
    double mean = 0;
    for (int b = 5; b < 40; b++) mean += g2[b] / 35;
    print_message("ideal gas <g(r)> = %.4f\n", mean);
    TS_ASSERT_CLOSE(mean, 1.0, 0.03);
    free(x); free(y);
}

static void test_psi6_lattice_and_gas(void **state)
{
    (void)state;
    double *x, *y;
    int n = lattice(16, 16, 0.5, &x, &y);
    double complex *psi = malloc((size_t)n * sizeof *psi);
    diag_psi6_result r = diag_psi6(n, x, y, 16, -1, 100, 2.0, 0.7, psi);
    assert_int_equal(r.n_targets, n);
    TS_ASSERT_CLOSE(r.global, 1.0, 1e-12);
    TS_ASSERT_CLOSE(r.local, 1.0, 1e-12);
    TS_ASSERT_CLOSE(r.hexatic, 1.0, 0);
    free(x); free(y); free(psi);
    /* random gas at the packing's number density (~1 per d^2) */
    const int m = 2000;
    x = malloc(m * sizeof *x); y = malloc(m * sizeof *y);
    ts_rng g = {3};
    for (int j = 0; j < m; j++) { x[j] = ts_range(&g, 0, 40); y[j] = ts_range(&g, 0, 50); }
    r = diag_psi6(m, x, y, 40, 5, 45, 2.0, 0.7, NULL);
    print_message("random gas: psi6 global %.4f local %.4f hexatic fraction %.4f (%d discs)\n",
                  r.global, r.local, r.hexatic, r.n_targets);
    assert_true(r.global < 3.0 / sqrt((double)r.n_targets)); /* |mean of ~N random phases| ~ N^-1/2 */
    assert_true(r.hexatic < 0.3); /* ~0.2: few (Gabriel) neighbours, see docs/diagnostics.md */
    free(x); free(y);
}

static void test_strobe_affine_returns(void **state)
{
    (void)state;
    const int n = 500;
    const double L = 20;
    double *x0 = malloc(n * sizeof *x0), *y0 = malloc(n * sizeof *y0);
    double *x1 = malloc(n * sizeof *x1), *y1 = malloc(n * sizeof *y1);
    ts_rng r = {5};
    for (int j = 0; j < n; j++) { x0[j] = ts_range(&r, 0, L); y0[j] = ts_range(&r, 0, 25); }
    /* a whole period of affine oscillation: same positions */
    for (int j = 0; j < n; j++) { x1[j] = x0[j]; y1[j] = y0[j]; }
    diag_strobe_result s = diag_strobe(n, x0, y0, x1, y1, L, 5, 20, 0.0, 12.5, 0.05, 2.5);
    assert_true(s.n_tracked > 0);
    assert_true(s.msd == 0);
    assert_true(s.return_fraction == 1);
    TS_ASSERT_CLOSE(s.d2min_max, 0, 1e-24);
    /* a steady affine shear by dgamma (x unwrapped, so discs leave [0, L)): also 0 once subtracted,
     * and D2_min is 0 without any subtraction (E absorbs it) */
    const double dg = 0.37, ymid = 12.5;
    for (int j = 0; j < n; j++) x1[j] = x0[j] + dg * (y0[j] - ymid);
    s = diag_strobe(n, x0, y0, x1, y1, L, 5, 20, dg, ymid, 0.05, 2.5);
    TS_ASSERT_CLOSE(s.msd, 0, 1e-24);
    assert_true(s.return_fraction == 1);
    TS_ASSERT_CLOSE(s.d2min_max, 0, 1e-20);
    diag_strobe_result s2 = diag_strobe(n, x0, y0, x1, y1, L, 5, 20, 0.0, ymid, 0.05, 2.5);
    assert_true(s2.msd > 1.0);
    assert_true(s2.return_fraction < 0.1);
    TS_ASSERT_CLOSE(s2.d2min_max, 0, 1e-20);
    /* one disc kicked by 0.3: not returned, and its neighbourhood has D2_min > 0 */
    int k = 0;
    while (!(y0[k] > 8 && y0[k] < 17)) k++;
    x1[k] += 0.3;
    s = diag_strobe(n, x0, y0, x1, y1, L, 5, 20, dg, ymid, 0.05, 2.5);
    TS_ASSERT_CLOSE(s.return_fraction, 1.0 - 1.0 / s.n_tracked, 1e-12);
    TS_ASSERT_CLOSE(s.msd, 0.09 / s.n_tracked, 1e-12);
    assert_true(s.d2min_max > 0.01);
    free(x0); free(y0); free(x1); free(y1);
}

static void test_harmonics_pure_signal(void **state)
{
    (void)state;
    const int spp = 60;
    const double w = 2.0, g0 = 0.5, gd0 = g0 * w, eta1 = 3.0, eta2 = 0.7, a3 = 0.2;
    double sig[60], P[60], gam[60], gd[60];
    for (int k = 0; k < spp; k++) {
        double t = 2 * M_PI / w * k / spp + 4 * 2 * M_PI / w; /* a later period: same phases */
        gam[k] = g0 * sin(w * t);
        gd[k] = gd0 * cos(w * t);
        sig[k] = eta1 * gd[k] + eta2 * w * gam[k] + a3 * cos(3 * w * t);
        P[k] = 1 + 0.1 * cos(2 * w * t);
    }
    diag_harmonics_result h = diag_harmonics(spp, sig, P, gam, gd, w);
    TS_ASSERT_CLOSE(h.eta_prime, eta1, 1e-12);
    TS_ASSERT_CLOSE(h.eta_dprime, eta2, 1e-12);
    TS_ASSERT_CLOSE(cabs(h.sigma_c[1]), hypot(eta1 * gd0, eta2 * w * g0), 1e-12);
    TS_ASSERT_CLOSE(h.sigma_I3_I1, a3 / hypot(eta1 * gd0, eta2 * w * g0), 1e-12);
    TS_ASSERT_CLOSE(h.P_mean, 1.0, 1e-12);
    TS_ASSERT_CLOSE(cabs(h.P_c[1]), 0, 1e-12);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sk_bragg_peaks),
        cmocka_unit_test(test_sk_ideal_gas_near_one),
        cmocka_unit_test(test_pair_correlation),
        cmocka_unit_test(test_psi6_lattice_and_gas),
        cmocka_unit_test(test_strobe_affine_returns),
        cmocka_unit_test(test_harmonics_pure_signal),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc;
}
