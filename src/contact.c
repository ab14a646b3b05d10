/* contact.c: pair force law and the loop over neighbour lists. */
#include "contact.h"

#include <math.h>
#include <string.h>

#include "fixedpoint.h"
#include "geometry.h"

int contact_pair(const contact_params *p, double dx, double dy, double ai, double aj,
                 double vxi, double vyi, double wi, double vxj, double vyj, double wj,
                 double *xi, pair_force *out)
{
    double r2 = dx * dx + dy * dy, rs = ai + aj;
    if (r2 >= rs * rs) {
        if (xi) *xi = 0.0; /* the contact opened: its spring is deleted */
        return 0;
    }
    double r = sqrt(r2), inv_r = 1.0 / r;
    double nx = dx * inv_r, ny = dy * inv_r;
    double delta = rs - r;
    double fn = p->kn * delta;
    double fx = -fn * nx, fy = -fn * ny, ft = 0.0;
    int sliding = 0;
    if (xi) {
        double tx = -ny, ty = nx;
        double vt = (vxi - vxj) * tx + (vyi - vyj) * ty + (ai * wi + aj * wj);
        double s = *xi + vt * p->dt;
        double cap = (p->mu_p / p->kt) * fn;
        if (fabs(s) > cap) {
            s = copysign(cap, s);
            sliding = 1;
        }
        *xi = s;
        ft = -p->kt * s; /* tangential force on i along t */
        fx += ft * tx;
        fy += ft * ty;
    }
    out->fx = fx;
    out->fy = fy;
    out->torque_i = ai * ft;
    out->torque_j = aj * ft;
    out->delta = delta;
    out->nx = nx;
    out->ny = ny;
    out->fn = fn;
    out->ft = ft;
    out->sliding = sliding;
    return 1;
}

static void record_fault(contact_result *res, int kind, int64_t gid, double value)
{
    if (res->n_faults < CONTACT_MAX_FAULTS) {
        res->fault_gid[res->n_faults] = gid;
        res->fault_value[res->n_faults] = value;
        res->fault_kind[res->n_faults] = kind;
    }
    res->n_faults++;
}

/* Entries k_begin..k_end-1 of owned disc i, one by one, added to f (fx, fy,
 * torque); sample steps also add the bulk sums. */
static inline void entries_scalar(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                           sample_accum *sample, contact_result *res, int i, int k_begin,
                           int k_end, double f[3])
{
    const double L = p->length_x;
    double *restrict xi_all = p->friction ? nl->xi : NULL;
    const double *restrict X = d->x, *restrict Y = d->y;
    const double xi_ = d->x[i], yi = d->y[i], ai = d->rad[i];
    const double vxi = d->vx[i], vyi = d->vy[i], wi = d->w[i];
    const int64_t gi = d->gid[i];
    const int in_bulk = sample && yi > sample->y_lo && yi < sample->y_hi;
    double fx = f[0], fy = f[1], tq = f[2]; /* locals: f could alias res or sample */
    int64_t n_contacts = 0;
    for (int k = k_begin; k < k_end; k++) {
        int j = nl->idx[k];
        double dx = periodic_dx(X[j] - xi_, L), dy = Y[j] - yi;
        pair_force pf;
        if (!contact_pair(p, dx, dy, ai, d->rad[j], vxi, vyi, wi, d->vx[j], d->vy[j], d->w[j],
                          xi_all ? &xi_all[k] : NULL, &pf))
            continue;
        fx += pf.fx;
        fy += pf.fy;
        tq += pf.torque_i;
        n_contacts++;
        if (pf.delta > res->max_overlap) res->max_overlap = pf.delta;
        if (pf.delta > p->max_overlap) record_fault(res, 1, gi, pf.delta);
        int64_t gj = d->gid[j];
        int is_wall = gj >= p->first_wall_gid;
        if (is_wall) {
            int w = gj >= p->first_top_gid ? 2 : 0; /* force by i on the wall: -f */
            res->wall_force[w] += fixed_from_double(-pf.fx, &res->overflow);
            res->wall_force[w + 1] += fixed_from_double(-pf.fy, &res->overflow);
        }
        if (sample) {
            if (in_bulk) {
                sample->v[ACC_CONTACTS] += 1;
                sample->v[ACC_SLIDING] += pf.sliding;
            }
            if (gi < gj) { /* each contact once; walls are never owners */
                double cy = yi + (ai - 0.5 * pf.delta) * pf.ny;
                sample_add_pair(sample, -pf.fx, -pf.fy, dx, dy, cy, pf.nx, pf.ny, pf.fn, pf.ft);
            }
        }
    }
    f[0] = fx;
    f[1] = fy;
    f[2] = tq;
    res->n_contacts += n_contacts;
}

