/* diagnostics.c: the diagnostic kernels (docs/diagnostics.md).  Pure
 * functions of arrays: no MPI, no files. */
#include "diagnostics.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"

/* ---------------------------------------------------------------- S(k) */

void diag_sk_plan_init(diag_sk_plan *p, double lx, double hb, double grid)
{
    memset(p, 0, sizeof *p);
    p->mx = (int)ceil(lx / grid);
    if (p->mx < 8) p->mx = 8;
    p->my = (int)ceil(hb / grid);
    if (p->my < 4) p->my = 4;
    int ny = 2 * p->my;
    p->work = fftw_malloc(sizeof(double) * (size_t)p->mx * (size_t)ny);
    p->out = fftw_malloc(sizeof(fftw_complex) * (size_t)p->mx * (size_t)(p->my + 1));
    SC_CHECK(p->work && p->out, "out of memory for the S(k) grid");
    /* FFTW_ESTIMATE: the plan (and so every bit of the result) does not depend on timing */
    p->plan = fftw_plan_dft_r2c_2d(p->mx, ny, p->work, p->out, FFTW_ESTIMATE);
    SC_CHECK(p->plan, "FFTW could not plan a %d x %d transform", p->mx, ny);
    double kx_n = M_PI * p->mx / lx, ky_n = M_PI * p->my / hb; /* Nyquist wave numbers */
    p->dk = fmax(2.0 * M_PI / lx, M_PI / hb);
    p->k_max = (2.0 / 3.0) * fmin(kx_n, ky_n);
    p->n_radial = (int)floor(p->k_max / p->dk);
    if (p->n_radial < 1) p->n_radial = 1;
}

void diag_sk_plan_free(diag_sk_plan *p)
{
    if (p->plan) fftw_destroy_plan(p->plan);
    fftw_free(p->work);
    fftw_free(p->out);
    memset(p, 0, sizeof *p);
}

static double sinc(double u) { return fabs(u) < 1e-8 ? 1.0 : sin(u) / u; }

