/* neighbor.c: cell binning, Verlet-list build and history merge. */
#include "neighbor.h"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"

void neighbor_init(neighbor_list *nl, int with_history)
{
    memset(nl, 0, sizeof *nl);
    nl->with_history = with_history;
}

void neighbor_release_pairs(neighbor_list *nl)
{
    free(nl->pair_i); free(nl->pair_j); free(nl->pair_k); free(nl->pair_m);
    free(nl->pair_f); free(nl->pair_delta); free(nl->entry_pair); free(nl->wall_start); free(nl->sum_slot);
    nl->sum_slot = NULL;
    free(nl->block_pair); free(nl->block_single); free(nl->block_slot);
    nl->pair_i = nl->pair_j = nl->pair_k = nl->pair_m = nl->entry_pair = nl->wall_start = NULL;
    nl->block_pair = nl->block_single = nl->block_slot = NULL;
    nl->pair_f = nl->pair_delta = NULL;
    nl->n_pairs = nl->cap_pairs = nl->n_blocks = 0;
}

void neighbor_free(neighbor_list *nl)
{
    neighbor_release_pairs(nl);
    free(nl->start); free(nl->idx); free(nl->xi);
    free(nl->cell_start); free(nl->cell_items);
    free(nl->order); free(nl->tmp);
    memset(nl, 0, sizeof *nl);
}

/* Between rebuilds the force loop needs only the lists: the cell grid and
 * the sort scratch are freed (memory per disc is what limits N per node). */
void neighbor_release_scratch(neighbor_list *nl)
{
    free(nl->cell_start); free(nl->cell_items);
    free(nl->order); free(nl->tmp);
    nl->cell_start = nl->cell_items = nl->order = NULL;
    nl->tmp = NULL;
    nl->cap_cells = nl->cap_items = nl->cap_order = 0;
}

/* The entries (and springs), once the history holds the springs: the build
 * rewrites all of them, sized from the last build's count (last_entries). */
void neighbor_release_entries(neighbor_list *nl)
{
    neighbor_release_pairs(nl);
    free(nl->idx); free(nl->xi);
    nl->idx = NULL;
    nl->xi = NULL;
    nl->cap_entries = 0;
}

void history_init(contact_history *h) { memset(h, 0, sizeof *h); }

void history_free(contact_history *h)
{
    free(h->start); free(h->gid); free(h->xi);
    memset(h, 0, sizeof *h);
}

void history_reserve(contact_history *h, int n_discs, int n_entries)
{
    if (n_discs + 1 > h->cap_start) {
        h->cap_start = n_discs + 1 + n_discs / 8;
        h->start = sc_realloc(h->start, (size_t)h->cap_start * sizeof *h->start);
    }
    if (n_entries > h->cap_entries) {
        h->cap_entries = n_entries + n_entries / 8 + 16;
        h->gid = sc_realloc(h->gid, (size_t)h->cap_entries * sizeof *h->gid);
        h->xi = sc_realloc(h->xi, (size_t)h->cap_entries * sizeof *h->xi);
    }
}

static inline double binning_x(const disc_arrays *d, int j, double length_x)
{
    return periodic_wrap(d->x[j], length_x) + d->shift[j] * length_x;
}

typedef struct {
    int64_t gid;
    int idx;
} candidate;

/* Cell layout of a grid: cells at least cell_size wide, covering the range. */
typedef struct {
    int ncx, ncy;
    double csx, csy;
} cell_layout;

static cell_layout grid_layout(const neighbor_grid *g)
{
    cell_layout c;
    c.ncx = (int)floor((g->x_hi - g->x_lo) / g->cell_size);
    c.ncy = (int)floor((g->y_hi - g->y_lo) / g->cell_size);
    if (c.ncx < 1) c.ncx = 1;
    if (c.ncy < 1) c.ncy = 1;
    c.csx = (g->x_hi - g->x_lo) / c.ncx;
    c.csy = (g->y_hi - g->y_lo) / c.ncy;
    return c;
}

/* Cell of a point at binning position (xb, y), clamped into the grid. */
static inline int grid_cell(const neighbor_grid *g, const cell_layout *c, double xb, double y)
{
    int cx = (int)floor((xb - g->x_lo) / c->csx);
    int cy = (int)floor((y - g->y_lo) / c->csy);
    cx = cx < 0 ? 0 : cx >= c->ncx ? c->ncx - 1 : cx;
    cy = cy < 0 ? 0 : cy >= c->ncy ? c->ncy - 1 : cy;
    return cy * c->ncx + cx;
}

