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
