/* integrate_lubrication.c: scheme 2 time step (see lubrication.h and
 * docs/lubrication.md): implicit drag + lubrication by preconditioned
 * conjugate gradients, explicit contacts, exact (rank-independent) sums. */
#include "lubrication.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "fixedpoint.h"
#include "geometry.h"
#include "parallel.h"

/* Built without AVX (the sanitizer build), GCC notes that returning a 32-byte vector has
 * another ABI there; these helpers are static and inlined, so no ABI is crossed. */
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double v4d __attribute__((vector_size(4 * sizeof(double))));
typedef int64_t v4i __attribute__((vector_size(4 * sizeof(int64_t))));
typedef uint64_t v4u __attribute__((vector_size(4 * sizeof(uint64_t))));
static inline v4d load4(const double *p)
{
    v4d v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* Sums over all ranks of m term arrays t[q][0..n[q]), exactly: each term is quantised at 2^-40 of
 * the largest term of its array anywhere (a global max, order-free), then summed as integers;
 * one reduction of each kind for all m sums.  NaN or inf anywhere gives NaN on every rank. */
enum { MAX_SUMS = 4 };
/* x + 1.5 * 2^52 for |x| < 2^51 is a double whose ulp is 1: its bits minus those of 1.5 * 2^52
 * are x rounded to the nearest integer (ties to even), as llrint gives it, in integer
 * arithmetic that vectorises (sums in uint64_t: wrap-around, exact for a true sum below 2^63) */
static const double ROUND_MAGIC = 6755399441055744.0;
static inline uint64_t double_bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

/* The largest |t[k]| by its bits (ordered like the values for |t|; inf and NaN above all), four
 * lanes at a time: a maximum, so the lanes' order does not matter. */
static int64_t largest_magnitude_bits(const double *t, int n)
{
    const v4i abs_mask = {INT64_MAX, INT64_MAX, INT64_MAX, INT64_MAX};
    v4i top4 = {0, 0, 0, 0};
    int k = 0;
    for (; k + 4 <= n; k += 4) {
        v4i b;
        memcpy(&b, t + k, sizeof b);
        b &= abs_mask;
        const v4i gt = b > top4;
        top4 = (b & gt) | (top4 & ~gt);
    }
    int64_t top = 0;
    for (int l = 0; l < 4; l++) top = top4[l] > top ? top4[l] : top;
    for (; k < n; k++) {
        const int64_t b = (int64_t)(double_bits(t[k]) & 0x7fffffffffffffffULL);
        top = b > top ? b : top;
    }
    return top;
}

/* The sum of t[k] * scale (each |.| < 2^51) rounded to integers, four lanes at a time: integer
 * sums in uint64_t wrap around, so they are exact in any order. */
static uint64_t quantised_sum(const double *t, int n, double scale)
{
    const uint64_t magic = double_bits(ROUND_MAGIC);
    const v4d scale4 = {scale, scale, scale, scale}, round4 = {ROUND_MAGIC, ROUND_MAGIC, ROUND_MAGIC, ROUND_MAGIC};
    const v4u magic4 = {magic, magic, magic, magic};
    v4u acc = {0, 0, 0, 0};
    int k = 0;
    for (; k + 4 <= n; k += 4) {
        const v4d v = load4(t + k) * scale4 + round4;
        v4u u;
        memcpy(&u, &v, sizeof u);
        acc += u - magic4;
    }
    uint64_t sum = acc[0] + acc[1] + acc[2] + acc[3];
    for (; k < n; k++) sum += double_bits(t[k] * scale + ROUND_MAGIC) - magic;
    return sum;
}

static void exact_sums(const double *const *t, const int *n, int m, double *out)
{
    double mx[MAX_SUMS];
    for (int q = 0; q < m; q++) {
        const int64_t top = largest_magnitude_bits(t[q], n[q]);
        mx[q] = top >= (int64_t)0x7ff0000000000000LL ? HUGE_VAL : 0.0;
        if (top < (int64_t)0x7ff0000000000000LL) memcpy(&mx[q], &top, sizeof top);
    }
    par_max_doubles(mx, m);
    int64_t s[MAX_SUMS];
    int e[MAX_SUMS];
    for (int q = 0; q < m; q++) {
        s[q] = 0;
        e[q] = 0;
        if (!isfinite(mx[q]) || mx[q] == 0) continue;
        e[q] = ilogb(mx[q]);
        if (40 - e[q] <= 1000) {
            /* t * 2^(40-e) is what ldexp gives (a power of two, in range) and |it| < 2^41 */
            s[q] = (int64_t)quantised_sum(t[q], n[q], ldexp(1.0, 40 - e[q]));
        } else {
            for (int k = 0; k < n[q]; k++) s[q] += (int64_t)llrint(ldexp(t[q][k], 40 - e[q]));
        }
    }
    par_sum_i64(s, m);
    for (int q = 0; q < m; q++)
        out[q] = !isfinite(mx[q]) ? NAN : mx[q] == 0 ? 0.0 : ldexp((double)s[q], e[q] - 40);
}

/* A 3x3 block of the solve's matrix is stored by columns (9 numbers), and a block times a
 * velocity (u_x, u_y, w) is three 4-wide multiply-adds of its columns, each load reaching one
 * number past its column (into the next column, or the padding after the last block): lane 3
 * of the result is never read.  The sums are the scalar ones, term for term (no fused
 * multiply-add under -std=c11). */
enum { BLOCK = 9, BLOCK_PAD = 1 };
/* The numbers a lubricated pair's blocks are made of (pair_numbers). */
enum { N_KXX, N_KXY, N_KYY, N_PNX, N_PNY, N_QNX, N_QNY, N_OWW, N_SI, N_SJ, PAIR_NUMS };
static inline v4d block_times(const double *b, double x, double y, double w)
{
    return load4(b) * x + load4(b + 3) * y + load4(b + 6) * w;
}
/* Row-major 3x3 m into the column layout. */
static inline void store_block(double *b, const double m[9])
{
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) b[3 * c + r] = m[3 * r + c];
}
/* A symmetric 3x3 (xx, xy, xw, yy, yw, ww) into the column layout. */
static inline void store_symmetric_block(double *b, const double k[6])
{
    const double m[9] = {k[0], k[1], k[2], k[1], k[3], k[4], k[2], k[4], k[5]};
    store_block(b, m);
}

static void *grow(void *ptr, int *cap, int need, size_t elem)
{
    (void)cap;
    return sc_realloc(ptr, (size_t)need * elem);
}

