/* contact.c: pair force law and the loop over neighbour lists. */
#include "contact.h"

#include <math.h>
#include <string.h>

#include "error.h"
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

contact_params contact_params_from_config(const sc_config *c, double dt)
{
    const double kn = config_kn(c);
    return (contact_params){
        .kn = kn,
        .kt = c->kt_over_kn * kn,
        .mu_p = c->mu_p,
        .dt = dt,
        .length_x = c->length_x,
        .friction = c->mu_p > 0,
        .first_wall_gid = INT64_MAX,
        .first_top_gid = INT64_MAX,
        .max_overlap = c->max_overlap,
    };
}

contact_state contact_stored_state(const contact_params *p, double delta, const double *xi)
{
    const double fn = p->kn * delta;
    if (!xi || !(p->mu_p > 0)) return (contact_state){fn, 0.0, 0};
    /* The spring was capped at the positions before the step's move; here fn is
     * the one after it, so a sliding spring sits at the limit only to within
     * rounding of the overlap's change: relative 1e-9 counts as at the limit. */
    double s = *xi;
    const double cap = p->mu_p * fn / p->kt;
    const int sliding = fabs(s) >= cap * (1.0 - 1e-9);
    if (fabs(s) > cap) s = copysign(cap, s);
    return (contact_state){fn, -p->kt * s, sliding};
}

static void record_fault(contact_result *res, fault_type kind, int64_t gid, double value)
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
        if (pf.delta > p->max_overlap) record_fault(res, FAULT_OVERLAP, gi, pf.delta);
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

/* Stores disc i's sums at out[0..2][q]; a non-finite one is a fault. */
static inline void store_sums(const disc_arrays *d, contact_result *res, int i, const double f[3],
                              double *const out[3], int q)
{
    /* x - x is 0 for finite x and NaN otherwise: one test for all three */
    if (!((f[0] - f[0]) + (f[1] - f[1]) + (f[2] - f[2]) == 0)) record_fault(res, FAULT_NONFINITE_FORCE, d->gid[i], f[0]);
    out[0][q] = f[0];
    out[1][q] = f[1];
    out[2][q] = f[2];
}

/* Stores disc i's sums in d->fx, fy, tq. */
static inline void store_disc(disc_arrays *d, contact_result *res, int i, const double f[3])
{
    double *const out[3] = {d->fx, d->fy, d->tq};
    store_sums(d, res, i, f, out, i);
}

/* The stepping kernel (every step that does not sample), in two passes.
 * Pass 1 evaluates each pair of the half list once (neighbor.h): the
 * arithmetic of contact_pair without data-dependent branches, whether the
 * pair is in contact being a 0/1 factor on its force (out of contact it adds
 * a zero, which leaves a sum unchanged, and resets the spring) and the
 * Coulomb cap a min/max: the sampling loop's branches mispredict about one
 * contact in three and one entry in two in dense packings.  Seen from j the
 * pair has n -> -n, t -> -t and the same v_t, spring and f_t, so its force on
 * j is exactly -f (every operation is sign-symmetric) and both spring copies
 * get the same value.  Pass 2 sums each disc's entries in its list's
 * partner-id order, as the sampling loop does: the same bits (tested).  Wall
 * partners close each list and go through the scalar path, which also adds
 * their force to the walls' fixed-point sums.  Both passes run block by
 * block (stepping_kernel below). */

typedef struct {
    const double *restrict X, *restrict Y, *restrict R, *restrict VX, *restrict VY, *restrict W;
    const int *restrict pi, *restrict pj, *restrict pk, *restrict pm;
    double *restrict xi; /* NULL when frictionless */
    double *restrict fxy, *restrict ft; /* per pair of the block, from the block's first ring slot: (fx, fy) on i, f_t */
    int p0;                             /* the block's first pair */
    double L, inv_L, kn, kt, dt, mu_over_kt;
} pair_ctx;

/* Pair p (the reference arithmetic; the two-pair step below performs the
 * same operations in the same order, lane by lane).  `mirrored`: the pair
 * has a spring copy in j's list too (a constant: the half list puts these
 * pairs first in each block).  Returns the overlap (0 out of contact);
 * counts a contact. */