#define MAX_CANDIDATES 256

static void grow_entries(neighbor_list *nl, int cap)
{
    nl->cap_entries = cap;
    nl->idx = sc_realloc(nl->idx, (size_t)cap * sizeof(int));
    if (nl->with_history) nl->xi = sc_realloc(nl->xi, (size_t)cap * sizeof(double));
}

/* Numbers the pairs of the half list block by block (block_discs discs per
 * block), mirrored pairs first in each block; fills entry_pair, wall_start,
 * block_pair and block_single.  Returns 0 when the blocks cannot be stepped
 * one after the other: a pair without a mirror whose owned partner lies in
 * an earlier block (a partner listed through another periodic image, in a
 * strip a few discs wide) would read that partner after it has moved. */
static int number_pairs(neighbor_list *nl, int first_wall, int block_discs)
{
    const int n_own = nl->n_owned, n_entries = nl->start[n_own];
    const int n_blocks = n_own ? (n_own + block_discs - 1) / block_discs : 0;
    nl->block_discs = block_discs;
    nl->n_blocks = n_blocks;
    nl->block_pair = sc_realloc(nl->block_pair, (size_t)(n_blocks + 1) * sizeof(int));
    nl->block_single = sc_realloc(nl->block_single, (size_t)(n_blocks + 1) * sizeof(int));
    nl->block_single[n_blocks] = 0;
    for (int k = 0; k < n_entries; k++) nl->entry_pair[k] = -1;
    int p = 0;
    for (int b = 0; b < n_blocks; b++) {
        const int i0 = b * block_discs, i1 = neighbor_block_end(nl, b);
        nl->block_pair[b] = p;
        for (int i = i0; i < i1; i++) {
            const int k0 = nl->start[i];
            int kw = nl->start[i + 1];
            while (kw > k0 && nl->idx[kw - 1] >= first_wall) kw--;
            nl->wall_start[i] = kw;
            for (int k = k0; k < kw; k++) {
                const int j = nl->idx[k];
                if (nl->entry_pair[k] != -1 || j < i || j >= n_own) continue; /* a mirror side, or no mirror */
                for (int q = nl->start[j]; q < nl->start[j + 1]; q++)
                    if (nl->idx[q] == i) {
                        nl->entry_pair[k] = p << 1;
                        nl->entry_pair[q] = p << 1 | 1;
                        p++;
                        break;
                    }
            }
        }
        nl->block_single[b] = p;
        for (int i = i0; i < i1; i++)
            for (int k = nl->start[i]; k < nl->wall_start[i]; k++) {
                if (nl->entry_pair[k] != -1) continue;
                const int j = nl->idx[k];
                if (j < i0) return 0; /* owned (j < n_own), in an earlier block */
                nl->entry_pair[k] = p++ << 1;
            }
    }
    nl->block_pair[n_blocks] = p;
    nl->n_pairs = p;
    return 1;
}

/* The ring slot of pair p (its block found by bisection). */
static int ring_slot(const neighbor_list *nl, int p)
{
    int lo = 0, hi = nl->n_blocks - 1; /* the block: the last with block_pair <= p */
    while (lo < hi) {
        const int mid = (lo + hi + 1) / 2;
        if (nl->block_pair[mid] <= p) lo = mid;
        else hi = mid - 1;
    }
    return nl->block_slot[lo] + (p - nl->block_pair[lo]);
}

/* Places the blocks in the ring: one after the other, a block that would
 * run past the end starting again at 0.  In the unwrapped sequence of
 * slots, a pair's slot is reused n_slots later, so block b may read pair p
 * only if b's last slot lies less than n_slots after p's: n_slots grows
 * (from the widest span, in powers of two) until every block satisfies
 * that for the oldest pair its discs read. */