/* Half-list pairs whose candidates, geometry and numbers are found together (pair_numbers): the
 * chunk's scratch stays in L1, and the geometry loop's square roots and divisions overlap. */
enum { PAIR_CHUNK = 256 };

static void reserve(lub_workspace *w, const neighbor_list *nl, int n)
{
    const int n_entries = nl->start[n];
    if (n_entries > w->e_cap) {
        int c = n_entries + n_entries / 2 + 64;
        w->pair_j = grow(w->pair_j, NULL, c, sizeof(int));
        w->wall_row = grow(w->wall_row, NULL, c, sizeof(int));
        w->wall_j = grow(w->wall_j, NULL, c, sizeof(int));
        w->wall_id = grow(w->wall_id, NULL, c, sizeof(int8_t));
        w->wall_block = grow(w->wall_block, NULL, BLOCK * c, sizeof(double));
        w->entry_lub = grow(w->entry_lub, NULL, c, sizeof(int));
        w->offdiag = grow(w->offdiag, NULL, BLOCK * c + BLOCK_PAD, sizeof(double));
        w->e_cap = c;
    }
    if (nl->n_pairs > w->half_cap) {
        int c = nl->n_pairs + nl->n_pairs / 2 + 64;
        w->pair_nums = grow(w->pair_nums, NULL, PAIR_NUMS * c, sizeof(double));
        w->half_cap = c;
    }
    if (n > w->n_cap) {
        int c = n + n / 2 + 16, v = 3 * c + 2;
        w->x = grow(w->x, NULL, v, sizeof(double));
        w->r = grow(w->r, NULL, v, sizeof(double));
        w->z = grow(w->z, NULL, v, sizeof(double));
        w->p = grow(w->p, NULL, v, sizeof(double));
        w->q = grow(w->q, NULL, v, sizeof(double));
        w->b = grow(w->b, NULL, v, sizeof(double));
        w->m = grow(w->m, NULL, 6 * c + 2, sizeof(double));
        w->err = grow(w->err, NULL, 2 * c + 2, sizeof(double));
        w->diag = grow(w->diag, NULL, BLOCK * c + BLOCK_PAD, sizeof(double));
        w->pair_start = grow(w->pair_start, NULL, c + 1, sizeof(int));
        w->n_cap = c;
    }
    if (!w->scratch_cap) {
        double **a[14] = {&w->A, &w->B, &w->C, &w->ci, &w->hr, &w->nx, &w->ny, &w->h,
                          &w->dx, &w->dy, &w->rr2, &w->touch, &w->inv_ai, &w->inv_aj};
        for (int k = 0; k < 14; k++) *a[k] = grow(*a[k], NULL, PAIR_CHUNK, sizeof(double));
        w->scratch_j = grow(w->scratch_j, NULL, PAIR_CHUNK, sizeof(int));
        w->scratch_cap = PAIR_CHUNK;
    }
    int t = 3 * n + 4 * n_entries + 16;
    if (t > w->terms_cap) {
        w->terms_cap = t + t / 2;
        w->terms = sc_realloc(w->terms, (size_t)w->terms_cap * sizeof(double));
    }
}

typedef struct {
    disc_arrays *d;
    const neighbor_list *nl;
    const lub_params *p;
    lub_workspace *w;
    int n, nv;          /* owned discs, vector length (3n, or 3n + 2 with free walls) */
    int free_walls;
} lub_ctx;

static inline int wall_of(const lub_params *p, int64_t gid)
{
    if (gid < p->first_wall_gid) return -1;
    return gid >= p->first_top_gid ? 1 : 0;
}

/* The resistance of a lubricated pair felt by i from the relative motion of i against j
 * (e = u_i - u_j, spins wi, wj; ci = (1/a_i - 1/a_j)/2 and hr = 1/(2R), kept per pair so that the
 * solver's matvec does no division): with vn = e.n, t = (-n_y, n_x), the slip
 * s = e.t + a_i w_i + a_j w_j and the rolling rate G = ci e.t + hr (a_j w_j - a_i w_i),
 *   (gx, gy) = A vn n + (B s + C ci G) t,   gw = a_i (B s - C hr G);
 * the force and torque on i are minus these, the force of i on j is +(gx, gy).  The same
 * call from j's side (e, n, t negated, radii swapped) gives j's torque and -(gx, gy). */
static inline void pair_resistance(double A, double B, double C, double ci, double hr, double ai, double aj,
                                   double nx, double ny, double ex, double ey, double wi, double wj,
                                   double *gx, double *gy, double *gw)
{
    const double vn = ex * nx + ey * ny, et = -ex * ny + ey * nx;
    const double s = et + ai * wi + aj * wj;
    const double G = ci * et + hr * (aj * wj - ai * wi);
    const double ft = B * s + C * ci * G;
    *gx = A * vn * nx - ft * ny;
    *gy = A * vn * ny + ft * nx;
    *gw = ai * (B * s - C * hr * G);
}

/* Velocity (x, y, spin) of partner j: a wall disc moves with its wall at
 * (wall_vx[wall], wall_vy[wall]) without spin, any other disc as stored. */
static inline void partner_velocity(const disc_arrays *d, int j, int wall, const double wall_vx[2],
                                    const double wall_vy[2], double *vx, double *vy, double *w)
{
    if (wall >= 0) {
        *vx = wall_vx[wall];
        *vy = wall_vy[wall];
        *w = 0.0;
    } else {
        *vx = d->vx[j];
        *vy = d->vy[j];
        *w = d->w[j];
    }
}


/* The ghosts' copies of the owned velocities (the halo layer's refresh, when there is one). */
static void refresh_ghosts(lub_ctx *c)
{
    if (c->p->refresh) c->p->refresh(c->p->refresh_ctx, c->d);
}

/* Puts owned values v (a solver vector: see lub_workspace) into the velocity arrays and, if
 * refresh, refreshes the ghosts' copies. */
static void publish(lub_ctx *c, const double *v, int refresh)
{
    disc_arrays *d = c->d;
    const size_t bytes = (size_t)c->n * sizeof *v;
    memcpy(d->vx, v, bytes);
    memcpy(d->vy, v + c->n, bytes);
    memcpy(d->w, v + 2 * c->n, bytes);
    if (refresh) refresh_ghosts(c);
}