static inline double stepping_pair(const pair_ctx *c, int p, int mirrored, int64_t *n_on)
{
    const int i = c->pi[p], j = c->pj[p];
    double dx = c->X[j] - c->X[i];
    dx = dx - c->L * rint(dx * c->inv_L);
    const double dy = c->Y[j] - c->Y[i], rs = c->R[i] + c->R[j];
    const double r2 = dx * dx + dy * dy;
    const int touching = r2 < rs * rs;
    const double on = touching; /* 1 in contact, else 0: a factor, not a branch */
    const double r = sqrt(r2), inv_r = 1.0 / r;
    const double nx = dx * inv_r, ny = dy * inv_r;
    const double delta = rs - r, fn = c->kn * delta;
    double fxk = -fn * nx, fyk = -fn * ny, ft = 0.0;
    if (c->xi) { /* the same for every pair: predicted */
        const double tx = -ny, ty = nx;
        const double vt = (c->VX[i] - c->VX[j]) * tx + (c->VY[i] - c->VY[j]) * ty +
                          (c->R[i] * c->W[i] + c->R[j] * c->W[j]);
        double sp = c->xi[c->pk[p]] + vt * c->dt;
        const double cap = c->mu_over_kt * fn;
        sp = cap < sp ? cap : sp; /* minsd/maxsd: copysign(cap, sp) when |sp| > cap */
        sp = -cap > sp ? -cap : sp;
        sp *= on; /* out of contact: the spring is deleted */
        c->xi[c->pk[p]] = sp;
        if (mirrored) c->xi[c->pm[p]] = sp;
        ft = -c->kt * sp;
        fxk += ft * tx;
        fyk += ft * ty;
    }
    const int slot = p - c->p0;
    c->fxy[2 * slot] = fxk * on;
    c->fxy[2 * slot + 1] = fyk * on;
    c->ft[slot] = ft;
    *n_on += touching;
    return delta * on;
}

#ifdef __SSE4_1__
#include <smmintrin.h>

static inline __m128d gather2(const double *restrict a, int j0, int j1)
{
    return _mm_loadh_pd(_mm_load_sd(a + j0), a + j1);
}

/* Pairs p and p+1 side by side in the two lanes of SSE2 registers: the
 * operations of stepping_pair in its order, each IEEE-exact per lane, so the
 * same bits, with two independent dependency chains (sqrt, divide).  Adds
 * the overlaps into *dmax (max) and the contacts into *n_on (-1 per lane). */
static inline void stepping_two_pairs(const pair_ctx *c, int p, int mirrored, __m128d *dmax,
                                      __m128i *n_on)
{
    const int i0 = c->pi[p], i1 = c->pi[p + 1], j0 = c->pj[p], j1 = c->pj[p + 1];
    const __m128d one = _mm_set1_pd(1.0), sign = _mm_set1_pd(-0.0);
    const __m128d Ri = gather2(c->R, i0, i1), Rj = gather2(c->R, j0, j1);
    __m128d dx = _mm_sub_pd(gather2(c->X, j0, j1), gather2(c->X, i0, i1));
    dx = _mm_sub_pd(dx, _mm_mul_pd(_mm_set1_pd(c->L),
                                   _mm_round_pd(_mm_mul_pd(dx, _mm_set1_pd(c->inv_L)), _MM_FROUND_CUR_DIRECTION)));
    const __m128d dy = _mm_sub_pd(gather2(c->Y, j0, j1), gather2(c->Y, i0, i1));
    const __m128d rs = _mm_add_pd(Ri, Rj);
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
            _mm_add_pd(_mm_mul_pd(_mm_sub_pd(gather2(c->VX, i0, i1), gather2(c->VX, j0, j1)), tx),
                       _mm_mul_pd(_mm_sub_pd(gather2(c->VY, i0, i1), gather2(c->VY, j0, j1)), ty)),
            _mm_add_pd(_mm_mul_pd(Ri, gather2(c->W, i0, i1)), _mm_mul_pd(Rj, gather2(c->W, j0, j1))));
        const int k0 = c->pk[p], k1 = c->pk[p + 1];
        __m128d sp = _mm_add_pd(gather2(c->xi, k0, k1), _mm_mul_pd(vt, _mm_set1_pd(c->dt)));
        const __m128d cap = _mm_mul_pd(_mm_set1_pd(c->mu_over_kt), fn);
        sp = _mm_min_pd(cap, sp);                      /* cap < sp ? cap : sp */
        sp = _mm_max_pd(_mm_xor_pd(cap, sign), sp);    /* -cap > sp ? -cap : sp */
        sp = _mm_mul_pd(sp, on);
        _mm_storel_pd(c->xi + k0, sp);
        _mm_storeh_pd(c->xi + k1, sp);
        if (mirrored) {
            _mm_storel_pd(c->xi + c->pm[p], sp);
            _mm_storeh_pd(c->xi + c->pm[p + 1], sp);
        }
        ft = _mm_mul_pd(_mm_set1_pd(-c->kt), sp);
        fxk = _mm_add_pd(fxk, _mm_mul_pd(ft, tx));
        fyk = _mm_add_pd(fyk, _mm_mul_pd(ft, ty));
    }
    fxk = _mm_mul_pd(fxk, on);
    fyk = _mm_mul_pd(fyk, on);
    const int slot = p - c->p0;
    _mm_storeu_pd(c->fxy + 2 * slot, _mm_unpacklo_pd(fxk, fyk));
    _mm_storeu_pd(c->fxy + 2 * slot + 2, _mm_unpackhi_pd(fxk, fyk));
    _mm_storeu_pd(c->ft + slot, ft);
    *n_on = _mm_sub_epi64(*n_on, _mm_castpd_si128(touching));
    *dmax = _mm_max_pd(_mm_mul_pd(delta, on), *dmax);
}
#endif

