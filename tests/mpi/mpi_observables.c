/* mpi_observables: what a sample measures, on a hand-built configuration
 * whose answer is known in closed form (MODEL.md "Measurement").
 *
 * Fifteen discs in a channel L_x = 16, walls at y = 0 and 20, bulk
 * 5 < y < 15 (A = 160).  Each contact is placed to catch one kind of error:
 *   A-B  across the periodic seam x = 0 = L_x, both discs turning: a
 *        tangential spring below the Coulomb cap (ghost w enters v_t);
 *   C-D  across x = L_x/2 (the rank boundary on 2 ranks), D spinning fast:
 *        a sliding contact whose ghost copy must carry w;
 *   E-F  polydisperse, vertical, inside one strip;
 *   G-H  G's centre below the bulk, the contact point inside: stress and
 *        fabric count it, Z counts it for H only;
 *   I-J  I's centre in the bulk, the contact point above it: Z counts it for
 *        I, stress and fabric do not;
 *   K, M pressed on the bottom and top wall discs: the wall forces and P_wall;
 *   R1-R3 rattlers in the bulk (R3 across the seam), no contact;
 *   G, I, J cut by the bulk's edges: phi counts their segments.
 * The expected values are computed here from the geometry (the pair law of
 * MODEL.md written out again, the circular-segment area), not by the
 * engine's functions.  The measured ones come from one sampled sim_step,
 * reduced over the ranks as run.c does.  Prints every value (%.17g) so the
 * script can also compare the runs on 1, 2 and 3 ranks bit for bit; exits 1
 * on any mismatch. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "parallel.h"
#include "sim.h"

#define N_DISCS 15
#define L_X 16.0
#define Y_BOT 0.0
#define Y_TOP 20.0
#define N_WALL 16 /* unit discs: bottom ones at (k + 1/2, 0), top ones at (k + 1/2, 20) */

typedef struct {
    double x, y, a, w;
} disc_spec;

static const disc_spec discs[N_DISCS] = {
    {15.55, 8.0, 0.5, 0},  /* 0 A */
    {0.45, 8.0, 0.5, 0},   /* 1 B */
    {7.6, 10.0, 0.5, 0},   /* 2 C */
    {8.35, 10.4, 0.5, 0},  /* 3 D */
    {4.0, 12.0, 0.6, 0},   /* 4 E */
    {4.0, 12.92, 0.4, 0},  /* 5 F */
    {12.0, 4.7, 0.5, 0},   /* 6 G */
    {12.3, 5.5, 0.5, 0},   /* 7 H */
    {2.0, 14.6, 0.5, 0},   /* 8 I */
    {2.0, 15.5, 0.5, 0},   /* 9 J */
    {3.5, 0.9, 0.5, 0},    /* 10 K: on bottom wall disc 3 */
    {9.5, 19.1, 0.5, 0},   /* 11 M: on top wall disc 9 */
    {6.0, 7.0, 0.45, 0},   /* 12 R1 */
    {14.0, 13.0, 0.55, 0}, /* 13 R2 */
    {0.2, 6.0, 0.5, 0},    /* 14 R3: across the seam */
};

static int failures;

static void check(const char *what, double got, double want, double tol)
{
    int ok = fabs(got - want) <= tol;
    if (!ok) failures++;
    if (par_rank() == 0)
        printf("%-4s %-22s measured %.17g  expected %.17g\n", ok ? "ok" : "FAIL", what, got, want);
}

/* Area of the part of a disc of radius a beyond a line at signed distance h
 * from its centre (h > 0: the line does not reach the centre). */
