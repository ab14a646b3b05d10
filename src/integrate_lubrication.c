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

/* Sum over all ranks of the terms t[0..n), exactly: each term is quantised
 * at 2^-40 of the largest term anywhere (a global max, order-free), then
 * summed as integers.  NaN or inf anywhere gives NaN on every rank. */
static double exact_sum(const double *t, int n)
{
    double mx = 0;
    for (int k = 0; k < n; k++) {
        double a = fabs(t[k]);
        if (!isfinite(a)) mx = HUGE_VAL;
        else if (a > mx) mx = a;
    }
    mx = par_max_double(mx);
    if (!isfinite(mx)) return NAN;
    if (mx == 0) return 0.0;
    int e = ilogb(mx);
    int64_t s = 0;
    if (40 - e <= 1000) {
        /* t * 2^(40-e) is what ldexp gives (a power of two, in range); |it| < 2^41, so adding and
         * removing 1.5 * 2^52 rounds it to the nearest integer (ties to even) as llrint does */
        const double scale = ldexp(1.0, 40 - e), magic = 6755399441055744.0;
        for (int k = 0; k < n; k++) s += (int64_t)((t[k] * scale + magic) - magic);
    } else {
        for (int k = 0; k < n; k++) s += (int64_t)llrint(ldexp(t[k], 40 - e));
    }
    par_sum_i64(&s, 1);
    return ldexp((double)s, e - 40);
}

static void *grow(void *ptr, int *cap, int need, size_t elem)
{
    (void)cap;
    return sc_realloc(ptr, (size_t)need * elem);
}