/* Each disc's term of <u, v> (solver vectors: see lub_workspace), in a loop that vectorises. */
static void disc_dots(int n, const double *restrict u, const double *restrict v, double *restrict t)
{
    for (int i = 0; i < n; i++) t[i] = u[i] * v[i] + u[n + i] * v[n + i] + u[2 * n + i] * v[2 * n + i];
}

/* The disc rows of out = K v: each disc's diagonal block times its velocity, then its
 * lubricated partners' blocks in list (partner-id) order, so that every rank sums alike (each
 * disc's blocks follow the last disc's, so one run of blocks is walked; every array a restrict
 * parameter, so that a store to out does not make the compiler load the others' addresses again). */
static void disc_rows_times(int n, const int *restrict pair_start, const int *restrict pair_j,
                            const double *restrict diag, const double *restrict offdiag, const double *restrict vx,
                            const double *restrict vy, const double *restrict vw, const double *restrict v,
                            double *restrict out)
{
    const double *o = offdiag;
    const int *pj = pair_j;
    for (int i = 0; i < n; i++) {
        v4d f = block_times(diag + BLOCK * i, v[i], v[n + i], v[2 * n + i]);
        for (const int *end = pair_j + pair_start[i + 1]; pj < end; pj++, o += BLOCK)
            f += block_times(o, vx[*pj], vy[*pj], vw[*pj]);
        out[i] = f[0];
        out[n + i] = f[1];
        out[2 * n + i] = f[2];
    }
}

/* out = K v (v's owned part already published to the velocity arrays, ghosts refreshed): the
 * disc rows, then, with free walls, the wall pairs' terms of the unknown wall velocities and the
 * walls' rows.  Returns <v, K v> (exact, over all ranks). */
static double matvec(lub_ctx *c, const double *v, double *out)
{
    const disc_arrays *d = c->d;
    const lub_workspace *w = c->w;
    const int n = c->n, n_walls = w->n_wall_pairs;
    disc_rows_times(n, w->pair_start, w->pair_j, w->diag, w->offdiag, d->vx, d->vy, d->w, v, out);
    double *wt[2] = {w->terms, w->terms + n_walls}, *vkv = w->terms + 2 * n_walls;
    int nwt[2] = {0, 0};
    const double PW[2] = {c->free_walls ? v[3 * n] : 0.0, c->free_walls ? v[3 * n + 1] : 0.0};
    if (c->free_walls)
        for (int e = 0; e < n_walls; e++) {
            /* a wall disc moves with its wall: known x-velocity (right-hand side), unknown
             * y-velocity PW, no spin; the wall feels -gy, gy = the pair's y-row times
             * (u_i - u_wall) (its self part is minus the partner part: o_yx, o_yy, o_wy) */
            const double *o = w->wall_block + BLOCK * e;
            const int i = w->wall_row[e], wall = w->wall_id[e];
            const double py = PW[wall];
            out[i] += o[3] * py;
            out[n + i] += o[4] * py;
            out[2 * n + i] += o[5] * py;
            wt[wall][nwt[wall]++] = o[1] * v[i] + o[4] * (v[n + i] - py) + o[5] * v[2 * n + i];
        }
    disc_dots(n, v, out, vkv);
    /* one exact sum of each kind for <v, K v> and, with free walls, the walls' pair terms */
    const double *terms[3] = {vkv, wt[0], wt[1]};
    const int n_terms[3] = {n, nwt[0], nwt[1]};
    double sums[3];
    exact_sums(terms, n_terms, c->free_walls ? 3 : 1, sums);
    double sum = sums[0];
    if (c->free_walls)
        for (int ww = 0; ww < 2; ww++) {
            const int k = 3 * n + ww;
            out[k] = c->p->wall_zeta[ww] * PW[ww] + sums[1 + ww];
            sum += v[k] * out[k];
        }
    return sum;
}

/* One disc's block Jacobi: z = M^-1 r (m: the inverse of its diagonal block, symmetric), and its
 * terms of <r, z> and of the stop's weighted <r, r> (1/D: err_u for a force, err_w a torque). */
static inline void jacobi_disc(double rx, double ry, double rw, double mxx, double mxy, double mxw, double myy,
                               double myw, double mww, double err_u, double err_w, double *zx, double *zy,
                               double *zw, double *rz, double *rr)
{
    *zx = mxx * rx + mxy * ry + mxw * rw;
    *zy = mxy * rx + myy * ry + myw * rw;
    *zw = mxw * rx + myw * ry + mww * rw;
    *rz = rx * *zx + ry * *zy + rw * *zw;
    *rr = (rx * rx + ry * ry) * err_u + rw * rw * err_w; /* r.D^-1 r */
}

/* z = M^-1 r by block Jacobi, the inverse of each disc's symmetric 3x3 diagonal block (m: see
 * lub_workspace), and each disc's terms of <r, z> and of the stop's weighted <r, r> (err: see
 * solve).  A loop over the discs that vectorises (with every component an array of its own, and
 * as a function of its own: GCC 12 does not vectorise it inline in update_residual). */
static void block_jacobi(int n, const double *restrict m, const double *restrict err, const double *restrict r,
                         double *restrict z, double *restrict rz, double *restrict rr)
{
    const double *restrict err_u = err, *restrict err_w = err + n;
    const double *restrict mxx = m, *restrict mxy = m + n, *restrict mxw = m + 2 * n;
    const double *restrict myy = m + 3 * n, *restrict myw = m + 4 * n, *restrict mww = m + 5 * n;
    const double *restrict r_x = r, *restrict r_y = r + n, *restrict r_w = r + 2 * n;
    double *restrict z_x = z, *restrict z_y = z + n, *restrict z_w = z + 2 * n;
    for (int i = 0; i < n; i++)
        jacobi_disc(r_x[i], r_y[i], r_w[i], mxx[i], mxy[i], mxw[i], myy[i], myw[i], mww[i], err_u[i], err_w[i],
                    &z_x[i], &z_y[i], &z_w[i], &rz[i], &rr[i]);
}

/* block_jacobi after x += alpha p and r -= alpha q, in the same loop over the discs (one pass
 * over r instead of two): the same operations, and it vectorises as block_jacobi does. */
