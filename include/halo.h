/* halo.h: strips, migration and ghost discs (the halo exchange).
 *
 * Rank r owns x in [r L/P, (r+1) L/P).  At a rebuild, discs that left the
 * strip migrate to the neighbour with their contact history, then every
 * disc within the halo width of an edge is copied to that neighbour as a
 * ghost, the periodic image shift applied while packing.  Between
 * rebuilds the same ghosts get their positions and velocities refreshed.
 * One code path for 1 rank (self-exchange), 2 ranks and more. */
#ifndef SHEARCELL_HALO_H
#define SHEARCELL_HALO_H

#include "discs.h"
#include "neighbor.h"
#include "parallel.h"

typedef struct {
    double length_x, x_lo, x_hi, halo_width;
    int *send_left, *send_right;
    int n_send_left, n_send_right, cap_send;
    int n_recv_left, n_recv_right;
    par_buffer out_left, out_right, in_left, in_right;
    contact_history scratch; /* history of discs after migration */
    long long n_migrated, n_migrated_springs; /* cumulative, this rank (diagnostics, tests) */
} halo_state;

void halo_init(halo_state *h, double length_x, double halo_width);
void halo_free(halo_state *h);
/* Moves discs that left the strip to their new owner, with their history
 * (hist in and out, aligned with the owned discs).  Returns the number of
 * discs that jumped further than one strip (escaped). */
int halo_migrate(halo_state *h, disc_arrays *d, contact_history *hist);
/* Builds the ghost layer from the owned discs (after any reordering). */
void halo_build_ghosts(halo_state *h, disc_arrays *d);
/* Refreshes ghost positions and velocities from their owners. */
void halo_update(halo_state *h, disc_arrays *d);

#endif
