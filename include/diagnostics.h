/* diagnostics.h: microstructure and reversibility diagnostics
 * (docs/diagnostics.md).
 *
 * Two layers.  The kernels (diag_*) are pure functions of gid-sorted
 * arrays and know nothing of ranks or files: they are what the unit tests
 * call.  The run layer (diag_run_*, src/diagnostics_run.c) gathers the
 * discs it needs on rank 0 through par_gather_bytes, calls the kernels
 * there, appends psi_6 columns to timeseries.h5 and writes
 * OUTPUT_DIR/diagnostics.h5.  Everything is computed from gathered,
 * gid-sorted data, so every number is the same on any rank count. */
#ifndef SHEARCELL_DIAGNOSTICS_H
#define SHEARCELL_DIAGNOSTICS_H

#include <complex.h>
#include <stdint.h>

#include "config.h"

/* ---------------------------------------------------------------- S(k), g(r) */

/* Grid of the structure factor over a periodic length lx and a
 * non-periodic bulk height hb: mx nodes along x, my + 1 along y (zero
 * padded to 2 my for the FFT), so kx = 2 pi i / lx and ky = pi m / hb. */
typedef struct {
    int mx, my;          /* S_k has mx * (my + 1) entries, kx ascending (fft-shifted), then ky */
    int n_radial;        /* bins of S(|k|) over (0, k_max], width dk */
    double dk, k_max;
    double *work;        /* FFTW input, mx * 2 my */
    void *out;           /* fftw_complex, mx * (my + 1) */
    void *plan;          /* fftw_plan */
} diag_sk_plan;

void diag_sk_plan_init(diag_sk_plan *p, double lx, double hb, double grid);
void diag_sk_plan_free(diag_sk_plan *p);
/* S(k) of n centres (x in [0, lx) or any image, y in [y_lo, y_hi]):
 * Hann window in y, cloud-in-cell deposit, windowed mean subtracted,
 * deconvolved, S = |rho_k|^2 / sum w_j^2.  S_k: mx * (my + 1);
 * S_radial, radial_count: n_radial (modes per bin, k = 0 excluded);
 * kx (mx), ky (my + 1) get the wave vectors.  Returns the number of
 * centres used (those inside [y_lo, y_hi]). */
int diag_structure_factor(diag_sk_plan *p, int n, const double *x, const double *y, double lx,
                          double y_lo, double y_hi, double *S_k, double *S_radial,
                          double *radial_count, double *kx, double *ky);
/* Pair correlation of the centres inside [y_lo, y_hi] (x periodic), bins
 * of width dr up to n_r * dr, normalised by the ideal-gas count in the
 * same strip (exact edge correction, docs/diagnostics.md). */
void diag_pair_correlation(int n, const double *x, const double *y, double lx, double y_lo,
                           double y_hi, int n_r, double dr, double *g);

/* ---------------------------------------------------------------- psi_6 */

typedef struct {
    double global;   /* |<psi_6,i>| over the target discs */
    double local;    /* <|psi_6,i|> */
    double hexatic;  /* fraction with |psi_6,i| > threshold */
    int n_targets;
} diag_psi6_result;

/* psi_6,i = (1/n_i) sum_j exp(6 i theta_ij) over the Gabriel neighbours j
 * of i (no other centre strictly inside the circle on the diameter ij)
 * closer than cutoff, among all n centres; targets are the centres with
 * y in [y_lo, y_hi].  psi_i (may be NULL) gets psi_6,i of every centre
 * (0 for non-targets and discs without neighbours). */
diag_psi6_result diag_psi6(int n, const double *x, const double *y, double lx, double y_lo,
                           double y_hi, double cutoff, double threshold, double complex *psi_i);

/* ---------------------------------------------------------------- reversibility */

typedef struct {
    double msd;              /* <|dr - affine|^2> over tracked discs (d^2) */
    double return_fraction;  /* fraction with |dr - affine| < tolerance */
    double d2min_mean, d2min_max; /* Falk-Langer D2_min / n_neighbours (d^2) */
    int n_tracked, n_d2min;
} diag_strobe_result;

/* Displacement between a reference (x0, y0; x unwrapped) and a later
 * state (x1, y1) of the same n discs in the same (gid) order.  The imposed
 * affine displacement dgamma (y0 - y_mid0) is subtracted from dx.  Tracked:
 * discs with y0 in [y_lo, y_hi].  D2_min: neighbours with centre distance
 * below cutoff at the reference (minimum image), best-fit affine E. */
diag_strobe_result diag_strobe(int n, const double *x0, const double *y0, const double *x1,
                               const double *y1, double lx, double y_lo, double y_hi,
                               double dgamma, double y_mid0, double tolerance, double cutoff);

/* ---------------------------------------------------------------- harmonics */

typedef struct {
    double eta_prime, eta_dprime;   /* MODEL.md definitions over this period's samples */
    double complex sigma_c[4];      /* (2/spp) FFT(sigma)[n], n = 0..3 (c0: twice the mean) */
    double complex P_c[4];
    double sigma_I3_I1, P_I3_I1, P_mean;
} diag_harmonics_result;

/* spp evenly spaced samples of one period (spp >= 8). */
diag_harmonics_result diag_harmonics(int spp, const double *sigma, const double *P,
                                     const double *gamma, const double *gdot, double omega);

#endif