/* Stores disc i's sums; a non-finite one is a fault. */
static inline void store_disc(disc_arrays *d, contact_result *res, int i, const double f[3])
{
    /* x - x is 0 for finite x and NaN otherwise: one test for all three */
    if (!((f[0] - f[0]) + (f[1] - f[1]) + (f[2] - f[2]) == 0)) record_fault(res, 2, d->gid[i], f[0]);
    d->fx[i] = f[0];
    d->fy[i] = f[1];
    d->tq[i] = f[2];
}

/* The stepping kernel (every step that does not sample): the arithmetic of
 * contact_pair without data-dependent branches.  Whether a list entry is in
 * contact is a 0/1 factor on its force (an entry out of contact adds a zero,
 * which leaves the sum unchanged, and resets its spring), and the Coulomb cap
 * is a min/max: the sliding test of the scalar loop mispredicts about one
 * contact in three, the contact test one entry in two.  Same bits as
 * the sampling loop, entries_scalar (tested).  Wall partners have the largest ids, so they
 * close each disc's list; they go through the scalar path, which also adds
 * their force to the walls' fixed-point sums. */

/* Disc i's data and the parameters, shared by the one- and two-entry steps. */
typedef struct {
    const double *restrict X, *restrict Y, *restrict R, *restrict VX, *restrict VY, *restrict W;
    const int *restrict idx;
    double *restrict xi; /* NULL when frictionless */
    double L, inv_L, kn, kt, dt, mu_over_kt;
    double x, y, a, vx, vy, aw; /* aw: a_i w_i */
} stepping_ctx;

/* Running sums of disc i, in list order. */
typedef struct {
    double fx, fy, tq, dmax;
    int n_on;
} stepping_sums;

/* One list entry k (the reference arithmetic; the two-entry step below
 * performs the same operations in the same order, lane by lane). */
static inline void stepping_entry(const stepping_ctx *c, int k, stepping_sums *s)
{
    const int j = c->idx[k];
    double dx = c->X[j] - c->x;
    dx = dx - c->L * rint(dx * c->inv_L);
    const double dy = c->Y[j] - c->y, rs = c->a + c->R[j];
    const double r2 = dx * dx + dy * dy;
    const int touching = r2 < rs * rs;
    const double on = touching; /* 1 in contact, else 0: a factor, not a branch */
    const double r = sqrt(r2), inv_r = 1.0 / r;
    const double nx = dx * inv_r, ny = dy * inv_r;
    const double delta = rs - r, fn = c->kn * delta;
    double fxk = -fn * nx, fyk = -fn * ny, ft = 0.0;
    if (c->xi) { /* the same for every entry: predicted */
        const double tx = -ny, ty = nx;
        const double vt = (c->vx - c->VX[j]) * tx + (c->vy - c->VY[j]) * ty + (c->aw + c->R[j] * c->W[j]);
        double sp = c->xi[k] + vt * c->dt;
        const double cap = c->mu_over_kt * fn;
        sp = cap < sp ? cap : sp; /* minsd/maxsd: copysign(cap, sp) when |sp| > cap */
        sp = -cap > sp ? -cap : sp;
        sp *= on; /* out of contact: the spring is deleted */
        c->xi[k] = sp;
        ft = -c->kt * sp;
        fxk += ft * tx;
        fyk += ft * ty;
    }
    s->fx += fxk * on;
    s->fy += fyk * on;
    s->tq += c->a * ft;
    const double dk = delta * on;
    s->dmax = dk > s->dmax ? dk : s->dmax;
    s->n_on += touching;
}

#ifdef __SSE4_1__
#include <smmintrin.h>

static inline __m128d gather2(const double *restrict a, int j0, int j1)
{
    return _mm_loadh_pd(_mm_load_sd(a + j0), a + j1);
}