static void place_ring(neighbor_list *nl)
{
    const int nb = nl->n_blocks;
    nl->block_slot = sc_realloc(NULL, (size_t)(nb + 1) * sizeof(int));
    long long *lin = sc_realloc(NULL, (size_t)(nb + 1) * sizeof(long long)); /* unwrapped starts */
    int *oldest = sc_realloc(NULL, (size_t)(nb + 1) * sizeof(int));
    int widest = 1;
    for (int b = 0; b < nb; b++) {
        oldest[b] = nl->block_pair[b];
        for (int k = nl->start[b * nl->block_discs]; k < nl->start[neighbor_block_end(nl, b)]; k++)
            if (nl->entry_pair[k] >= 0 && nl->entry_pair[k] >> 1 < oldest[b]) oldest[b] = nl->entry_pair[k] >> 1;
        if (nl->block_pair[b + 1] - oldest[b] > widest) widest = nl->block_pair[b + 1] - oldest[b];
    }
    int n_slots = 64;
    while (n_slots < widest) n_slots *= 2;
    for (;;) {
        long long at = 0;
        for (int b = 0; b < nb; b++) {
            const int np = nl->block_pair[b + 1] - nl->block_pair[b];
            if (at % n_slots + np > n_slots) at += n_slots - at % n_slots; /* to the ring's start */
            lin[b] = at;
            nl->block_slot[b] = (int)(at % n_slots);
            at += np;
        }
        int fits = 1;
        for (int b = 0; b < nb && fits; b++) {
            int a = b; /* the block of the oldest pair b reads */
            while (nl->block_pair[a] > oldest[b]) a--;
            const long long first = lin[a] + (oldest[b] - nl->block_pair[a]);
            fits = lin[b] + (nl->block_pair[b + 1] - nl->block_pair[b]) - first <= n_slots;
        }
        if (fits) break;
        n_slots *= 2;
    }
    nl->block_slot[nb] = 0;
    nl->n_slots = n_slots;
    free(lin);
    free(oldest);
}

/* Pass 2's fixed-width entry table (neighbor_list.sum_slot): the width
 * covers the entries of all but about 2 % of the discs. */
static void build_sum_slots(neighbor_list *nl)
{
    enum { MAX_WIDTH = 16 };
    const int n_own = nl->n_owned;
    int count[MAX_WIDTH + 2] = {0};
    for (int i = 0; i < n_own; i++) {
        const int n = nl->wall_start[i] - nl->start[i];
        count[n < MAX_WIDTH + 1 ? n : MAX_WIDTH + 1]++;
    }
    int width = MAX_WIDTH, beyond = 0;
    for (int m = MAX_WIDTH + 1; m > 2; m--) { /* beyond: discs with more than m - 1 entries */
        beyond += count[m];
        if (beyond > n_own / 50) break;
        width = m - 1;
    }
    nl->sum_width = width;
    nl->sum_slot = sc_realloc(NULL, ((size_t)n_own * width + 1) * sizeof(int));
    const int pad = nl->n_slots << 1;
    for (int i = 0; i < n_own; i++) {
        const int k0 = nl->start[i], n = nl->wall_start[i] - k0;
        for (int q = 0; q < width; q++) nl->sum_slot[(size_t)i * width + q] = q < n ? nl->entry_pair[k0 + q] : pad;
    }
}

/* The half list.  A pair's force has the same bits from either side
 * (minimum image, commutative sums; see contact.c), so the stepping kernel
 * computes each pair once and the per-disc sums still run over the full,
 * id-ordered lists.  A pair of owned discs whose mirror entry is not found
 * (a partner listed through another periodic image) is computed from both
 * sides, like a pair with a ghost.  Wall images (local index >= first_wall)
 * close every list and stay out. */