/* Pass 1 over pairs [p0, p1).  Returns the number of contacts; the largest
 * overlap goes into *dmax (a max: order-free).  Inlined into each call with
 * its own `mirrored` constant, and c taken by value: gcc then keeps the
 * array bases and parameters in registers instead of reloading them from
 * memory that a spring store might alias. */
static inline __attribute__((always_inline)) int64_t stepping_pairs(const pair_ctx cv, int p0, int p1,
                                                                   int mirrored, double *dmax)
{
    const pair_ctx *c = &cv;
    int64_t n_on = 0;
    int q = p0;
#ifdef __SSE4_1__
    __m128d dmax2 = _mm_set1_pd(*dmax);
    __m128i n_on2 = _mm_setzero_si128();
    for (; q + 1 < p1; q += 2) stepping_two_pairs(c, q, mirrored, &dmax2, &n_on2);
    const double d0 = _mm_cvtsd_f64(dmax2), d1 = _mm_cvtsd_f64(_mm_unpackhi_pd(dmax2, dmax2));
    *dmax = d0 > d1 ? d0 : d1;
    n_on = _mm_cvtsi128_si64(n_on2) + _mm_cvtsi128_si64(_mm_unpackhi_epi64(n_on2, n_on2));
#endif
    for (; q < p1; q++) {
        const double dk = stepping_pair(c, q, mirrored, &n_on);
        *dmax = dk > *dmax ? dk : *dmax;
    }
    return n_on;
}

/* Pass 1 over block b's pairs; a mirrored pair's contact counts for both
 * discs.  Returns the block's largest overlap.  Not inlined: pass 1 needs
 * every register, and its own function gets them. */
static __attribute__((noinline)) double stepping_block_pairs(const pair_ctx *cp, const neighbor_list *nl,
                                                             int b, int64_t *n_contacts)
{
    pair_ctx c = *cp;
    c.p0 = nl->block_pair[b];
    c.fxy += 2 * (size_t)nl->block_slot[b];
    c.ft += nl->block_slot[b];
    double dmax = 0;
    *n_contacts += 2 * stepping_pairs(c, nl->block_pair[b], nl->block_single[b], 1, &dmax);
    *n_contacts += stepping_pairs(c, nl->block_single[b], nl->block_pair[b + 1], 0, &dmax);
    return dmax;
}

/* The overlaps of block b's pairs into the ring pair_delta, once a block
 * has an overlap fault: pass 2 then names the discs of each contact beyond
 * safety.max_overlap in its own order (the partners of earlier blocks may
 * have moved, so it cannot measure them).  Pairs of the blocks before the
 * first such block read 0: their overlaps were below the limit. */
static void block_overlaps(const disc_arrays *d, neighbor_list *nl, const contact_params *p, int b,
                           int *naming)
{
    if (!nl->pair_delta) nl->pair_delta = sc_realloc(NULL, (size_t)nl->n_slots * sizeof(double));
    if (!*naming) memset(nl->pair_delta, 0, (size_t)nl->n_slots * sizeof(double));
    *naming = 1;
    for (int q = nl->block_pair[b]; q < nl->block_pair[b + 1]; q++) {
        const int i = nl->pair_i[q], j = nl->pair_j[q];
        const double dx = periodic_dx(d->x[j] - d->x[i], p->length_x), dy = d->y[j] - d->y[i];
        const double rs = d->rad[i] + d->rad[j], r2 = dx * dx + dy * dy;
        nl->pair_delta[nl->block_slot[b] + (q - nl->block_pair[b])] = r2 < rs * rs ? rs - sqrt(r2) : 0.0;
    }
}