static void reserve(lub_workspace *w, int n, int n_entries)
{
    if (n_entries > w->e_cap) {
        int c = n_entries + n_entries / 2 + 64;
        w->A = grow(w->A, NULL, c, sizeof(double));
        w->B = grow(w->B, NULL, c, sizeof(double));
        w->C = grow(w->C, NULL, c, sizeof(double));
        w->ci = grow(w->ci, NULL, c, sizeof(double));
        w->hr = grow(w->hr, NULL, c, sizeof(double));
        w->nx = grow(w->nx, NULL, c, sizeof(double));
        w->ny = grow(w->ny, NULL, c, sizeof(double));
        w->h = grow(w->h, NULL, c, sizeof(double));
        w->e_cap = c;
    }
    if (n > w->n_cap) {
        int c = n + n / 2 + 16, v = 3 * c + 2;
        w->x = grow(w->x, NULL, v, sizeof(double));
        w->r = grow(w->r, NULL, v, sizeof(double));
        w->z = grow(w->z, NULL, v, sizeof(double));
        w->p = grow(w->p, NULL, v, sizeof(double));
        w->q = grow(w->q, NULL, v, sizeof(double));
        w->b = grow(w->b, NULL, v, sizeof(double));
        w->m = grow(w->m, NULL, 5 * c + 2, sizeof(double));
        w->n_cap = c;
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

/* Pair (i, j)'s geometric factors of the rolling mode (docs/lubrication.md, "Tangential
 * lubrication"): ci = (1/a_i - 1/a_j)/2, the translation's weight in G, and hr = 1/(2R). */
static inline void rolling_factors(double ai, double aj, double *ci, double *hr)
{
    const double inv = 1.0 / (ai * aj);
    *ci = 0.5 * (aj - ai) * inv;
    *hr = 0.5 * (ai + aj) * inv;
}

/* The resistance of a lubricated pair felt by i from the relative motion of i against j
 * (e = u_i - u_j, spins wi, wj; ci, hr from rolling_factors, kept per list entry so that the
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

static const double NO_WALL_VX[2] = {0.0, 0.0};

/* Puts owned values v (3 per disc) into the velocity arrays and refreshes
 * the ghosts' copies. */
static void publish(lub_ctx *c, const double *v)
{
    disc_arrays *d = c->d;
    for (int i = 0; i < c->n; i++) {
        d->vx[i] = v[3 * i];
        d->vy[i] = v[3 * i + 1];
        d->w[i] = v[3 * i + 2];
    }
    if (c->p->refresh) c->p->refresh(c->p->refresh_ctx, d);
}

static inline double disc_mass(const lub_params *p, double a) { return p->rho * M_PI * a * a; }

/* out = K v (v's owned part already published to the velocity arrays). */
static void matvec(lub_ctx *c, const double *v, double *out)
{
    disc_arrays *d = c->d;
    const neighbor_list *nl = c->nl;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const double inv_dt = 1.0 / p->dt;
    double *wt[2] = {w->terms, w->terms + nl->start[c->n]};
    int nwt[2] = {0, 0};
    const double PW[2] = {c->free_walls ? v[3 * c->n] : 0.0, c->free_walls ? v[3 * c->n + 1] : 0.0};
    for (int i = 0; i < c->n; i++) {
        const double a = d->rad[i], m = disc_mass(p, a);
        const double pxi = v[3 * i], pyi = v[3 * i + 1], pwi = v[3 * i + 2];
        double fx = (m * inv_dt + p->zeta) * pxi, fy = (m * inv_dt + p->zeta) * pyi;
        double tq = (0.5 * m * a * a * inv_dt + p->zeta_r_coeff * a * a) * pwi;
        for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
            const double A = w->A[k];
            if (A == 0.0) continue;
            const int j = nl->idx[k];
            const int wall = wall_of(p, d->gid[j]);
            double pxj, pyj, pwj; /* a wall's x-velocity is known: not part of K */
            partner_velocity(d, j, wall, NO_WALL_VX, PW, &pxj, &pyj, &pwj);
            double gx, gy, gw;
            pair_resistance(A, w->B[k], w->C[k], w->ci[k], w->hr[k], a, d->rad[j], w->nx[k], w->ny[k],
                            pxi - pxj, pyi - pyj, pwi, pwj, &gx, &gy, &gw);
            fx += gx;
            fy += gy;
            tq += gw;
            if (wall >= 0 && c->free_walls) wt[wall][nwt[wall]++] = -gy;
        }
        out[3 * i] = fx;
        out[3 * i + 1] = fy;
        out[3 * i + 2] = tq;
    }
    if (c->free_walls)
        for (int ww = 0; ww < 2; ww++)
            out[3 * c->n + ww] = p->wall_zeta[ww] * PW[ww] + exact_sum(wt[ww], nwt[ww]);
}

/* <u, v> over all ranks, exactly; wall entries (the same on every rank) once. */
static double dot(lub_ctx *c, const double *u, const double *v)
{
    double *t = c->w->terms;
    for (int i = 0; i < c->n; i++)
        t[i] = u[3 * i] * v[3 * i] + u[3 * i + 1] * v[3 * i + 1] + u[3 * i + 2] * v[3 * i + 2];
    double s = exact_sum(t, c->n);
    if (c->free_walls) s += u[3 * c->n] * v[3 * c->n] + u[3 * c->n + 1] * v[3 * c->n + 1];
    return s;
}

static void precondition(lub_ctx *c, const double *r, double *z)
{
    const double *m = c->w->m;
    for (int i = 0; i < c->n; i++) {
        const double *q = m + 5 * i;
        z[3 * i] = q[0] * r[3 * i] + q[1] * r[3 * i + 1];
        z[3 * i + 1] = q[2] * r[3 * i] + q[3] * r[3 * i + 1];
        z[3 * i + 2] = q[4] * r[3 * i + 2];
    }
    if (c->free_walls)
        for (int ww = 0; ww < 2; ww++) z[3 * c->n + ww] = m[5 * c->n + ww] * r[3 * c->n + ww];
}

/* One disc's row of M/dt + Z + R (docs/lubrication.md): the right-hand side and the disc's own
 * diagonal block, which its pairs add to and the preconditioner inverts. */
typedef struct {
    double bx, by, bw;         /* right-hand side */
    double kxx, kyy, kxy, kww; /* 2x2 translational block, rotational diagonal */
} disc_row;

/* Free walls: per wall pair, the known part of the lubrication force on the wall and the
 * pair's term of the wall's diagonal; summed exactly (collective) once every disc is done. */
typedef struct {
    double *force[2], *diag[2];
    int n[2];
} wall_terms;

/* Disc i's pairs at r^n: coefficients, normal and gap kept per list entry for the solve and the
 * forces after it; their resistance on the diagonal block; a wall disc's known velocity moves to
 * the right-hand side. */
static void assemble_pairs(lub_ctx *c, int i, disc_row *row, wall_terms *wt, lub_result *res)
{
    const disc_arrays *d = c->d;
    const neighbor_list *nl = c->nl;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const double xi = d->x[i], yi = d->y[i], a = d->rad[i];
    for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
        const int j = nl->idx[k];
        const double dx = periodic_dx(d->x[j] - xi, p->length_x), dy = d->y[j] - yi;
        const double rr = sqrt(dx * dx + dy * dy);
        double A, B, C;
        if (!lub_pair_coeffs(rr, a, d->rad[j], p->hmin, p->hmax, &A, &B, &C)) {
            w->A[k] = 0.0; /* beyond lub_hmax: the solve and the forces skip it */
            continue;
        }
        const double nx = dx / rr, ny = dy / rr, h = rr - (a + d->rad[j]);
        w->A[k] = A;
        w->B[k] = B;
        w->C[k] = C;
        w->nx[k] = nx;
        w->ny[k] = ny;
        w->h[k] = h;
        res->n_pairs++;
        if (h < res->min_gap) res->min_gap = h;
        /* the pair's self block: slip and rolling along t t^T, B + C ci^2; spin a^2 (B + C hr^2) */
        double ci, hr;
        rolling_factors(a, d->rad[j], &ci, &hr);
        w->ci[k] = ci;
        w->hr[k] = hr;
        const double Bt = B + C * ci * ci;
        row->kxx += A * nx * nx + Bt * ny * ny;
        row->kyy += A * ny * ny + Bt * nx * nx;
        row->kxy += (A - Bt) * nx * ny;
        row->kww += (B + C * hr * hr) * a * a;
        const int wall = wall_of(p, d->gid[j]);
        if (wall < 0) continue;
        /* a wall disc (no spin) at its wall's known velocity: minus the resistance at
         * e = u_i - u_j = -u_j goes to the right-hand side; the same with the other sign is the
         * known part of the force of i on the wall (free walls) */
        const double vjx = p->wall_vx[wall], vjy = c->free_walls ? 0.0 : p->wall_vy[wall];
        double gx, gy, gw;
        pair_resistance(A, B, C, ci, hr, a, d->rad[j], nx, ny, -vjx, -vjy, 0.0, 0.0, &gx, &gy, &gw);
        row->bx -= gx;
        row->by -= gy;
        row->bw -= gw;
        if (c->free_walls) {
            wt->force[wall][wt->n[wall]] = gy;
            wt->diag[wall][wt->n[wall]++] = A * ny * ny + Bt * nx * nx;
        }
    }
}