int diag_structure_factor(diag_sk_plan *p, int n, const double *x, const double *y, double lx,
                          double y_lo, double y_hi, double *S_k, double *S_radial,
                          double *radial_count, double *kx, double *ky)
{
    const int mx = p->mx, my = p->my, ny = 2 * my;
    const double hb = y_hi - y_lo, hx = lx / mx, hy = hb / my;
    double *g = p->work;
    memset(g, 0, sizeof(double) * (size_t)mx * (size_t)ny);
    double sw = 0, sw2 = 0;
    int used = 0;
    for (int j = 0; j < n; j++) {
        if (!(y[j] >= y_lo && y[j] <= y_hi)) continue;
        double s = sin(M_PI * (y[j] - y_lo) / hb), w = s * s; /* Hann window in y */
        sw += w;
        sw2 += w * w;
        used++;
        double fx = periodic_wrap(x[j], lx) / hx, fy = (y[j] - y_lo) / hy;
        int i0 = (int)floor(fx), m0 = (int)floor(fy);
        double tx = fx - i0, ty = fy - m0;
        if (m0 >= my) { m0 = my - 1; ty = 1.0; }
        int i1 = (i0 + 1) % mx;
        i0 %= mx;
        g[(size_t)i0 * ny + m0] += w * (1 - tx) * (1 - ty);
        g[(size_t)i1 * ny + m0] += w * tx * (1 - ty);
        g[(size_t)i0 * ny + m0 + 1] += w * (1 - tx) * ty;
        g[(size_t)i1 * ny + m0 + 1] += w * tx * ty;
    }
    /* subtract the windowed mean density, scaled so that the k = 0 mode is exactly 0 */
    double sum_wm = 0;
    for (int m = 0; m <= my; m++) {
        double s = sin(M_PI * m / my);
        sum_wm += s * s;
    }
    double c = used ? sw / (mx * sum_wm) : 0;
    for (int i = 0; i < mx; i++)
        for (int m = 0; m <= my; m++) {
            double s = sin(M_PI * m / my);
            g[(size_t)i * ny + m] -= c * s * s;
        }
    fftw_execute(p->plan);
    const double *out = p->out; /* interleaved re, im (fftw_complex may be C99 complex here) */
    for (int b = 0; b < p->n_radial; b++) S_radial[b] = radial_count[b] = 0;
    for (int m = 0; m <= my; m++) ky[m] = M_PI * m / hb;
    for (int ii = 0; ii < mx; ii++) {
        int i = ii - mx / 2;             /* kx index, ascending */
        int src = i < 0 ? i + mx : i;    /* FFT order */
        kx[ii] = 2.0 * M_PI * i / lx;
        for (int m = 0; m <= my; m++) {
            size_t o = 2 * ((size_t)src * (size_t)(my + 1) + (size_t)m);
            double re = out[o], im = out[o + 1];
            /* CIC assignment is a product of triangle kernels: W = sinc^2 sinc^2 */
            double W = sinc(0.5 * kx[ii] * hx), V = sinc(0.5 * ky[m] * hy);
            W = W * W * V * V;
            double S = sw2 > 0 ? (re * re + im * im) / (W * W * sw2) : 0;
            S_k[(size_t)ii * (my + 1) + m] = S;
            double k = hypot(kx[ii], ky[m]);
            /* the half plane ky >= 0 holds every mode once, except ky = 0, where kx and -kx are one mode */
            if (k <= 0 || (m == 0 && i < 0)) continue;
            int b = (int)floor(k / p->dk - 0.5); /* bin b centred at (b + 1) dk */
            if (b >= 0 && b < p->n_radial) {
                S_radial[b] += S;
                radial_count[b] += 1;
            }
        }
    }
    for (int b = 0; b < p->n_radial; b++)
        if (radial_count[b] > 0) S_radial[b] /= radial_count[b];
    return used;
}

/* ---------------------------------------------------------------- g(r) */

/* Angle measure of the circle of radius r around height y inside (lo, hi). */
static double arc_inside(double y, double r, double lo, double hi)
{
    double a = (lo - y) / r, b = (hi - y) / r;
    a = a < -1 ? -1 : a > 1 ? 1 : a;
    b = b < -1 ? -1 : b > 1 ? 1 : b;
    return 2.0 * (asin(b) - asin(a));
}

void diag_pair_correlation(int n, const double *x, const double *y, double lx, double y_lo,
                           double y_hi, int n_r, double dr, double *g)
{
    double *hist = sc_calloc((size_t)n_r, sizeof *hist);
    double *norm = sc_calloc((size_t)n_r, sizeof *norm);
    int *in = sc_malloc((size_t)(n + 1) * sizeof *in);
    int nb = 0;
    for (int j = 0; j < n; j++)
        if (y[j] >= y_lo && y[j] <= y_hi) in[nb++] = j;
    const double rmax = n_r * dr, hb = y_hi - y_lo;
    /* sort-free O(nb^2) pass over the (small) bulk, with an early cut in y */
    for (int a = 0; a < nb; a++) {
        int i = in[a];
        for (int c = a + 1; c < nb; c++) {
            int j = in[c];
            double dy = y[j] - y[i];
            if (fabs(dy) >= rmax) continue;
            double dx = periodic_dx(x[j] - x[i], lx);
            double r = hypot(dx, dy);
            if (r < rmax) hist[(int)(r / dr)] += 2; /* both orders */
        }
    }
    const double density = nb > 1 ? (nb - 1) / (lx * hb) : 0;
    for (int b = 0; b < n_r; b++) {
        double r = (b + 0.5) * dr;
        double s = 0;
        for (int a = 0; a < nb; a++) s += arc_inside(y[in[a]], r, y_lo, y_hi);
        norm[b] = density * s * r * dr;
        g[b] = norm[b] > 0 ? hist[b] / norm[b] : 0;
    }
    free(hist);
    free(norm);
    free(in);
}

