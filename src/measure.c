/* measure.c: stress, packing fraction, contact numbers and fabric. */
#include "measure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "fixedpoint.h"
#include "geometry.h"

void sample_init(sample_accum *s, int n_bins)
{
    memset(s, 0, sizeof *s);
    s->n_bins = n_bins;
    s->n_values = ACC_FABRIC + 3 * n_bins;
    s->v = sc_calloc((size_t)s->n_values, sizeof *s->v);
}

void sample_free(sample_accum *s)
{
    free(s->v);
    memset(s, 0, sizeof *s);
}

void sample_clear(sample_accum *s, double y_lo, double y_hi)
{
    memset(s->v, 0, (size_t)s->n_values * sizeof *s->v);
    s->y_lo = y_lo;
    s->y_hi = y_hi;
    s->overflow = 0;
}

void sample_add_pair(sample_accum *s, double fx, double fy, double lx, double ly, double cy,
                     double nx, double ny, double fn, double ft)
{
    if (!(cy > s->y_lo && cy < s->y_hi)) return;
    s->v[ACC_SXX] += fixed_from_double(fx * lx, &s->overflow);
    s->v[ACC_SXY] += fixed_from_double(fx * ly, &s->overflow);
    s->v[ACC_SYX] += fixed_from_double(fy * lx, &s->overflow);
    s->v[ACC_SYY] += fixed_from_double(fy * ly, &s->overflow);
    /* n and -n are one contact: fold the angle into [0, pi) */
    double theta = atan2(ny, nx);
    if (theta < 0) theta += M_PI;
    int b = (int)(theta / M_PI * s->n_bins);
    if (b < 0) b = 0;
    if (b >= s->n_bins) b = s->n_bins - 1;
    s->v[ACC_FABRIC + b] += 1;
    s->v[ACC_FABRIC + s->n_bins + b] += fixed_from_double(fn, &s->overflow);
    s->v[ACC_FABRIC + 2 * s->n_bins + b] += fixed_from_double(ft, &s->overflow);
}

void sample_add_discs(sample_accum *s, const disc_arrays *d)
{
    for (int i = 0; i < d->n_owned; i++) {
        double a = d->rad[i];
        if (d->y[i] + a <= s->y_lo || d->y[i] - a >= s->y_hi) continue;
        s->v[ACC_AREA] += fixed_from_double(disc_area_between(d->y[i], a, s->y_lo, s->y_hi),
                                            &s->overflow);
        if (d->y[i] > s->y_lo && d->y[i] < s->y_hi) s->v[ACC_N_BULK] += 1;
    }
}

void sample_finish(const sample_accum *s, double length_x, sample_values *out)
{
    double area = length_x * (s->y_hi - s->y_lo);
    out->sxx = -fixed_to_double(s->v[ACC_SXX]) / area;
    out->sxy = -fixed_to_double(s->v[ACC_SXY]) / area;
    out->syx = -fixed_to_double(s->v[ACC_SYX]) / area;
    out->syy = -fixed_to_double(s->v[ACC_SYY]) / area;
    out->P = -out->syy;
    out->phi = fixed_to_double(s->v[ACC_AREA]) / area;
    double nb = (double)s->v[ACC_N_BULK];
    out->n_bulk = nb;
    out->Z = nb > 0 ? (double)s->v[ACC_CONTACTS] / nb : 0.0;
    out->Z_s = nb > 0 ? (double)s->v[ACC_SLIDING] / nb : 0.0;
    for (int b = 0; b < s->n_bins; b++) {
        double c = (double)s->v[ACC_FABRIC + b];
        out->fabric_count[b] = c;
        out->fabric_fn[b] = c > 0 ? fixed_to_double(s->v[ACC_FABRIC + s->n_bins + b]) / c : 0.0;
        out->fabric_ft[b] = c > 0 ? fixed_to_double(s->v[ACC_FABRIC + 2 * s->n_bins + b]) / c : 0.0;
    }
}