static double segment_beyond(double a, double h)
{
    if (h >= a) return 0.0;
    if (h <= -a) return M_PI * a * a;
    return a * a * acos(h / a) - h * sqrt(a * a - h * h);
}

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    sc_config c;
    config_set_defaults(&c);
    c.length_x = L_X;
    c.mu_p = 0.4;
    c.max_overlap = 0.3; /* overlaps of 0.1 d: large, so that l and the contact point matter */
    const int n = N_DISCS;
    double x[N_DISCS], y[N_DISCS], w[N_DISCS];
    disc_spec all[N_DISCS];
    memcpy(all, discs, sizeof discs);
    double wall[N_WALL];
    for (int k = 0; k < N_WALL; k++) wall[k] = L_X / N_WALL;
    simulation s;
    sim_setup_walls(&s, &c, n, wall, N_WALL, wall, N_WALL, Y_BOT, Y_TOP);
    const double kn = s.cp.kn, kt = s.cp.kt, dt = s.sched.dt, mu = c.mu_p;
    /* A and B turn so that the A-B spring is a quarter of its cap; D spins
     * so that C-D slides (its spring would be 4 caps) */
    const double cap_AB = mu * kn * 0.1 / kt; /* delta_AB = 0.1 */
    all[0].w = all[1].w = 0.25 * cap_AB / dt; /* v_t = a_A w_A + a_B w_B = w */
    all[3].w = 4.0 * (mu * kn * 0.15 / kt) / (0.5 * dt); /* delta_CD = 0.15 */
    for (int i = 0; i < n; i++) {
        x[i] = all[i].x;
        y[i] = all[i].y;
        w[i] = all[i].w;
        int k = sim_add_disc(&s, i, x[i], y[i], all[i].a);
        if (k >= 0) s.d.w[k] = w[i];
    }

    step_controls ctl = {.gdot = 0, .walls_follow_pressure = 0, .friction = 1, .sample = 1};
    if (sim_step(&s, &ctl)) {
        fprintf(stderr, "mpi_observables: sim_step failed: %s\n", s.fault_text);
        par_abort(1);
    }
    const int nb = s.sample.n_bins;
    par_sum_i64(s.sample.v, s.sample.n_values);
    double *fab = calloc(3 * (size_t)nb, sizeof *fab);
    sample_values sv = {.fabric_count = fab, .fabric_fn = fab + nb, .fabric_ft = fab + 2 * nb};
    sample_finish(&s.sample, s.length_x, &sv);

    /* ---- expected, from the geometry ---- */
    const double y_lo = Y_BOT + c.bulk_margin, y_hi = Y_TOP - c.bulk_margin;
    const double area = L_X * (y_hi - y_lo);
    double sig[2][2] = {{0, 0}, {0, 0}};
    double *cnt = calloc((size_t)nb, sizeof *cnt), *sfn = calloc((size_t)nb, sizeof *sfn),
           *sft = calloc((size_t)nb, sizeof *sft);
    int contacts_bulk = 0, sliding_bulk = 0, pairs = 0;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double dx = x[j] - x[i], dy = y[j] - y[i];
            if (dx > L_X / 2) dx -= L_X; /* minimum image */
            if (dx < -L_X / 2) dx += L_X;
            double r = hypot(dx, dy), rs = all[i].a + all[j].a;
            if (r >= rs) continue;
            pairs++;
            double nx = dx / r, ny = dy / r, tx = -ny, ty = nx, delta = rs - r;
            double fn = kn * delta;
            double spring = (all[i].a * w[i] + all[j].a * w[j]) * dt; /* discs at rest: v_t = a_i w_i + a_j w_j */
            int slides = fabs(spring) * kt > mu * fn;
            if (slides) spring = copysign(mu * fn / kt, spring);
            double ft = -kt * spring; /* on i along t */
            /* force by i on j: minus the force on i, -fn n + ft t */
            double F[2] = {fn * nx - ft * tx, fn * ny - ft * ty}, l[2] = {dx, dy};
            double cy = y[i] + (all[i].a - 0.5 * delta) * ny;
            if (y[i] > y_lo && y[i] < y_hi) contacts_bulk++, sliding_bulk += slides;
            if (y[j] > y_lo && y[j] < y_hi) contacts_bulk++, sliding_bulk += slides;
            if (!(cy > y_lo && cy < y_hi)) continue;
            for (int a = 0; a < 2; a++)
                for (int b = 0; b < 2; b++) sig[a][b] -= F[a] * l[b] / area;
            double theta = atan2(ny, nx);
            if (theta < 0) theta += M_PI;
            int bin = (int)(theta / M_PI * nb);
            cnt[bin] += 1;
            sfn[bin] += fn;
            sft[bin] += ft;
        }
    int n_bulk = 0;
    double disc_area = 0;
    for (int i = 0; i < n; i++) {
        if (y[i] > y_lo && y[i] < y_hi) n_bulk++;
        double a = all[i].a;
        disc_area += M_PI * a * a - segment_beyond(a, y[i] - y_lo) - segment_beyond(a, y_hi - y[i]);
    }
    /* the configuration is what the comment says: 5 disc pairs, 8 contacts and 2
     * sliding ones of bulk discs, 11 bulk centres */
    if (pairs != 5 || contacts_bulk != 8 || sliding_bulk != 2 || n_bulk != 11) {
        fprintf(stderr, "mpi_observables: the hand-built configuration is not the intended one "
                        "(%d pairs, %d bulk contacts, %d sliding, %d bulk discs)\n",
                pairs, contacts_bulk, sliding_bulk, n_bulk);
        par_abort(1);
    }

    /* ---- compared ---- */
    /* each stress term is rounded to 2^-32 in fixed point: 4 terms, then / A */
    const double tol_sig = 4 * 0x1.0p-32 / area + 1e-13 * kn / area;
    check("sigma_xx", sv.sxx, sig[0][0], tol_sig);
    check("sigma_xy", sv.sxy, sig[0][1], tol_sig);
    check("sigma_yx", sv.syx, sig[1][0], tol_sig);
    check("sigma_yy", sv.syy, sig[1][1], tol_sig);
    check("P", sv.P, -sig[1][1], tol_sig);
    check("phi", sv.phi, disc_area / area, N_DISCS * 0x1.0p-32 / area); /* one fixed-point term a disc */
    check("N_bulk", sv.n_bulk, n_bulk, 0);
    check("Z", sv.Z, (double)contacts_bulk / n_bulk, 1e-15);
    check("Z_s", sv.Z_s, (double)sliding_bulk / n_bulk, 1e-15);
    check("chi_s", sv.Z > 0 ? sv.Z_s / sv.Z : 0, (double)sliding_bulk / contacts_bulk, 1e-15);
    for (int b = 0; b < nb; b++) {
        char name[32];
        snprintf(name, sizeof name, "fabric_count[%d]", b);
        check(name, sv.fabric_count[b], cnt[b], 0);
        if (cnt[b] == 0) continue;
        snprintf(name, sizeof name, "fabric_fn[%d]", b);
        check(name, sv.fabric_fn[b], sfn[b] / cnt[b], 1e-13 * kn);
        snprintf(name, sizeof name, "fabric_ft[%d]", b);
        check(name, sv.fabric_ft[b], sft[b] / cnt[b], 1e-13 * kn);
    }
    /* K and M overlap their wall disc by 0.1 along y, at rest: the discs
     * push the bottom wall down and the top wall up with k_n 0.1 each */
    const double f_wall = kn * (1.0 - 0.9);
    check("wall bottom f_x", s.wall_force[0], 0.0, 0x1.0p-32);
    check("wall bottom f_y", s.wall_force[1], -f_wall, 1e-12 * kn);
    check("wall top f_x", s.wall_force[2], 0.0, 0x1.0p-32);
    check("wall top f_y", s.wall_force[3], f_wall, 1e-12 * kn);
    check("P_wall", (s.wall_force[3] - s.wall_force[1]) / (2 * L_X), f_wall / L_X, 1e-12 * kn);
    /* the tangential case is the intended one: A-B sticks, C-D slides */
    check("fabric_ft[0] (A-B, sticks)", sv.fabric_ft[0], -0.25 * mu * kn * 0.1, 1e-12 * kn);

    if (par_rank() == 0) printf("observables: %d failures on %d ranks\n", failures, par_size());
    free(fab);
    free(cnt);
    free(sfn);
    free(sft);
    sim_free(&s);
    par_finalize();
    return failures ? 1 : 0;
}