/* ---------------------------------------------------------------- neighbours */

/* Cells of width >= cutoff over x in [0, lx) (periodic) and y. */
typedef struct {
    int nx, ny;
    double wx, wy, y0;
    int *head, *next;
} cells;

static void cells_build(cells *c, int n, const double *x, const double *y, double lx, double cutoff)
{
    double ymin = INFINITY, ymax = -INFINITY;
    for (int j = 0; j < n; j++) {
        ymin = fmin(ymin, y[j]);
        ymax = fmax(ymax, y[j]);
    }
    if (n == 0) ymin = ymax = 0;
    c->nx = (int)floor(lx / cutoff);
    if (c->nx < 1) c->nx = 1;
    c->wx = lx / c->nx;
    c->ny = (int)floor((ymax - ymin) / cutoff) + 1;
    c->wy = cutoff;
    c->y0 = ymin;
    c->head = sc_malloc((size_t)c->nx * (size_t)c->ny * sizeof *c->head);
    c->next = sc_malloc((size_t)(n + 1) * sizeof *c->next);
    for (int k = 0; k < c->nx * c->ny; k++) c->head[k] = -1;
    /* insert in reverse so each cell lists its discs in ascending index */
    for (int j = n - 1; j >= 0; j--) {
        int cx = (int)(periodic_wrap(x[j], lx) / c->wx), cy = (int)((y[j] - ymin) / c->wy);
        if (cx >= c->nx) cx = c->nx - 1;
        if (cy >= c->ny) cy = c->ny - 1;
        int k = cy * c->nx + cx;
        c->next[j] = c->head[k];
        c->head[k] = j;
    }
}

static void cells_free(cells *c)
{
    free(c->head);
    free(c->next);
}

/* Neighbours j != i closer than cutoff: indices and minimum-image vectors
 * r_j - r_i, appended to (idx, dx, dy) (grown as needed); returns the count. */
static int cells_neighbours(const cells *c, int i, const double *x, const double *y, double lx,
                            double cutoff, int **idx, double **dx, double **dy, int *cap)
{
    int cnt = 0;
    int cx = (int)(periodic_wrap(x[i], lx) / c->wx), cy = (int)((y[i] - c->y0) / c->wy);
    if (cx >= c->nx) cx = c->nx - 1;
    if (cy >= c->ny) cy = c->ny - 1;
    int span_x = c->nx >= 3 ? 1 : 0; /* fewer than 3 cells: scan every column once */
    for (int oy = -1; oy <= 1; oy++) {
        int yy = cy + oy;
        if (yy < 0 || yy >= c->ny) continue;
        int x_lo = span_x ? -1 : 0, x_hi = span_x ? 1 : c->nx - 1;
        for (int ox = x_lo; ox <= x_hi; ox++) {
            int xx = span_x ? ((cx + ox) % c->nx + c->nx) % c->nx : ox;
            for (int j = c->head[yy * c->nx + xx]; j >= 0; j = c->next[j]) {
                if (j == i) continue;
                double ddx = periodic_dx(x[j] - x[i], lx), ddy = y[j] - y[i];
                if (ddx * ddx + ddy * ddy >= cutoff * cutoff) continue;
                if (cnt == *cap) {
                    *cap = *cap ? 2 * *cap : 64;
                    *idx = sc_realloc(*idx, (size_t)*cap * sizeof **idx);
                    *dx = sc_realloc(*dx, (size_t)*cap * sizeof **dx);
                    *dy = sc_realloc(*dy, (size_t)*cap * sizeof **dy);
                }
                (*idx)[cnt] = j;
                (*dx)[cnt] = ddx;
                (*dy)[cnt] = ddy;
                cnt++;
            }
        }
    }
    return cnt;
}

/* ---------------------------------------------------------------- psi_6 */