static void step_and_precondition(int n, double alpha, double *restrict x, const double *restrict p,
                                  const double *restrict q, double *restrict r, const double *restrict m,
                                  const double *restrict err, double *restrict z, double *restrict rz,
                                  double *restrict rr)
{
    const double *restrict err_u = err, *restrict err_w = err + n;
    const double *restrict mxx = m, *restrict mxy = m + n, *restrict mxw = m + 2 * n;
    const double *restrict myy = m + 3 * n, *restrict myw = m + 4 * n, *restrict mww = m + 5 * n;
    double *restrict z_x = z, *restrict z_y = z + n, *restrict z_w = z + 2 * n;
    for (int i = 0; i < n; i++) {
        x[i] += alpha * p[i];
        x[n + i] += alpha * p[n + i];
        x[2 * n + i] += alpha * p[2 * n + i];
        const double rx = r[i] - alpha * q[i], ry = r[n + i] - alpha * q[n + i];
        const double rw = r[2 * n + i] - alpha * q[2 * n + i];
        r[i] = rx, r[n + i] = ry, r[2 * n + i] = rw;
        jacobi_disc(rx, ry, rw, mxx[i], mxy[i], mxw[i], myy[i], myw[i], mww[i], err_u[i], err_w[i], &z_x[i], &z_y[i],
                    &z_w[i], &rz[i], &rr[i]);
    }
}

/* x += alpha p and r -= alpha q (alpha = 0: neither), then z = M^-1 r, and <r, z> and the stop's
 * weighted <r, r> over all ranks, exactly, in one pair of reductions; wall entries (the same on
 * every rank) once. */
static void update_residual(lub_ctx *c, double alpha, double *rz, double *rr)
{
    lub_workspace *w = c->w;
    const int n = c->n;
    double *restrict x = w->x, *restrict r = w->r, *restrict z = w->z;
    const double *restrict pp = w->p, *restrict q = w->q, *restrict m = w->m;
    double *t[2] = {w->terms, w->terms + n}, s[2];
    if (alpha != 0.0) {
        step_and_precondition(n, alpha, x, pp, q, r, m, w->err, z, t[0], t[1]);
        for (int k = 3 * n; k < c->nv; k++) {
            x[k] += alpha * pp[k];
            r[k] -= alpha * q[k];
        }
    } else {
        block_jacobi(n, m, w->err, r, z, t[0], t[1]);
    }
    const int n_terms[2] = {n, n};
    exact_sums((const double *const *)t, n_terms, 2, s);
    for (int k = 3 * n; k < c->nv; k++) {
        z[k] = m[6 * n + (k - 3 * n)] * r[k];
        s[0] += r[k] * z[k];
        s[1] += r[k] * r[k] * w->err[2 * n + (k - 3 * n)];
    }
    *rz = s[0];
    *rr = s[1];
}

/* One component of p = z + beta p, also into the velocity array v. */
static void direction_component(int n, const double *restrict z, double beta, double *restrict p,
                                double *restrict v)
{
    for (int i = 0; i < n; i++) v[i] = p[i] = z[i] + beta * p[i];
}

/* p = z + beta p (beta = 0: p = z), published to the velocity arrays and the ghosts. */
static void set_direction(lub_ctx *c, double beta)
{
    lub_workspace *w = c->w;
    disc_arrays *d = c->d;
    const int n = c->n;
    double *pp = w->p;
    const double *z = w->z;
    if (beta != 0.0) {
        double *vel[3] = {d->vx, d->vy, d->w};
        for (int q = 0; q < 3; q++) direction_component(n, z + q * n, beta, pp + q * n, vel[q]);
        for (int k = 3 * n; k < c->nv; k++) pp[k] = z[k] + beta * pp[k];
        refresh_ghosts(c);
    } else {  /* the first direction: p may hold anything, and 0 * p need not be 0 */
        memcpy(pp, z, (size_t)c->nv * sizeof *pp);
        publish(c, pp, 1);
    }
}

/* Free walls: per wall pair, the known part of the lubrication force on the wall and the
 * pair's term of the wall's diagonal; summed exactly (collective) once every disc is done. */
typedef struct {
    double *force[2], *diag[2];
    int n[2];
} wall_terms;

/* Pair (i, j)'s resistance as the numbers both its blocks are made of (docs/lubrication.md,
 * "Tangential lubrication"): pair_resistance's law written out per velocity.  With
 * Bt = B + C ci^2, P = a_i (B - C ci hr), Q = a_j (B + C ci hr) and k = A n n + Bt t t, the
 * resistance felt by i is S_i (u_x,i, u_y,i, w_i) + O (u_x,j, u_y,j, w_j) with
 *   O   = [-k_xx, -k_xy, -Q n_y;  -k_xy, -k_yy, Q n_x;  P n_y, -P n_x, a_i a_j (B - C hr^2)],
 *   S_i = [ k_xx,  k_xy, -P n_y;   k_xy,  k_yy, P n_x; -P n_y,  P n_x, a_i^2 (B + C hr^2)],
 * and the one felt by j is O^T (u_i) + S_j (u_j), S_j = S_i with -Q for P and a_j for a_i: what
 * the same law gives from j's side (n and ci negated, the radii swapped), bit for bit (negation
 * is exact, products commute), so K is symmetric and each pair is worked out once. */
static inline void pair_numbers(double A, double B, double C, double ci, double hr, double ai, double aj,
                                double nx, double ny, double *num)
{
    const double Bt = B + C * ci * ci, P = ai * (B - C * ci * hr), Q = aj * (B + C * ci * hr);
    num[N_KXX] = A * nx * nx + Bt * ny * ny;
    num[N_KXY] = (A - Bt) * nx * ny;
    num[N_KYY] = A * ny * ny + Bt * nx * nx;
    num[N_PNX] = P * nx, num[N_PNY] = P * ny, num[N_QNX] = Q * nx, num[N_QNY] = Q * ny;
    num[N_OWW] = ai * aj * (B - C * hr * hr);
    num[N_SI] = ai * ai * (B + C * hr * hr);
    num[N_SJ] = aj * aj * (B + C * hr * hr);
}

/* The pair's partner block for i's row (side 0: O) or j's (side 1: O^T), stored in the column
 * layout, and the self part of that row (xx, xy, xw, yy, yw, ww). */
static inline void pair_blocks(const double *num, int side, double self[6], double *o)
{
    const double kxx = num[N_KXX], kxy = num[N_KXY], kyy = num[N_KYY];
    const double pnx = num[N_PNX], pny = num[N_PNY], qnx = num[N_QNX], qny = num[N_QNY];
    o[0] = -kxx, o[1] = -kxy, o[3] = -kxy, o[4] = -kyy, o[8] = num[N_OWW];
    self[0] = kxx, self[1] = kxy, self[3] = kyy;
    if (side == 0) {
        o[2] = pny, o[5] = -pnx, o[6] = -qny, o[7] = qnx;
        self[2] = -pny, self[4] = pnx, self[5] = num[N_SI];
    } else {
        o[2] = -qny, o[5] = qnx, o[6] = pny, o[7] = -pnx;
        self[2] = qny, self[4] = -qnx, self[5] = num[N_SJ];
    }
}