void neighbor_build_pairs(neighbor_list *nl, int first_wall)
{
    neighbor_release_pairs(nl);
    const int n_own = nl->n_owned, n_entries = nl->start[n_own];
    nl->entry_pair = sc_realloc(NULL, (size_t)(n_entries + 1) * sizeof(int));
    nl->wall_start = sc_realloc(NULL, (size_t)(n_own + 1) * sizeof(int));
    if (!number_pairs(nl, first_wall, NEIGHBOR_BLOCK_DISCS))
        number_pairs(nl, first_wall, n_own > 0 ? n_own : 1); /* one block: always valid */
    nl->cap_pairs = nl->n_pairs + 1;
    const size_t bytes = (size_t)nl->cap_pairs * sizeof(int);
    nl->pair_i = sc_realloc(NULL, bytes);
    nl->pair_j = sc_realloc(NULL, bytes);
    nl->pair_k = sc_realloc(NULL, bytes);
    nl->pair_m = sc_realloc(NULL, bytes);
    place_ring(nl);
    const size_t ring = (size_t)nl->n_slots + 1; /* the last: the padding slot */
    nl->pair_f = sc_realloc(NULL, 3 * ring * sizeof(double));
    nl->pair_f[2 * nl->n_slots] = nl->pair_f[2 * nl->n_slots + 1] = nl->pair_f[2 * ring + nl->n_slots] = -0.0;
    for (int i = 0; i < n_own; i++)
        for (int k = nl->start[i]; k < nl->wall_start[i]; k++) {
            const int e = nl->entry_pair[k], p = e >> 1;
            nl->entry_pair[k] = ring_slot(nl, p) << 1 | (e & 1); /* from now on: the ring slot */
            if (e & 1) {
                nl->pair_m[p] = k;
                continue;
            }
            nl->pair_i[p] = i;
            nl->pair_j[p] = nl->idx[k];
            nl->pair_k[p] = k;
            nl->pair_m[p] = -1; /* until its mirror, in a later disc's list, is met */
        }
    build_sum_slots(nl);
}

void neighbor_build(neighbor_list *nl, const disc_arrays *d, const neighbor_grid *g,
                    const contact_history *hist)
{
    neighbor_release_pairs(nl); /* made anew from these lists when first needed */
    const int n_local = discs_n_local(d), n_own = d->n_owned;
    const double L = g->length_x, skin = g->skin;
    const cell_layout cl = grid_layout(g);
    const int ncx = cl.ncx, ncy = cl.ncy, n_cells = ncx * ncy;

    if (2 * (n_cells + 1) > nl->cap_cells) { /* offsets, then fill cursors */
        nl->cap_cells = 2 * (n_cells + 1);
        nl->cell_start = sc_realloc(nl->cell_start, (size_t)nl->cap_cells * sizeof(int));
    }
    if (2 * n_local > nl->cap_items) { /* items, then each entry's cell */
        nl->cap_items = 2 * n_local + n_local / 8 + 64;
        nl->cell_items = sc_realloc(nl->cell_items, (size_t)nl->cap_items * sizeof(int));
    }
    int *cell_of = nl->cell_items + n_local;
    memset(nl->cell_start, 0, (size_t)(n_cells + 1) * sizeof(int));
    for (int j = 0; j < n_local; j++) {
        cell_of[j] = grid_cell(g, &cl, binning_x(d, j, L), d->y[j]);
        nl->cell_start[cell_of[j] + 1]++;
    }
    for (int c = 0; c < n_cells; c++) nl->cell_start[c + 1] += nl->cell_start[c];
    /* counting sort; the fill order within a cell is the local order */
    {
        int *fill = nl->cell_start + n_cells + 1;
        memcpy(fill, nl->cell_start, (size_t)n_cells * sizeof(int));
        for (int j = 0; j < n_local; j++) nl->cell_items[fill[cell_of[j]]++] = j;
    }

    if (n_own + 1 > nl->cap_start) {
        nl->cap_start = n_own + 1 + n_own / 8;
        nl->start = sc_realloc(nl->start, (size_t)nl->cap_start * sizeof(int));
    }
    nl->n_owned = n_own;
    int n_entries = 0;
    if (nl->last_entries + nl->last_entries / 16 + 1024 > nl->cap_entries) /* the last build's count */
        grow_entries(nl, nl->last_entries + nl->last_entries / 16 + 1024);
    candidate cand[MAX_CANDIDATES];
    for (int i = 0; i < n_own; i++) {
        nl->start[i] = n_entries;
        int cx = cell_of[i] % ncx, cy = cell_of[i] / ncx, nc = 0;
        for (int oy = -1; oy <= 1; oy++) {
            int y = cy + oy;
            if (y < 0 || y >= ncy) continue;
            for (int ox = -1; ox <= 1; ox++) {
                int x = cx + ox;
                if (x < 0 || x >= ncx) continue;
                int c = y * ncx + x;
                for (int p = nl->cell_start[c]; p < nl->cell_start[c + 1]; p++) {
                    int j = nl->cell_items[p];
                    if (d->gid[j] == d->gid[i]) continue; /* itself, or its own periodic image */
                    double dx = periodic_dx(d->x[j] - d->x[i], L), dy = d->y[j] - d->y[i];
                    double cut = d->rad[i] + d->rad[j] + skin;
                    if (dx * dx + dy * dy >= cut * cut) continue;
                    SC_CHECK(nc < MAX_CANDIDATES, "disc %lld has more than %d neighbours",
                             (long long)d->gid[i], MAX_CANDIDATES);
                    /* insertion by gid keeps the canonical order; same gid
                     * (two images of one disc) is kept once */
                    int q = nc;
                    while (q > 0 && cand[q - 1].gid > d->gid[j]) q--;
                    if (q > 0 && cand[q - 1].gid == d->gid[j]) continue;
                    memmove(&cand[q + 1], &cand[q], (size_t)(nc - q) * sizeof *cand);
                    cand[q].gid = d->gid[j];
                    cand[q].idx = j;
                    nc++;
                }
            }
        }
        if (n_entries + nc > nl->cap_entries) grow_entries(nl, n_entries + nc + (n_entries + nc) / 8 + 1024);
        int h = hist ? hist->start[i] : 0, h_end = hist ? hist->start[i + 1] : 0;
        for (int q = 0; q < nc; q++) {
            nl->idx[n_entries + q] = cand[q].idx;
            if (!nl->with_history) continue;
            double xi = 0;
            while (h < h_end && hist->gid[h] < cand[q].gid) h++;
            if (h < h_end && hist->gid[h] == cand[q].gid) xi = hist->xi[h];
            nl->xi[n_entries + q] = xi;
        }
        n_entries += nc;
    }
    nl->start[n_own] = n_entries;
    nl->last_entries = n_entries;
}