diag_psi6_result diag_psi6(int n, const double *x, const double *y, double lx, double y_lo,
                           double y_hi, double cutoff, double threshold, double complex *psi_i)
{
    diag_psi6_result res = {0};
    cells c;
    cells_build(&c, n, x, y, lx, fmin(cutoff, lx / 2));
    int *idx = NULL, cap = 0;
    double *dx = NULL, *dy = NULL;
    double complex sum = 0;
    double sum_abs = 0;
    int n_hex = 0;
    for (int i = 0; i < n; i++) {
        if (psi_i) psi_i[i] = 0;
        if (!(y[i] >= y_lo && y[i] <= y_hi)) continue;
        int m = cells_neighbours(&c, i, x, y, lx, cutoff, &idx, &dx, &dy, &cap);
        double complex p = 0;
        int nn = 0;
        for (int a = 0; a < m; a++) {
            /* Gabriel test: no other candidate strictly inside the circle on the diameter i-a */
            double mx = 0.5 * dx[a], my = 0.5 * dy[a], r2 = mx * mx + my * my;
            int keep = 1;
            for (int b = 0; b < m && keep; b++) {
                if (b == a) continue;
                double ex = dx[b] - mx, ey = dy[b] - my;
                if (ex * ex + ey * ey < r2 * (1 - 1e-9)) keep = 0;
            }
            if (!keep) continue;
            double th = atan2(dy[a], dx[a]);
            p += cexp(6.0 * I * th);
            nn++;
        }
        if (nn) p /= nn;
        if (psi_i) psi_i[i] = p;
        sum += p;
        sum_abs += cabs(p);
        n_hex += cabs(p) > threshold;
        res.n_targets++;
    }
    if (res.n_targets) {
        res.global = cabs(sum) / res.n_targets;
        res.local = sum_abs / res.n_targets;
        res.hexatic = (double)n_hex / res.n_targets;
    }
    free(idx);
    free(dx);
    free(dy);
    cells_free(&c);
    return res;
}

/* ---------------------------------------------------------------- reversibility */

diag_strobe_result diag_strobe(int n, const double *x0, const double *y0, const double *x1,
                               const double *y1, double lx, double y_lo, double y_hi,
                               double dgamma, double y_mid0, double tolerance, double cutoff)
{
    diag_strobe_result res = {0};
    double *ux = sc_malloc((size_t)(n + 1) * sizeof *ux), *uy = sc_malloc((size_t)(n + 1) * sizeof *uy);
    for (int i = 0; i < n; i++) {
        ux[i] = x1[i] - x0[i] - dgamma * (y0[i] - y_mid0);
        uy[i] = y1[i] - y0[i];
    }
    double msd = 0;
    int ret = 0;
    for (int i = 0; i < n; i++) {
        if (!(y0[i] >= y_lo && y0[i] <= y_hi)) continue;
        double u2 = ux[i] * ux[i] + uy[i] * uy[i];
        msd += u2;
        ret += u2 < tolerance * tolerance;
        res.n_tracked++;
    }
    if (res.n_tracked) {
        res.msd = msd / res.n_tracked;
        res.return_fraction = (double)ret / res.n_tracked;
    }
    if (cutoff > 0) {
        cells c;
        cells_build(&c, n, x0, y0, lx, fmin(cutoff, lx / 2));
        int *idx = NULL, cap = 0;
        double *dx = NULL, *dy = NULL, sum = 0, mx = 0;
        for (int i = 0; i < n; i++) {
            if (!(y0[i] >= y_lo && y0[i] <= y_hi)) continue;
            int m = cells_neighbours(&c, i, x0, y0, lx, cutoff, &idx, &dx, &dy, &cap);
            if (m < 2) continue;
            /* X = sum d1 d0^T, Y = sum d0 d0^T (d0 at the reference, d1 = d0 + relative displacement) */
            double X[2][2] = {{0}}, Y[2][2] = {{0}};
            for (int a = 0; a < m; a++) {
                int j = idx[a];
                double d0[2] = {dx[a], dy[a]}, d1[2] = {dx[a] + ux[j] - ux[i], dy[a] + uy[j] - uy[i]};
                for (int p = 0; p < 2; p++)
                    for (int q = 0; q < 2; q++) {
                        X[p][q] += d1[p] * d0[q];
                        Y[p][q] += d0[p] * d0[q];
                    }
            }
            double det = Y[0][0] * Y[1][1] - Y[0][1] * Y[1][0];
            if (!(det > 1e-12 * (Y[0][0] + Y[1][1]) * (Y[0][0] + Y[1][1]))) continue;
            double Yi[2][2] = {{Y[1][1] / det, -Y[0][1] / det}, {-Y[1][0] / det, Y[0][0] / det}};
            double E[2][2];
            for (int p = 0; p < 2; p++)
                for (int q = 0; q < 2; q++) E[p][q] = X[p][0] * Yi[0][q] + X[p][1] * Yi[1][q];
            double d2 = 0;
            for (int a = 0; a < m; a++) {
                int j = idx[a];
                double d0[2] = {dx[a], dy[a]}, d1[2] = {dx[a] + ux[j] - ux[i], dy[a] + uy[j] - uy[i]};
                double ex = d1[0] - E[0][0] * d0[0] - E[0][1] * d0[1];
                double ey = d1[1] - E[1][0] * d0[0] - E[1][1] * d0[1];
                d2 += ex * ex + ey * ey;
            }
            d2 /= m;
            sum += d2;
            if (d2 > mx) mx = d2;
            res.n_d2min++;
        }
        if (res.n_d2min) {
            res.d2min_mean = sum / res.n_d2min;
            res.d2min_max = mx;
        }
        free(idx);
        free(dx);
        free(dy);
        cells_free(&c);
    }
    free(ux);
    free(uy);
    return res;
}