/* A lubricated pair's unit normal n (from i to j), gap h, rolling weights ci = (1/a_i - 1/a_j)/2
 * and hr = (1/a_i + 1/a_j)/2 = 1/(2R), and coefficients A, B, C, from its separation (dx, dy),
 * r^2, a_i + a_j and the inverse radii: the one place these are computed, for the assembly and
 * again for the forces after the solve (the same bits). */
static inline void pair_geometry(double dx, double dy, double rr2, double touch, double inv_a, double inv_aj,
                                 double hmin, double *nx, double *ny, double *h, double *ci, double *hr,
                                 double *A, double *B, double *C)
{
    const double rr = sqrt(rr2), gap = rr - touch, inv_r = 1.0 / rr, hre = 0.5 * (inv_a + inv_aj);
    *nx = dx * inv_r, *ny = dy * inv_r, *h = gap;
    *ci = 0.5 * (inv_a - inv_aj), *hr = hre;
    lub_resistances(gap > hmin ? gap : hmin, hre, A, B, C);
}

/* MODEL.md: lubrication for 0 < h < h_max only; in contact the spring acts.  The test on the
 * squared separation r^2 of a pair whose radii add to touch (no square root: candidates only;
 * the gap itself is tested again once computed). */
static inline int within_reach(double rr2, double touch, double hmax)
{
    const double reach = touch + hmax;
    return rr2 > touch * touch && rr2 < reach * reach;
}

/* The gap, normal, rolling weights and coefficients (pair_geometry) of m candidates from their
 * separations, r^2, a_i + a_j and inverse radii: a loop that vectorises (every array a restrict
 * parameter of its own, as GCC 12 needs), so that the square roots and divisions of four pairs
 * go at once.  The same operations on each pair as pair_geometry alone: the same bits. */
__attribute__((noinline)) static void pair_geometries(
    int m, const double *restrict dx, const double *restrict dy, const double *restrict rr2,
    const double *restrict touch, const double *restrict inv_ai, const double *restrict inv_aj, double hmin,
    double *restrict nx, double *restrict ny, double *restrict h, double *restrict ci, double *restrict hr,
    double *restrict A, double *restrict B, double *restrict C)
{
    for (int e = 0; e < m; e++)
        pair_geometry(dx[e], dy[e], rr2[e], touch[e], inv_ai[e], inv_aj[e], hmin, &nx[e], &ny[e], &h[e], &ci[e],
                      &hr[e], &A[e], &B[e], &C[e]);
}

/* Every lubricated pair of the half list (disc-disc pairs, each once, from its first disc's
 * side), a chunk of pairs at a time in three passes: the candidates within reach; their gap,
 * normal and coefficients (pair_geometries); then, for those with 0 < h < h_max (the test again
 * on h itself), their numbers, and each side's list entry marked with the pair (entry_lub:
 * index << 1 | side). */
static void assemble_disc_pairs(lub_ctx *c, lub_result *res)
{
    const disc_arrays *d = c->d;
    const neighbor_list *nl = c->nl;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const double hmin = p->hmin, hmax = p->hmax;
    double *restrict nx = w->nx, *restrict ny = w->ny, *restrict h = w->h, *restrict A = w->A;
    double *restrict B = w->B, *restrict C = w->C, *restrict ci = w->ci, *restrict hr = w->hr;
    memset(w->entry_lub, 0xff, (size_t)nl->start[c->n] * sizeof *w->entry_lub); /* -1: none */
    int n_lub = 0;
    for (int k0 = 0; k0 < nl->n_pairs; k0 += PAIR_CHUNK) {
        const int k1 = k0 + PAIR_CHUNK < nl->n_pairs ? k0 + PAIR_CHUNK : nl->n_pairs;
        int m = 0;
        for (int k = k0; k < k1; k++) {
            const int i = nl->pair_i[k], j = nl->pair_j[k];
            const double dx = periodic_dx(d->x[j] - d->x[i], p->length_x), dy = d->y[j] - d->y[i];
            const double rr2 = dx * dx + dy * dy, touch = d->rad[i] + d->rad[j];
            if (!within_reach(rr2, touch, hmax)) continue;
            w->scratch_j[m] = k;
            w->dx[m] = dx, w->dy[m] = dy, w->rr2[m] = rr2, w->touch[m] = touch;
            w->inv_ai[m] = w->inv_rad[i], w->inv_aj[m] = w->inv_rad[j];
            m++;
        }
        pair_geometries(m, w->dx, w->dy, w->rr2, w->touch, w->inv_ai, w->inv_aj, hmin, nx, ny, h, ci, hr, A, B, C);
        for (int e = 0; e < m; e++) {
            if (!(h[e] > 0 && h[e] < hmax)) continue; /* at the reach by rounding */
            const int k = w->scratch_j[e];
            if (h[e] < res->min_gap) res->min_gap = h[e];
            pair_numbers(A[e], B[e], C[e], ci[e], hr[e], d->rad[nl->pair_i[k]], d->rad[nl->pair_j[k]], nx[e], ny[e],
                         w->pair_nums + PAIR_NUMS * n_lub);
            w->entry_lub[nl->pair_k[k]] = n_lub << 1;
            if (nl->pair_m[k] >= 0) w->entry_lub[nl->pair_m[k]] = n_lub << 1 | 1;
            n_lub++;
        }
    }
}

/* Every owned disc's row before its pairs, in one loop over the discs that vectorises (GCC 12
 * needs each array written a restrict parameter of its own): inertia and drag on the diagonal
 * (kxx = kyy, kww), the last velocity, the contact force and the fluid's flow on the right
 * (bx, by, bw), the stop's weights (see solve): 1 / (m/dt + zeta) for a force, 1 / (I/dt +
 * zeta_r) for a torque, and each disc's smallest stiffness (soft; that of the surface velocity
 * a w is (I/dt + zeta_r)/a^2). */
