/* measure.h: bulk-region observables of one sample (MODEL.md "Measurement").
 *
 * Every per-rank partial sum is a fixed-point or integer int64 in one flat
 * array, so a sample costs one exact reduction and is the same on any
 * number of ranks. */
#ifndef SHEARCELL_MEASURE_H
#define SHEARCELL_MEASURE_H

#include <stdint.h>

#include "discs.h"

enum {
    ACC_SXX = 0, ACC_SXY, ACC_SYX, ACC_SYY, /* sum over contacts of f_a l_b (fixed point) */
    ACC_CONTACTS,   /* contacts of discs whose centre is in the bulk (each disc counts its own) */
    ACC_SLIDING,    /* of which sliding */
    ACC_N_BULK,     /* disc centres in the bulk */
    ACC_AREA,       /* disc area inside the bulk (fixed point) */
    ACC_FABRIC      /* then n_bins counts, n_bins normal-force sums, n_bins tangential sums */
};

typedef struct {
    double y_lo, y_hi;  /* bulk region */
    int n_bins;
    int n_values;
    int64_t *v;
    int overflow;       /* a term too large for fixed point: numerical trouble */
} sample_accum;

void sample_init(sample_accum *s, int n_bins);
void sample_free(sample_accum *s);
void sample_clear(sample_accum *s, double y_lo, double y_hi);
/* Adds one contact seen once per pair: force f exerted by i on j, l = r_j - r_i,
 * contact point height cy, normal n (i to j), signed tangential force ft. */
void sample_add_pair(sample_accum *s, double fx, double fy, double lx, double ly, double cy,
                     double nx, double ny, double fn, double ft);
/* Adds disc-centred quantities (area cut by the region, centre count). */
void sample_add_discs(sample_accum *s, const disc_arrays *d);

/* One reduced sample as stored in the time series. */
typedef struct {
    double sxx, sxy, syx, syy, P, phi, Z, Z_s, n_bulk;
    double *fabric_count, *fabric_fn, *fabric_ft; /* n_bins each (caller's storage) */
} sample_values;

/* Converts reduced sums to observables over region area length_x * (y_hi - y_lo). */
void sample_finish(const sample_accum *s, double length_x, sample_values *out);

#endif