/* Adds lane 0, then lane 1, to *sum: the scalar loop's order. */
static inline void add_lanes(double *sum, __m128d v)
{
    *sum += _mm_cvtsd_f64(v);
    *sum += _mm_cvtsd_f64(_mm_unpackhi_pd(v, v));
}

/* Entries k and k+1 side by side in the two lanes of SSE2 registers: the
 * operations of stepping_entry in its order, each IEEE-exact per lane, so
 * the same bits.  It halves the arithmetic instructions and the length of
 * the dependency chains per entry (sqrt, divide) that bound the scalar loop. */
static inline void stepping_two_entries(const stepping_ctx *c, int k, stepping_sums *s)
{
    const int j0 = c->idx[k], j1 = c->idx[k + 1];
    const __m128d one = _mm_set1_pd(1.0), sign = _mm_set1_pd(-0.0);
    __m128d dx = _mm_sub_pd(gather2(c->X, j0, j1), _mm_set1_pd(c->x));
    dx = _mm_sub_pd(dx, _mm_mul_pd(_mm_set1_pd(c->L),
                                   _mm_round_pd(_mm_mul_pd(dx, _mm_set1_pd(c->inv_L)), _MM_FROUND_CUR_DIRECTION)));
    const __m128d dy = _mm_sub_pd(gather2(c->Y, j0, j1), _mm_set1_pd(c->y));
    const __m128d Rj = gather2(c->R, j0, j1);
    const __m128d rs = _mm_add_pd(_mm_set1_pd(c->a), Rj);
    const __m128d r2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
    const __m128d touching = _mm_cmplt_pd(r2, _mm_mul_pd(rs, rs));
    const __m128d on = _mm_and_pd(touching, one);
    const __m128d r = _mm_sqrt_pd(r2), inv_r = _mm_div_pd(one, r);
    const __m128d nx = _mm_mul_pd(dx, inv_r), ny = _mm_mul_pd(dy, inv_r);
    const __m128d delta = _mm_sub_pd(rs, r), fn = _mm_mul_pd(_mm_set1_pd(c->kn), delta);
    const __m128d mfn = _mm_xor_pd(fn, sign);
    __m128d fxk = _mm_mul_pd(mfn, nx), fyk = _mm_mul_pd(mfn, ny), ft = _mm_setzero_pd();
    if (c->xi) {
        const __m128d tx = _mm_xor_pd(ny, sign), ty = nx;
        const __m128d vt = _mm_add_pd(
            _mm_add_pd(_mm_mul_pd(_mm_sub_pd(_mm_set1_pd(c->vx), gather2(c->VX, j0, j1)), tx),
                       _mm_mul_pd(_mm_sub_pd(_mm_set1_pd(c->vy), gather2(c->VY, j0, j1)), ty)),
            _mm_add_pd(_mm_set1_pd(c->aw), _mm_mul_pd(Rj, gather2(c->W, j0, j1))));
        __m128d sp = _mm_add_pd(_mm_loadu_pd(c->xi + k), _mm_mul_pd(vt, _mm_set1_pd(c->dt)));
        const __m128d cap = _mm_mul_pd(_mm_set1_pd(c->mu_over_kt), fn);
        sp = _mm_min_pd(cap, sp);                      /* cap < sp ? cap : sp */
        sp = _mm_max_pd(_mm_xor_pd(cap, sign), sp);    /* -cap > sp ? -cap : sp */
        sp = _mm_mul_pd(sp, on);
        _mm_storeu_pd(c->xi + k, sp);
        ft = _mm_mul_pd(_mm_set1_pd(-c->kt), sp);
        fxk = _mm_add_pd(fxk, _mm_mul_pd(ft, tx));
        fyk = _mm_add_pd(fyk, _mm_mul_pd(ft, ty));
    }
    add_lanes(&s->fx, _mm_mul_pd(fxk, on));
    add_lanes(&s->fy, _mm_mul_pd(fyk, on));
    add_lanes(&s->tq, _mm_mul_pd(_mm_set1_pd(c->a), ft));
    const __m128d dk = _mm_mul_pd(delta, on);
    const double dk0 = _mm_cvtsd_f64(dk), dk1 = _mm_cvtsd_f64(_mm_unpackhi_pd(dk, dk));
    s->dmax = dk0 > s->dmax ? dk0 : s->dmax;
    s->dmax = dk1 > s->dmax ? dk1 : s->dmax;
    const int mask = _mm_movemask_pd(touching);
    s->n_on += (mask & 1) + (mask >> 1);
}
#endif