/* ---------------------------------------------------------------- harmonics */

static void fft_first4(int spp, const double *v, double complex c[4])
{
    double *in = fftw_malloc(sizeof(double) * (size_t)spp);
    fftw_complex *outc = fftw_malloc(sizeof(fftw_complex) * (size_t)(spp / 2 + 1));
    const double *out = (const double *)outc;
    fftw_plan plan = fftw_plan_dft_r2c_1d(spp, in, outc, FFTW_ESTIMATE);
    memcpy(in, v, sizeof(double) * (size_t)spp);
    fftw_execute(plan);
    for (int k = 0; k < 4; k++)
        c[k] = k <= spp / 2 ? (2.0 / spp) * (out[2 * k] + I * out[2 * k + 1]) : 0;
    fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(outc);
}

diag_harmonics_result diag_harmonics(int spp, const double *sigma, const double *P,
                                     const double *gamma, const double *gdot, double omega)
{
    diag_harmonics_result r;
    memset(&r, 0, sizeof r);
    double sg = 0, gg = 0, sgam = 0, gam2 = 0, pm = 0;
    for (int k = 0; k < spp; k++) {
        sg += sigma[k] * gdot[k];
        gg += gdot[k] * gdot[k];
        sgam += sigma[k] * gamma[k];
        gam2 += gamma[k] * gamma[k];
        pm += P[k];
    }
    r.eta_prime = gg > 0 ? sg / gg : NAN;
    r.eta_dprime = gam2 > 0 && omega > 0 ? sgam / gam2 / omega : NAN;
    r.P_mean = pm / spp;
    fft_first4(spp, sigma, r.sigma_c);
    fft_first4(spp, P, r.P_c);
    r.sigma_I3_I1 = cabs(r.sigma_c[1]) > 0 ? cabs(r.sigma_c[3]) / cabs(r.sigma_c[1]) : NAN;
    r.P_I3_I1 = cabs(r.P_c[1]) > 0 ? cabs(r.P_c[3]) / cabs(r.P_c[1]) : NAN;
    return r;
}