static void assemble_rows(const disc_arrays *d, const lub_params *p, int n, double *restrict kxx,
                          double *restrict kyy, double *restrict kww, double *restrict bx, double *restrict by,
                          double *restrict bw, double *restrict err_u, double *restrict err_w,
                          double *restrict soft)
{
    const double *restrict y = d->y, *restrict rad = d->rad, *restrict vx = d->vx, *restrict vy = d->vy;
    const double *restrict spin = d->w, *restrict fx = d->fx, *restrict fy = d->fy, *restrict tq = d->tq;
    const double inv_dt = 1.0 / p->dt, omega_f = -0.5 * p->gdot, rho_pi = p->rho * M_PI;
    const double gdot = p->gdot, y_mid = p->y_mid, zeta = p->zeta, zr_coeff = p->zeta_r_coeff;
    const double v0 = p->compaction_v0, rate = p->compaction_rate, y0 = p->compaction_y0;
    for (int i = 0; i < n; i++) {
        const double a = rad[i], yi = y[i];
        const double mass = rho_pi * a * a, inertia = 0.5 * mass * a * a, zr = zr_coeff * a * a;
        const double ufx = gdot * (yi - y_mid), ufy = v0 + rate * (yi - y0);
        const double du = mass * inv_dt + zeta, dw = inertia * inv_dt + zr, dws = dw / (a * a);
        bx[i] = mass * inv_dt * vx[i] + fx[i] + zeta * ufx;
        by[i] = mass * inv_dt * vy[i] + fy[i] + zeta * ufy;
        bw[i] = inertia * inv_dt * spin[i] + tq[i] + zr * omega_f;
        kxx[i] = kyy[i] = du;
        kww[i] = dw;
        err_u[i] = 1.0 / du;
        err_w[i] = 1.0 / dw;
        soft[i] = du < dws ? du : dws;
    }
}

/* The smallest of n positive numbers, by their bits (ordered like the values). */
static double smallest_positive(const double *t, int n)
{
    uint64_t low = double_bits(HUGE_VAL);
    for (int k = 0; k < n; k++) {
        const uint64_t u = double_bits(t[k]);
        low = u < low ? u : low;
    }
    double v;
    memcpy(&v, &low, sizeof v);
    return v;
}

/* Disc i's lubricated disc pairs, in list (partner-id) order: the blocks for the solve (kept
 * compactly) and their self parts on the diagonal block (m: its xx, yy and ww from
 * assemble_rows, the rest 0 until then), which is also stored in the matvec's layout. */
static void assemble_disc_row(lub_ctx *c, int i, int *n_lub, lub_result *res)
{
    const neighbor_list *nl = c->nl;
    lub_workspace *w = c->w;
    const int n_owned = c->n;
    double *m = w->m;
    double k[6] = {m[i], 0.0, 0.0, m[3 * n_owned + i], 0.0, m[5 * n_owned + i]}, self[6];
    const int e0 = *n_lub;
    int n = e0;
    for (int kk = nl->start[i]; kk < nl->wall_start[i]; kk++) {
        const int e = w->entry_lub[kk];
        if (e < 0) continue;
        pair_blocks(w->pair_nums + PAIR_NUMS * (e >> 1), e & 1, self, w->offdiag + BLOCK * n);
        w->pair_j[n] = nl->idx[kk];
        for (int q = 0; q < 6; q++) k[q] += self[q];
        n++;
    }
    res->n_pairs += n - e0;
    *n_lub = n;
    w->pair_start[i + 1] = n;
    for (int q = 0; q < 6; q++) m[q * n_owned + i] = k[q];
    store_symmetric_block(w->diag + BLOCK * i, k);
}

/* Disc i's wall pairs (the list's last entries: wall discs have the largest ids), after its
 * disc pairs: worked out here, their blocks after the last disc's wall pairs, their self parts
 * on the diagonal block, a wall disc's known velocity moved to the right-hand side b. */
static void assemble_wall_row(lub_ctx *c, int i, wall_terms *wt, lub_result *res)
{
    const disc_arrays *d = c->d;
    const neighbor_list *nl = c->nl;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const int n_owned = c->n, e0 = w->n_wall_pairs;
    double k[6], b[3], self[6];
    for (int q = 0; q < 6; q++) k[q] = w->m[q * n_owned + i];
    for (int q = 0; q < 3; q++) b[q] = w->b[q * n_owned + i];
    const double xi = d->x[i], yi = d->y[i], a = d->rad[i], hmax = p->hmax;
    for (int kk = nl->wall_start[i]; kk < nl->start[i + 1]; kk++) {
        const int j = nl->idx[kk];
        const double dx = periodic_dx(d->x[j] - xi, p->length_x), dy = d->y[j] - yi;
        const double rr2 = dx * dx + dy * dy, touch = a + d->rad[j];
        if (!within_reach(rr2, touch, hmax)) continue;
        double nx, ny, h, ci, hr, A, B, C, num[PAIR_NUMS];
        pair_geometry(dx, dy, rr2, touch, w->inv_rad[i], w->inv_rad[j], p->hmin, &nx, &ny, &h, &ci, &hr, &A, &B, &C);
        if (!(h > 0 && h < hmax)) continue;
        if (h < res->min_gap) res->min_gap = h;
        const int wall = wall_of(p, d->gid[j]);
        const int e = w->n_wall_pairs++;
        double *o = w->wall_block + BLOCK * e;
        pair_numbers(A, B, C, ci, hr, a, d->rad[j], nx, ny, num);
        pair_blocks(num, 0, self, o);
        w->wall_row[e] = i;
        w->wall_j[e] = j;
        w->wall_id[e] = (int8_t)wall;
        for (int q = 0; q < 6; q++) k[q] += self[q];
        res->n_pairs++;
        /* a wall disc (no spin) at its wall's known velocity: O times it goes to the right-hand
         * side with a minus; with a plus it is the known part of the force of i on the wall
         * (o by columns: o[3 c + r] is row r, column c) */
        const double vjx = p->wall_vx[wall], vjy = c->free_walls ? 0.0 : p->wall_vy[wall];
        b[0] -= o[0] * vjx + o[3] * vjy;
        b[1] -= o[1] * vjx + o[4] * vjy;
        b[2] -= o[2] * vjx + o[5] * vjy;
        if (c->free_walls) {
            wt->force[wall][wt->n[wall]] = o[1] * vjx;
            wt->diag[wall][wt->n[wall]++] = -o[4];
        }
    }
    if (w->n_wall_pairs == e0) return;
    for (int q = 0; q < 6; q++) w->m[q * n_owned + i] = k[q];
    for (int q = 0; q < 3; q++) w->b[q * n_owned + i] = b[q];
    store_symmetric_block(w->diag + BLOCK * i, k);
}

