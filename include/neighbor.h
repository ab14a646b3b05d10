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
     * the current lists by neighbor_build_pairs): each pair
     * once (a pair of owned discs from its lower local index, a pair with a
     * ghost from its owned side), wall partners left out.  Pairs
     * [0, n_mirrored) have a mirror entry in the partner's list; the rest
     * (partners that are ghosts) do not. */
    int n_pairs, n_mirrored, cap_pairs;
    int *pair_i, *pair_j;  /* local indices, i owned */
    int *pair_k, *pair_m;  /* spring slots: i's entry; j's mirror entry (-1 past n_mirrored) */
    double *pair_f;        /* 3 x cap_pairs: (fx, fy) on i per pair (0 out of contact), then ft */
    int *entry_pair;       /* per entry: pair << 1, | 1 on the mirror side */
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

void history_init(contact_history *h);
void history_free(contact_history *h);
void history_reserve(contact_history *h, int n_discs, int n_entries);
/* Brute-force reference (tests): partners of owned disc i within cutoff, by
 * scanning every local entry; returns the count written to out_gid. */
int neighbor_brute_force(const disc_arrays *d, int i, double length_x, double skin,
                         int64_t *out_gid, int max_out);

#endif