/* Pass 2 for owned discs [i0, i1): each disc's sums over its entries in list
 * order (a mirror entry adds -f: the pair's force on j), then its wall
 * partners, into d->fx, fy, tq. */
static inline __attribute__((always_inline)) void disc_sums_width(disc_arrays *d, neighbor_list *nl,
                                                                 const contact_params *p, int i0, int i1,
                                                                 int naming, double *const out[3],
                                                                 contact_result *res, const int width)
{
    const int *restrict ep = nl->entry_pair, *restrict start = nl->start, *restrict wall_start = nl->wall_start;
    const double *restrict fxy = nl->pair_f, *restrict pft = fxy + 2 * ((size_t)nl->n_slots + 1);
#ifdef __SSE4_1__
    const __m128d flip[2] = {_mm_setzero_pd(), _mm_set1_pd(-0.0)};
#endif
    for (int i = i0; i < i1; i++) {
        const int k0 = start[i], kw = wall_start[i], k1 = start[i + 1];
        const int *restrict ss = nl->sum_slot + (size_t)i * width;
        const double a = d->rad[i];
        double f[3] = {0, 0, 0};
#ifdef __SSE4_1__
        __m128d sum = _mm_setzero_pd(); /* (fx, fy): each lane adds in list order */
        for (int q = 0; q < width; q++) { /* the same count for every disc: no mispredicted exit */
            const int e = ss[q], s = e >> 1;
            sum = _mm_add_pd(sum, _mm_xor_pd(_mm_loadu_pd(fxy + 2 * s), flip[e & 1]));
            f[2] += a * pft[s];
        }
        for (int k = k0 + width; k < kw; k++) { /* the rest, for the few discs with more */
            const int e = ep[k], s = e >> 1;
            sum = _mm_add_pd(sum, _mm_xor_pd(_mm_loadu_pd(fxy + 2 * s), flip[e & 1]));
            f[2] += a * pft[s];
        }
        f[0] = _mm_cvtsd_f64(sum);
        f[1] = _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum));
#else
        for (int q = 0; q < width + (kw - k0 > width ? kw - k0 - width : 0); q++) {
            const int e = q < width ? ss[q] : ep[k0 + q], s = e >> 1;
            const double sg = e & 1 ? -1.0 : 1.0; /* exact */
            f[0] += sg * fxy[2 * s];
            f[1] += sg * fxy[2 * s + 1];
            f[2] += a * pft[s];
        }
#endif
        if (naming) /* the contacts beyond the limit (rare: the run stops) */
            for (int k = k0; k < kw; k++) {
                const double delta = nl->pair_delta[ep[k] >> 1];
                if (delta > p->max_overlap) record_fault(res, FAULT_OVERLAP, d->gid[i], delta);
            }
        if (kw < k1) entries_scalar(d, nl, p, NULL, res, i, kw, k1, f); /* the wall partners */
        store_sums(d, res, i, f, out, i - i0);
    }
}

/* Pass 2 with the table's width a constant for the common widths (the loop
 * over a disc's entries then unrolls); not inlined into the kernel, whose
 * registers pass 1 needs. */
#define DISC_SUMS_OF_WIDTH(W)                                                                      \
    static __attribute__((noinline)) void disc_sums_w##W(disc_arrays *d, neighbor_list *nl,         \
                                                         const contact_params *p, int i0, int i1,   \
                                                         int naming, double *const out[3],          \
                                                         contact_result *res)                       \
    {                                                                                              \
        disc_sums_width(d, nl, p, i0, i1, naming, out, res, W);                                    \
    }
DISC_SUMS_OF_WIDTH(3)
DISC_SUMS_OF_WIDTH(4)
DISC_SUMS_OF_WIDTH(5)
DISC_SUMS_OF_WIDTH(6)
DISC_SUMS_OF_WIDTH(7)

static void disc_sums_stepping(disc_arrays *d, neighbor_list *nl, const contact_params *p, int i0, int i1,
                               int naming, double *const out[3], contact_result *res)
{
    switch (nl->sum_width) {
    case 3: disc_sums_w3(d, nl, p, i0, i1, naming, out, res); break;
    case 4: disc_sums_w4(d, nl, p, i0, i1, naming, out, res); break;
    case 5: disc_sums_w5(d, nl, p, i0, i1, naming, out, res); break;
    case 6: disc_sums_w6(d, nl, p, i0, i1, naming, out, res); break;
    case 7: disc_sums_w7(d, nl, p, i0, i1, naming, out, res); break;
    default: disc_sums_width(d, nl, p, i0, i1, naming, out, res, nl->sum_width);
    }
}