/* Block Jacobi (docs/lubrication.md, "Solver"): each disc's symmetric 3x3 diagonal block
 * (translation and spin together) replaced by its inverse, in a loop over the discs that
 * vectorises (each array a restrict parameter of its own, as GCC 12 needs). */
static void invert_diagonal(int n, double *restrict mxx, double *restrict mxy, double *restrict mxw,
                            double *restrict myy, double *restrict myw, double *restrict mww)
{
    for (int i = 0; i < n; i++) {
        const double xx = mxx[i], xy = mxy[i], xw = mxw[i], yy = myy[i], yw = myw[i], ww = mww[i];
        const double c00 = yy * ww - yw * yw, c01 = xw * yw - xy * ww, c02 = xy * yw - xw * yy;
        const double inv = 1.0 / (xx * c00 + xy * c01 + xw * c02);
        mxx[i] = c00 * inv, mxy[i] = c01 * inv, mxw[i] = c02 * inv;
        myy[i] = (xx * ww - xw * xw) * inv, myw[i] = (xy * xw - xx * yw) * inv, mww[i] = (xx * yy - xy * xy) * inv;
    }
}

/* Free walls: each wall's row (its y-velocity is an unknown) from the exact sums of its pairs'
 * terms, its scalar preconditioner, and the last velocity to start from.  Collective. */
static void assemble_walls(lub_ctx *c, const wall_terms *wt)
{
    const int n = c->n;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const double *terms[4] = {wt->force[0], wt->force[1], wt->diag[0], wt->diag[1]};
    const int n_terms[4] = {wt->n[0], wt->n[1], wt->n[0], wt->n[1]};
    double sums[4]; /* one exact sum of each kind for all four */
    exact_sums(terms, n_terms, 4, sums);
    for (int ww = 0; ww < 2; ww++) {
        /* sign: zeta_w V - F_lub,y(unknowns) = F_c,y -/+ P L + F_lub,y(known) */
        w->b[3 * n + ww] = p->wall_rhs[ww] + sums[ww];
        w->m[6 * n + ww] = 1.0 / (p->wall_zeta[ww] + sums[2 + ww]);
        w->err[2 * n + ww] = 1.0 / p->wall_zeta[ww];
        if (p->wall_zeta[ww] < w->err_floor) w->err_floor = p->wall_zeta[ww];
        w->x[3 * n + ww] = p->wall_vy[ww];
    }
}

/* The system at r^n: pair geometry and blocks, right-hand side, preconditioner, start. */
static void assemble(lub_ctx *c, lub_result *res)
{
    lub_workspace *w = c->w;
    const int n_entries = c->nl->start[c->n];
    wall_terms wt = {.force = {w->terms, w->terms + n_entries},
                     .diag = {w->terms + 2 * n_entries, w->terms + 3 * n_entries}};
    res->min_gap = HUGE_VAL;
    const int n_local = discs_n_local(c->d);
    if (n_local > w->local_cap) {
        w->local_cap = n_local + n_local / 2 + 16;
        w->inv_rad = sc_realloc(w->inv_rad, (size_t)w->local_cap * sizeof(double));
    }
    for (int k = 0; k < n_local; k++) w->inv_rad[k] = 1.0 / c->d->rad[k];
    assemble_disc_pairs(c, res);
    /* each row before its pairs, then its disc pairs, then its wall pairs: m holds the diagonal
     * blocks (xx, xy, xw, yy, yw, ww) until they are inverted, q the discs' smallest stiffnesses
     * until the solve's first matvec; the solve starts from the last velocity */
    const int n = c->n;
    double *m = w->m;
    assemble_rows(c->d, c->p, n, m, m + 3 * n, m + 5 * n, w->b, w->b + n, w->b + 2 * n, w->err, w->err + n, w->q);
    memcpy(w->x, c->d->vx, (size_t)n * sizeof *w->x);
    memcpy(w->x + n, c->d->vy, (size_t)n * sizeof *w->x);
    memcpy(w->x + 2 * n, c->d->w, (size_t)n * sizeof *w->x);
    w->err_floor = smallest_positive(w->q, n);
    int n_lub = 0;
    w->pair_start[0] = 0;
    for (int i = 0; i < n; i++) assemble_disc_row(c, i, &n_lub, res);
    w->n_wall_pairs = 0;
    const neighbor_list *nl = c->nl;
    for (int i = 0; i < n; i++)
        if (nl->wall_start[i] < nl->start[i + 1]) assemble_wall_row(c, i, &wt, res);
    invert_diagonal(n, m, m + n, m + 2 * n, m + 3 * n, m + 4 * n, m + 5 * n);
    /* the number past the last block that its last column's 4-wide load reaches */
    w->offdiag[BLOCK * n_lub] = w->diag[BLOCK * c->n] = 0.0;
    if (c->free_walls) assemble_walls(c, &wt);
    double inv_floor = 1.0 / w->err_floor; /* the smallest stiffness anywhere: order-free */
    par_max_doubles(&inv_floor, 1);
    w->err_floor = 1.0 / inv_floor;
}

/* Preconditioned conjugate gradients (the matrix is symmetric positive definite) from the last
 * step's velocities, until a bound on the velocity error, as a root mean square over every
 * unknown of every rank (spins as surface velocities a w), is at most p->tol
 * (docs/lubrication.md, "Solver").  The error is e = K^-1 r, and K = D + R with D the inertia and
 * drag (M/dt + Z, diagonal: the weights err are 1/D) and R positive semidefinite, so
 * e.D e <= e.K e = r.K^-1 r <= r.D^-1 r, and e.D e >= D_min |e|^2 (D_min = err_floor, the
 * smallest stiffness of a velocity): |e|^2 <= r.D^-1 r / D_min.  Every dot product is an exact
 * sum, so every rank iterates alike.  Returns whether it converged. */