/* Block Jacobi (docs/lubrication.md, "Solver"): the inverse of the disc's 2x2 translational
 * block and of its rotational diagonal, 5 numbers a disc. */
static void set_preconditioner_block(double *pc, const disc_row *row)
{
    const double det = row->kxx * row->kyy - row->kxy * row->kxy;
    pc[0] = row->kyy / det;
    pc[1] = -row->kxy / det;
    pc[2] = -row->kxy / det;
    pc[3] = row->kxx / det;
    pc[4] = 1.0 / row->kww;
}

/* Disc i's row: inertia and drag on the diagonal; the last velocity, the contact force and the
 * fluid's flow on the right; then its pairs.  The solve starts from the last velocity. */
static void assemble_disc(lub_ctx *c, int i, wall_terms *wt, lub_result *res)
{
    const disc_arrays *d = c->d;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    const double inv_dt = 1.0 / p->dt, omega_f = -0.5 * p->gdot;
    const double yi = d->y[i], a = d->rad[i];
    const double mass = disc_mass(p, a), inertia = 0.5 * mass * a * a;
    const double zr = p->zeta_r_coeff * a * a;
    const double ufx = p->gdot * (yi - p->y_mid);
    const double ufy = p->compaction_v0 + p->compaction_rate * (yi - p->compaction_y0);
    disc_row row = {
        .bx = mass * inv_dt * d->vx[i] + d->fx[i] + p->zeta * ufx,
        .by = mass * inv_dt * d->vy[i] + d->fy[i] + p->zeta * ufy,
        .bw = inertia * inv_dt * d->w[i] + d->tq[i] + zr * omega_f,
        .kxx = mass * inv_dt + p->zeta, .kyy = mass * inv_dt + p->zeta, .kxy = 0, .kww = inertia * inv_dt + zr,
    };
    assemble_pairs(c, i, &row, wt, res);
    w->b[3 * i] = row.bx;
    w->b[3 * i + 1] = row.by;
    w->b[3 * i + 2] = row.bw;
    set_preconditioner_block(w->m + 5 * i, &row);
    w->x[3 * i] = d->vx[i];
    w->x[3 * i + 1] = d->vy[i];
    w->x[3 * i + 2] = d->w[i];
}

/* Free walls: each wall's row (its y-velocity is an unknown) from the exact sums of its pairs'
 * terms, its scalar preconditioner, and the last velocity to start from.  Collective. */
static void assemble_walls(lub_ctx *c, const wall_terms *wt)
{
    const int n = c->n;
    const lub_params *p = c->p;
    lub_workspace *w = c->w;
    for (int ww = 0; ww < 2; ww++) {
        /* sign: zeta_w V - F_lub,y(unknowns) = F_c,y -/+ P L + F_lub,y(known) */
        w->b[3 * n + ww] = p->wall_rhs[ww] + exact_sum(wt->force[ww], wt->n[ww]);
        w->m[5 * n + ww] = 1.0 / (p->wall_zeta[ww] + exact_sum(wt->diag[ww], wt->n[ww]));
        w->x[3 * n + ww] = p->wall_vy[ww];
    }
}