/* The stepping kernel, block by block: a block's pairs (pass 1), then its
 * discs' sums (pass 2), and with a move the block's discs moved at once.  A
 * block's discs read pairs of that block and of recent ones only
 * (neighbor.h), so the pair forces live in a ring in the cache; every pair
 * that involves a disc belongs to its block or to an earlier one, so the
 * disc can move as soon as its block is summed, while its forces and
 * positions are still in the cache (one pass over the disc arrays per step
 * instead of three). */
static inline __attribute__((always_inline)) void stepping_kernel(disc_arrays *d, neighbor_list *nl,
                                                                 const contact_params *p, contact_move *move,
                                                                 contact_result *res)
{
    /* made after the rebuild has freed its history and grid: a lower peak */
    if (!nl->entry_pair) neighbor_build_pairs(nl, d->n_owned + d->n_ghost);
    const pair_ctx c = {
        .X = d->x, .Y = d->y, .R = d->rad, .VX = d->vx, .VY = d->vy, .W = d->w,
        .pi = nl->pair_i, .pj = nl->pair_j, .pk = nl->pair_k, .pm = nl->pair_m,
        .xi = p->friction ? nl->xi : NULL,
        .fxy = nl->pair_f, .ft = nl->pair_f + 2 * ((size_t)nl->n_slots + 1),
        .L = p->length_x, .inv_L = 1.0 / p->length_x, .kn = p->kn, .kt = p->kt, .dt = p->dt,
        .mu_over_kt = p->mu_p / p->kt};
    int naming = 0, bad = 0;
    double a2 = 0, e2 = 0;
    /* with a move, a block's sums are read once, by its move: they stay in
     * this buffer in L1 instead of d->fx, fy, tq (except in the one-block
     * fallback of a narrow strip) */
    double fbuf[3 * NEIGHBOR_BLOCK_DISCS];
    const int buffered = move && nl->block_discs <= NEIGHBOR_BLOCK_DISCS;
    for (int b = 0; b < nl->n_blocks; b++) {
        const double dmax = stepping_block_pairs(&c, nl, b, &res->n_contacts);
        if (dmax > res->max_overlap) res->max_overlap = dmax;
        if (dmax > p->max_overlap || naming) block_overlaps(d, nl, p, b, &naming);
        const int i0 = b * nl->block_discs, i1 = neighbor_block_end(nl, b);
        double *const out[3] = {buffered ? fbuf : d->fx + i0, buffered ? fbuf + NEIGHBOR_BLOCK_DISCS : d->fy + i0,
                                buffered ? fbuf + 2 * NEIGHBOR_BLOCK_DISCS : d->tq + i0};
        disc_sums_stepping(d, nl, p, i0, i1, naming, out, res);
        if (!move) continue;
        bad |= integrate_overdamped_range(d, &move->op, i0, i1, out[0], out[1], out[2]);
        double ab, eb;
        neighbor_largest_departure(i1 - i0, move->affine, d->x + i0, d->y + i0, d->x_build + i0,
                                   d->y_build + i0, &ab, &eb);
        a2 = ab > a2 ? ab : a2;
        e2 = eb > e2 ? eb : e2;
    }
    if (move) {
        move->a2 = a2;
        move->e2 = e2;
        move->result.n_faults = 0;
        if (bad) integrate_name_faults(d, &move->op, &move->result);
    }
}

void contact_forces(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                    sample_accum *sample, contact_result *res)
{
    memset(res, 0, sizeof *res);
    const contact_params P = *p; /* a local copy: no aliasing with the arrays written below */
    if (!sample && P.branch_free)
        stepping_kernel(d, nl, &P, NULL, res);
    else
        for (int i = 0; i < d->n_owned; i++) {
            double f[3] = {0, 0, 0};
            entries_scalar(d, nl, &P, sample, res, i, nl->start[i], nl->start[i + 1], f);
            store_disc(d, res, i, f);
        }
}

void contact_forces_and_move(disc_arrays *d, neighbor_list *nl, const contact_params *p,
                             contact_move *move, contact_result *res)
{
    memset(res, 0, sizeof *res);
    const contact_params P = *p;
    stepping_kernel(d, nl, &P, move, res);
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