void neighbor_sort_owned(neighbor_list *nl, disc_arrays *d, const neighbor_grid *g,
                         contact_history *hist, contact_history *scratch)
{
    const int n = d->n_owned;
    const double L = g->length_x;
    const cell_layout cl = grid_layout(g);
    const int n_cells = cl.ncx * cl.ncy;
    if (n > nl->cap_order || n_cells + 1 > nl->cap_order) {
        nl->cap_order = (n > n_cells + 1 ? n : n_cells + 1) + 16;
        nl->order = sc_realloc(nl->order, 2 * (size_t)nl->cap_order * sizeof(int));
        nl->tmp = sc_realloc(nl->tmp, (size_t)nl->cap_order * sizeof(double));
    }
    int *count = nl->order + nl->cap_order, *order = nl->order;
    int *key = (int *)nl->tmp; /* the keys live in tmp until the order is known */
    memset(count, 0, (size_t)(n_cells + 1) * sizeof(int));
    for (int i = 0; i < n; i++) {
        key[i] = grid_cell(g, &cl, periodic_wrap(d->x[i], L), d->y[i]);
        count[key[i] + 1]++;
    }
    for (int c = 0; c < n_cells; c++) count[c + 1] += count[c];
    for (int i = 0; i < n; i++) order[count[key[i]]++] = i;

    double *tmp = nl->tmp;
    double *fields[] = {d->x, d->y, d->vx, d->vy, d->w, d->rad};
    for (size_t f = 0; f < sizeof fields / sizeof *fields; f++) {
        for (int k = 0; k < n; k++) tmp[k] = fields[f][order[k]];
        memcpy(fields[f], tmp, (size_t)n * sizeof(double));
    }
    int64_t *gtmp = (int64_t *)(void *)tmp;
    for (int k = 0; k < n; k++) gtmp[k] = d->gid[order[k]];
    memcpy(d->gid, gtmp, (size_t)n * sizeof(int64_t));
    for (int k = 0; k < n; k++) {
        d->shift[k] = 0;
        d->wall_index[k] = -1;
    }
    history_reserve(scratch, n, hist->start[n]);
    int m = 0;
    for (int k = 0; k < n; k++) {
        int i = order[k];
        scratch->start[k] = m;
        for (int q = hist->start[i]; q < hist->start[i + 1]; q++, m++) {
            scratch->gid[m] = hist->gid[q];
            scratch->xi[m] = hist->xi[q];
        }
    }
    scratch->start[n] = m;
    scratch->n_discs = n;
    contact_history t = *hist;
    *hist = *scratch;
    *scratch = t;
}

