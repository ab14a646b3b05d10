/* neighbor.h: cell lists and Verlet neighbour lists with contact history.
 *
 * Full lists: every owned disc lists all partners within a_i + a_j + skin,
 * sorted by partner global id.  Summing a disc's forces in that order makes
 * the sum independent of the rank layout and of the local storage order.
 * The tangential spring xi of each contact lives next to its list entry;
 * across a rebuild (and a migration) it travels as a per-disc history. */
#ifndef SHEARCELL_NEIGHBOR_H
#define SHEARCELL_NEIGHBOR_H

#include <stdint.h>

#include "discs.h"

typedef struct {
    int n_owned;
    int *start;    /* n_owned + 1 offsets */
    int *idx;      /* local index of the partner */
    double *xi;    /* tangential spring per entry (NULL when frictionless) */
    int cap_start, cap_entries;
    int last_entries; /* entries of the last build: the next one is sized from it */
    int with_history;
    /* The half list of the stepping kernel (NULL entry_pair until made from
     * the current lists by neighbor_build_pairs): each pair once (a pair of
     * owned discs from its lower local index, a pair with a ghost from its
     * owned side), wall partners left out.  The owned discs are cut into
     * blocks of block_discs; block b's pairs are [block_pair[b],
     * block_pair[b + 1]), the first block_single[b] - block_pair[b] of them
     * with a mirror entry in the partner's list, the rest (partners that are
     * ghosts) without.  The kernel evaluates a block's pairs, then sums (and
     * moves) the block's discs, so a pair's force is needed only while it
     * is recent: the forces live in a ring of n_slots pairs that stays in
     * the cache, block b's at slots block_slot[b] + (p - block_pair[b])
     * (a block never wraps; the ring is long enough that no slot is reused
     * before the last block that reads it). */
    int n_pairs, cap_pairs, n_blocks, block_discs, n_slots;
    int *block_pair, *block_single, *block_slot; /* n_blocks + 1 each */
    int *pair_i, *pair_j;  /* local indices, i owned */
    int *pair_k, *pair_m;  /* spring slots: i's entry; j's mirror entry (-1 without) */
    double *pair_f;        /* 3 x (n_slots + 1): (fx, fy) on i per pair (0 out of contact), then ft */
    double *pair_delta;    /* n_slots overlaps, made only to name the discs of an overlap fault */
    int *entry_pair;       /* per entry: the pair's ring slot << 1, | 1 on the mirror side */
    /* Pass 2 sums a fixed sum_width entries per disc (sum_slot[i * sum_width
     * + q], as entry_pair), padded with the ring's last slot, n_slots, which
     * holds -0.0 (x + -0.0 == x exactly); entries beyond sum_width (a few
     * discs) follow from entry_pair.  A fixed count: the loop over a disc's
     * entries mispredicted its exit about once per disc. */
    int sum_width;
    int *sum_slot;
    int *wall_start;       /* per owned disc: its first wall entry */
    /* cell grid scratch, reused from build to build */
    int *cell_start, *cell_items;
    int cap_cells, cap_items;
    int *order;      /* sort scratch: new position -> old index */
    double *tmp;     /* sort scratch: one field */
    int cap_order;
} neighbor_list;

/* Per owned disc: the contacts with a non-zero spring, sorted by partner id. */
typedef struct {
    int n_discs;
    int *start;       /* n_discs + 1 offsets */
    int64_t *gid;
    double *xi;
    int cap_start, cap_entries;
} contact_history;

typedef struct {
    double length_x;
    double x_lo, x_hi;   /* binning range in x (strip plus halo) */
    double y_lo, y_hi;   /* binning range in y */
    double cell_size;    /* >= largest cutoff */
    double skin;
} neighbor_grid;

void neighbor_init(neighbor_list *nl, int with_history);
void neighbor_free(neighbor_list *nl);
/* Builds the lists of owned discs from every local entry; takes xi from
 * hist (aligned with owned discs; may be NULL). */
void neighbor_build(neighbor_list *nl, const disc_arrays *d, const neighbor_grid *grid,
                    const contact_history *hist);
/* Discs per block of the half list (see neighbor_list): the pairs of 512
 * dense discs (~1000 at skin 0.05) and their forces, 24 kB, stay in L2 (measured:
 * 128, 256, 512, 1024 and 2048 within 5 %, 512 among the fastest at
 * N = 1024 and 262144; docs/performance.md). */
#define NEIGHBOR_BLOCK_DISCS 512
/* One past the last owned disc of block b of the half list. */
static inline int neighbor_block_end(const neighbor_list *nl, int b)
{
    const int i1 = (b + 1) * nl->block_discs;
    return i1 < nl->n_owned ? i1 : nl->n_owned;
}
/* The half list of the current lists; wall images are the local entries
 * from first_wall on.  Freed by the next build or by neighbor_release_pairs. */
void neighbor_build_pairs(neighbor_list *nl, int first_wall);
void neighbor_release_pairs(neighbor_list *nl);
/* Reorders the owned discs (and their history) by cell, for locality of the
 * force loop; results do not depend on the local order. */
void neighbor_sort_owned(neighbor_list *nl, disc_arrays *d, const neighbor_grid *grid,
                         contact_history *hist, contact_history *scratch);
/* Frees the cell grid and sort scratch (needed only while rebuilding). */
void neighbor_release_scratch(neighbor_list *nl);
/* Frees the entries and springs (after neighbor_extract_history). */
void neighbor_release_entries(neighbor_list *nl);
/* Stores the live springs of the current lists as a per-disc history. */
void neighbor_extract_history(const neighbor_list *nl, const disc_arrays *d,
                              contact_history *hist);
/* The live springs of owned disc i (partner gid and xi, by partner id) into
 * gid and xi, which hold nl->start[i + 1] - nl->start[i] entries; returns
 * their count.  Lets a writer visit the springs without a copy of them all. */
int neighbor_live_springs(const neighbor_list *nl, const disc_arrays *d, int i, int64_t *gid, double *xi);

/* The rebuild trigger's measures of discs 0..n-1 (see sim.c): the largest
 * squared displacement since the build (*a2) and the largest squared
 * departure from the affine map y0, bx, by, gx, gy of the walls'
 * displacement (*e2).  A max: the same for any split of the range. */
void neighbor_largest_departure(int n, const double affine[5], const double *restrict x,
                                const double *restrict y, const double *restrict x_build,
                                const double *restrict y_build, double *a2_out, double *e2_out);

/* Whether the lists must be rebuilt before the next step: when a pair from outside
 * them could have come into range, i.e. two departures from the walls' affine map
 * (measured against walls moved at their previous velocity: the 3 step_w margin
 * covers the change of wall velocity in this step) plus the affine strain across
 * the widest listed separation (strain x range) reach the skin; or, on more than
 * one rank, before a disc can leave its strip by more than half a strip (it must
 * migrate to a neighbour).  departure, displacement: the largest over all ranks. */
static inline int neighbor_rebuild_due(double departure, double step_w, double strain, double range,
                                       double skin, double displacement, double strip, int n_ranks)
{
    return 2.0 * (departure + 3.0 * step_w) + strain * range >= skin ||
           (n_ranks > 1 && displacement >= 0.5 * strip);
}

void history_init(contact_history *h);
void history_free(contact_history *h);
void history_reserve(contact_history *h, int n_discs, int n_entries);
/* Brute-force reference (tests): partners of owned disc i within cutoff, by
 * scanning every local entry; returns the count written to out_gid. */
int neighbor_brute_force(const disc_arrays *d, int i, double length_x, double skin,
                         int64_t *out_gid, int max_out);

#endif