static int solve(lub_ctx *c, lub_result *res)
{
    lub_workspace *w = c->w;
    double *b = w->b, *x = w->x, *r = w->r, *q = w->q;
    int64_t n_unknowns = 3 * c->n;
    par_sum_i64(&n_unknowns, 1);
    n_unknowns += c->nv - 3 * c->n;
    const double tol2 = c->p->tol * c->p->tol * (double)n_unknowns * w->err_floor;
    matvec(c, x, q); /* x = U^n is what the velocity arrays hold, ghosts included */
    for (int k = 0; k < c->nv; k++) r[k] = b[k] - q[k];
    double rz, rr;
    update_residual(c, 0.0, &rz, &rr);
    int it = 0, ok = isfinite(rz) && rr <= tol2;
    double beta = 0.0;
    while (!ok && it < c->p->max_iter && isfinite(rz)) {
        set_direction(c, beta);
        const double pq = matvec(c, w->p, q);
        if (!(pq > 0)) break;
        double rz_new;
        update_residual(c, rz / pq, &rz_new, &rr);
        it++;
        if (rr <= tol2) {
            ok = 1;
            break;
        }
        beta = rz_new / rz;
        rz = rz_new;
    }
    res->iterations = it;
    res->converged = ok;
    return ok;
}

/* Pair (i, j)'s force g (by i on j) into the bulk stress, where the middle of the gap lies. */
static void add_pair_stress(sample_accum *sample, double yi, double a, double aj, double h, double nx,
                            double ny, double gx, double gy)
{
    const double rr = a + aj + h;
    const double cy = yi + (a + 0.5 * h) * ny;
    if (!(cy > sample->y_lo && cy < sample->y_hi)) return;
    const double lx = rr * nx, ly = rr * ny;
    sample->v[ACC_SXX] += fixed_from_double(gx * lx, &sample->overflow);
    sample->v[ACC_SXY] += fixed_from_double(gx * ly, &sample->overflow);
    sample->v[ACC_SYX] += fixed_from_double(gy * lx, &sample->overflow);
    sample->v[ACC_SYY] += fixed_from_double(gy * ly, &sample->overflow);
}

/* Pair (i, j)'s lubrication force at u^{n+1} (j a disc of wall `wall`, or -1: a disc): on the
 * wall, and in the bulk stress on a sample step (sample not NULL); overflow set when a
 * wall-force sum overflows. */
static void pair_force(const lub_ctx *c, int i, int j, int wall, const double VW[2], sample_accum *sample,
                       lub_result *res, int *overflow)
{
    const disc_arrays *d = c->d;
    const lub_params *p = c->p;
    const double a = d->rad[i];
    double vjx, vjy, wj;
    partner_velocity(d, j, wall, p->wall_vx, VW, &vjx, &vjy, &wj);
    const double dx = periodic_dx(d->x[j] - d->x[i], p->length_x), dy = d->y[j] - d->y[i];
    double nx, ny, h, ci, hr, A, B, C;
    pair_geometry(dx, dy, dx * dx + dy * dy, a + d->rad[j], c->w->inv_rad[i], c->w->inv_rad[j], p->hmin, &nx, &ny,
                  &h, &ci, &hr, &A, &B, &C);
    double gx, gy, gw; /* (gx, gy): force exerted by i on j */
    pair_resistance(A, B, C, ci, hr, a, d->rad[j], nx, ny, d->vx[i] - vjx, d->vy[i] - vjy, d->w[i], wj, &gx, &gy,
                    &gw);
    if (wall >= 0) {
        res->wall_force[2 * wall] += fixed_from_double(gx, overflow);
        res->wall_force[2 * wall + 1] += fixed_from_double(gy, overflow);
    }
    if (sample) add_pair_stress(sample, d->y[i], a, d->rad[j], h, nx, ny, gx, gy);
}

/* The solution everywhere (ghosts too), then the lubrication forces at u^{n+1}: on the walls,
 * and in the bulk stress on a sample step.  Returns 1 when a wall-force sum overflowed. */
static int apply_solution(lub_ctx *c, sample_accum *sample, lub_result *res)
{
    disc_arrays *d = c->d;
    const lub_params *p = c->p;
    const lub_workspace *w = c->w;
    /* the ghosts' copies are needed now only for the sample's stress; sim_step refreshes them
     * after the move */
    publish(c, w->x, sample != NULL);
    double VW[2];
    for (int ww = 0; ww < 2; ww++) VW[ww] = c->free_walls ? w->x[3 * c->n + ww] : p->wall_vy[ww];
    res->wall_vy[0] = VW[0];
    res->wall_vy[1] = VW[1];
    int overflow = 0;
    if (sample)
        for (int i = 0; i < c->n; i++)
            for (int e = w->pair_start[i]; e < w->pair_start[i + 1]; e++) {
                const int j = w->pair_j[e];
                if (d->gid[i] < d->gid[j]) /* each pair once */
                    pair_force(c, i, j, -1, VW, sample, res, &overflow);
            }
    for (int e = 0; e < w->n_wall_pairs; e++) /* walls are never owners: each pair once */
        pair_force(c, w->wall_row[e], w->wall_j[e], w->wall_id[e], VW, sample, res, &overflow);
    return overflow;
}

/* r^{n+1} = r^n + dt u^{n+1}, and the faults: a runaway or escaped disc, no convergence, an
 * overflowed wall force. */
static void move_discs(lub_ctx *c, int converged, int overflow, lub_result *res)
{
    disc_arrays *d = c->d;
    const lub_params *p = c->p;
    const double dt = p->dt;
    integrate_result *ir = &res->ires;
    for (int i = 0; i < c->n; i++) {
        double sx = d->vx[i] * dt, sy = d->vy[i] * dt;
        d->x[i] += sx;
        d->y[i] += sy;
        fault_type kind = integrate_move_fault(p->max_step, p->y_min, p->y_max, sx, sy, d->x[i], d->y[i]);
        if (!kind && !converged) kind = FAULT_LUB_NOT_CONVERGED;
        if (kind) integrate_record_fault(ir, d->gid[i], kind);
    }
    if (overflow) {
        if (!ir->n_faults) ir->fault_kind = FAULT_FIXED_OVERFLOW;
        ir->n_faults++;
    }
}

void integrate_lubrication(disc_arrays *d, const neighbor_list *nl, const lub_params *p,
                           lub_workspace *w, sample_accum *sample, lub_result *res)
{
    memset(res, 0, sizeof *res);
    SC_CHECK(nl->entry_pair != NULL, "integrate_lubrication: the half list is not made (neighbor_build_pairs)");
    const int n = d->n_owned;
    reserve(w, nl, n);
    lub_ctx c = {.d = d, .nl = nl, .p = p, .w = w, .n = n, .free_walls = p->walls_free};
    c.nv = 3 * n + (c.free_walls ? 2 : 0);
    assemble(&c, res);
    const int converged = solve(&c, res);
    const int overflow = apply_solution(&c, sample, res);
    move_discs(&c, converged, overflow, res);
}