int neighbor_live_springs(const neighbor_list *nl, const disc_arrays *d, int i, int64_t *gid, double *xi)
{
    int m = 0;
    if (!nl->with_history) return 0;
    for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
        if (nl->xi[k] == 0.0) continue;
        gid[m] = d->gid[nl->idx[k]];
        xi[m] = nl->xi[k];
        m++;
    }
    return m;
}

void neighbor_extract_history(const neighbor_list *nl, const disc_arrays *d, contact_history *h)
{
    int n_own = nl->n_owned, n_live = 0;
    if (nl->with_history)
        for (int k = 0; k < nl->start[n_own]; k++) n_live += nl->xi[k] != 0.0;
    history_reserve(h, n_own, n_live);
    h->n_discs = n_own;
    int m = 0;
    for (int i = 0; i < n_own; i++) {
        h->start[i] = m;
        m += neighbor_live_springs(nl, d, i, h->gid + m, h->xi + m);
    }
    h->start[n_own] = m;
}

int neighbor_brute_force(const disc_arrays *d, int i, double length_x, double skin,
                         int64_t *out_gid, int max_out)
{
    int n = 0, n_local = discs_n_local(d);
    for (int j = 0; j < n_local; j++) {
        if (j == i || d->gid[j] == d->gid[i]) continue; /* i's own periodic ghost too */
        double dx = periodic_dx(d->x[j] - d->x[i], length_x), dy = d->y[j] - d->y[i];
        double cut = d->rad[i] + d->rad[j] + skin;
        if (dx * dx + dy * dy >= cut * cut) continue;
        int dup = 0;
        for (int q = 0; q < n; q++) dup |= out_gid[q] == d->gid[j];
        if (!dup && n < max_out) out_gid[n++] = d->gid[j];
    }
    return n;
}

void neighbor_largest_departure(int n, const double affine[5], const double *restrict x,
                                const double *restrict y, const double *restrict x_build,
                                const double *restrict y_build, double *a2_out, double *e2_out)
{
    const double y0 = affine[0], bx = affine[1], by = affine[2], gx = affine[3], gy = affine[4];
    double a2 = 0, e2 = 0;
    int i = 0;
#ifdef __SSE2__
    /* two discs per register: maxpd ignores a NaN like the scalar test */
    __m128d va = _mm_setzero_pd(), ve = _mm_setzero_pd();
    for (; i + 1 < n; i += 2) {
        const __m128d ex = _mm_sub_pd(_mm_loadu_pd(x + i), _mm_loadu_pd(x_build + i));
        const __m128d ey = _mm_sub_pd(_mm_loadu_pd(y + i), _mm_loadu_pd(y_build + i));
        const __m128d sy = _mm_sub_pd(_mm_loadu_pd(y_build + i), _mm_set1_pd(y0));
        const __m128d nx = _mm_sub_pd(ex, _mm_add_pd(_mm_set1_pd(bx), _mm_mul_pd(_mm_set1_pd(gx), sy)));
        const __m128d ny = _mm_sub_pd(ey, _mm_add_pd(_mm_set1_pd(by), _mm_mul_pd(_mm_set1_pd(gy), sy)));
        va = _mm_max_pd(_mm_add_pd(_mm_mul_pd(ex, ex), _mm_mul_pd(ey, ey)), va);
        ve = _mm_max_pd(_mm_add_pd(_mm_mul_pd(nx, nx), _mm_mul_pd(ny, ny)), ve);
    }
    double lanes[4];
    _mm_storeu_pd(lanes, va);
    _mm_storeu_pd(lanes + 2, ve);
    a2 = lanes[0] > lanes[1] ? lanes[0] : lanes[1];
    e2 = lanes[2] > lanes[3] ? lanes[2] : lanes[3];
#endif
    for (; i < n; i++) {
        double ex = x[i] - x_build[i], ey = y[i] - y_build[i];
        double sy = y_build[i] - y0;
        double nx = ex - (bx + gx * sy), ny = ey - (by + gy * sy);
        double a = ex * ex + ey * ey, e = nx * nx + ny * ny;
        a2 = a > a2 ? a : a2;
        e2 = e > e2 ? e : e2;
    }
    *a2_out = a2;
    *e2_out = e2;
}