static void disc_forces_stepping(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                                 contact_result *res, int i)
{
    const stepping_ctx c = {
        .X = d->x, .Y = d->y, .R = d->rad, .VX = d->vx, .VY = d->vy, .W = d->w, .idx = nl->idx,
        .xi = p->friction ? nl->xi : NULL, .L = p->length_x, .inv_L = 1.0 / p->length_x,
        .kn = p->kn, .kt = p->kt, .dt = p->dt, .mu_over_kt = p->mu_p / p->kt,
        .x = d->x[i], .y = d->y[i], .a = d->rad[i], .vx = d->vx[i], .vy = d->vy[i],
        .aw = d->rad[i] * d->w[i]};
    const int *idx = nl->idx;
    const int k0 = nl->start[i], k1 = nl->start[i + 1];
    int kw = k1; /* first wall entry */
    while (kw > k0 && d->gid[idx[kw - 1]] >= p->first_wall_gid) kw--;
    stepping_sums s = {0, 0, 0, 0, 0};
    int k = k0;
#ifdef __SSE4_1__
    for (; k + 1 < kw; k += 2) stepping_two_entries(&c, k, &s);
#endif
    for (; k < kw; k++) stepping_entry(&c, k, &s);
    res->n_contacts += s.n_on;
    if (s.dmax > res->max_overlap) res->max_overlap = s.dmax;
    if (s.dmax > p->max_overlap) /* name the contacts (rare: the run stops) */
        for (k = k0; k < kw; k++) {
            int j = idx[k];
            double dx = periodic_dx(c.X[j] - c.x, c.L), dy = c.Y[j] - c.y, rs = c.a + c.R[j];
            double delta = rs - sqrt(dx * dx + dy * dy);
            if (dx * dx + dy * dy < rs * rs && delta > p->max_overlap) record_fault(res, 1, d->gid[i], delta);
        }
    double f[3] = {s.fx, s.fy, s.tq};
    if (kw < k1) entries_scalar(d, nl, p, NULL, res, i, kw, k1, f); /* the wall partners */
    store_disc(d, res, i, f);
}

void contact_forces(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                    sample_accum *sample, contact_result *res)
{
    memset(res, 0, sizeof *res);
    const contact_params P = *p; /* a local copy: no aliasing with the arrays written below */
    if (!sample && P.branch_free)
        for (int i = 0; i < d->n_owned; i++) disc_forces_stepping(d, nl, &P, res, i);
    else
        for (int i = 0; i < d->n_owned; i++) {
            double f[3] = {0, 0, 0};
            entries_scalar(d, nl, &P, sample, res, i, nl->start[i], nl->start[i + 1], f);
            store_disc(d, res, i, f);
        }
}

void contact_forces_brute_force(const disc_arrays *d, const contact_params *p, double *fx,
                                double *fy, double *tq)
{
    int n_local = discs_n_local(d);
    for (int i = 0; i < d->n_owned; i++) {
        fx[i] = fy[i] = tq[i] = 0;
        for (int j = 0; j < n_local; j++) {
            if (j == i || d->gid[j] == d->gid[i]) continue; /* i's own periodic ghost too */
            int dup = 0; /* one image per partner */
            for (int q = 0; q < j; q++) dup |= q != i && d->gid[q] == d->gid[j];
            if (dup) continue;
            double dx = periodic_dx(d->x[j] - d->x[i], p->length_x), dy = d->y[j] - d->y[i];
            double xi = 0;
            pair_force pf;
            if (!contact_pair(p, dx, dy, d->rad[i], d->rad[j], d->vx[i], d->vy[i], d->w[i],
                              d->vx[j], d->vy[j], d->w[j], p->friction ? &xi : NULL, &pf))
                continue;
            fx[i] += pf.fx;
            fy[i] += pf.fy;
            tq[i] += pf.torque_i;
        }
    }
}