/* The system at r^n: pair geometry and coefficients, right-hand side, preconditioner, start. */
static void assemble(lub_ctx *c, lub_result *res)
{
    lub_workspace *w = c->w;
    const int n_entries = c->nl->start[c->n];
    wall_terms wt = {.force = {w->terms, w->terms + n_entries},
                     .diag = {w->terms + 2 * n_entries, w->terms + 3 * n_entries}};
    res->min_gap = HUGE_VAL;
    for (int i = 0; i < c->n; i++) assemble_disc(c, i, &wt, res);
    if (c->free_walls) assemble_walls(c, &wt);
}

/* Preconditioned conjugate gradients (the matrix is symmetric positive definite) from the last
 * step's velocities; every dot product is an exact sum, so every rank iterates alike.  Returns
 * whether it converged. */
static int solve(lub_ctx *c, lub_result *res)
{
    lub_workspace *w = c->w;
    double *b = w->b, *x = w->x, *r = w->r, *z = w->z, *pp = w->p, *q = w->q;
    precondition(c, b, z);
    const double bpb = dot(c, b, z);
    const double tol2 = c->p->tol * c->p->tol * bpb;
    publish(c, x);
    matvec(c, x, q);
    for (int k = 0; k < c->nv; k++) r[k] = b[k] - q[k];
    precondition(c, r, z);
    double rz = dot(c, r, z);
    memcpy(pp, z, (size_t)c->nv * sizeof *pp);
    int it = 0, ok = isfinite(rz) && rz <= tol2;
    while (!ok && it < c->p->max_iter && isfinite(rz)) {
        publish(c, pp);
        matvec(c, pp, q);
        const double pq = dot(c, pp, q);
        if (!(pq > 0)) break;
        const double alpha = rz / pq;
        for (int k = 0; k < c->nv; k++) {
            x[k] += alpha * pp[k];
            r[k] -= alpha * q[k];
        }
        precondition(c, r, z);
        const double rz_new = dot(c, r, z);
        it++;
        if (rz_new <= tol2) {
            ok = 1;
            break;
        }
        const double beta = rz_new / rz;
        rz = rz_new;
        for (int k = 0; k < c->nv; k++) pp[k] = z[k] + beta * pp[k];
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

/* The solution everywhere (ghosts too), then the lubrication forces at u^{n+1}: on the walls,
 * and in the bulk stress on a sample step.  Returns 1 when a wall-force sum overflowed. */
static int apply_solution(lub_ctx *c, sample_accum *sample, lub_result *res)
{
    disc_arrays *d = c->d;
    const neighbor_list *nl = c->nl;
    const lub_params *p = c->p;
    const lub_workspace *w = c->w;
    publish(c, w->x);
    double VW[2];
    for (int ww = 0; ww < 2; ww++) VW[ww] = c->free_walls ? w->x[3 * c->n + ww] : p->wall_vy[ww];
    res->wall_vy[0] = VW[0];
    res->wall_vy[1] = VW[1];
    int overflow = 0;
    for (int i = 0; i < c->n; i++) {
        const double a = d->rad[i];
        const int64_t gi = d->gid[i];
        for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
            const double A = w->A[k];
            if (A == 0.0) continue;
            const int j = nl->idx[k];
            const int wall = wall_of(p, d->gid[j]);
            const int64_t gj = d->gid[j];
            if (wall < 0 && !sample) continue;
            double vjx, vjy, wj;
            partner_velocity(d, j, wall, p->wall_vx, VW, &vjx, &vjy, &wj);
            const double nx = w->nx[k], ny = w->ny[k];
            double gx, gy, gw; /* (gx, gy): force exerted by i on j */
            pair_resistance(A, w->B[k], w->C[k], w->ci[k], w->hr[k], a, d->rad[j], nx, ny, d->vx[i] - vjx,
                            d->vy[i] - vjy, d->w[i], wj, &gx, &gy, &gw);
            if (wall >= 0) {
                res->wall_force[2 * wall] += fixed_from_double(gx, &overflow);
                res->wall_force[2 * wall + 1] += fixed_from_double(gy, &overflow);
            }
            if (sample && gi < gj) /* each pair once; walls are never owners */
                add_pair_stress(sample, d->y[i], a, d->rad[j], w->h[k], nx, ny, gx, gy);
        }
    }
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
    const int n = d->n_owned;
    reserve(w, n, nl->start[n]);
    lub_ctx c = {.d = d, .nl = nl, .p = p, .w = w, .n = n, .free_walls = p->walls_free};
    c.nv = 3 * n + (c.free_walls ? 2 : 0);
    assemble(&c, res);
    const int converged = solve(&c, res);
    const int overflow = apply_solution(&c, sample, res);
    move_discs(&c, converged, overflow, res);
}
