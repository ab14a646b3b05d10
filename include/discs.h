/* discs.h: local disc storage, structure of arrays.
 *
 * Local index ranges: [0, n_owned) discs this rank integrates,
 * [n_owned, n_owned + n_ghost) copies of neighbour strips' discs,
 * then n_wall images of wall discs.  x is never wrapped into [0, L_x)
 * (its bits then do not depend on the rebuild schedule); cells and strips
 * use periodic_wrap(x) + shift * L_x, where `shift` (-1, 0, +1) is the
 * periodic image of a ghost or wall image.
 * Pair geometry always uses the minimum image, so a pair is computed with
 * the same bits whichever rank holds it. */
#ifndef SHEARCELL_DISCS_H
#define SHEARCELL_DISCS_H

#include <stddef.h>
#include <stdint.h>

#include "parallel.h"

/* The per-disc state, one line a field: X(name, type, what, flags).  Flags
 * say where a field travels: DISC_MIGRATES (sent with a disc that changes
 * strip), DISC_GHOSTED (copied into the ghost copies when the lists are
 * built), DISC_REFRESHED (sent to the ghosts after every step; doubles only).
 * The struct, growth, copy, free, the memory count and the halo's packing
 * are generated from this list, so a new per-disc quantity is one line here
 * plus its physics (docs/architecture.md, "Adding a per-disc field").
 * The files store the state in their own layout, DISC_DATASETS of h5_schema.h
 * (position = (x, y), diameter = 2 rad, ...), filled in snapshot_io.c and
 * checkpoint_io.c. */
#define DISC_MIGRATES 1
#define DISC_GHOSTED 2
#define DISC_REFRESHED 4
#define DISC_FIELDS(X)                                                                          \
    X(x, double, "centre x (never wrapped)", DISC_MIGRATES | DISC_GHOSTED | DISC_REFRESHED)     \
    X(y, double, "centre y", DISC_MIGRATES | DISC_GHOSTED | DISC_REFRESHED)                     \
    X(vx, double, "velocity x of the last step", DISC_MIGRATES | DISC_GHOSTED | DISC_REFRESHED) \
    X(vy, double, "velocity y of the last step", DISC_MIGRATES | DISC_GHOSTED | DISC_REFRESHED) \
    X(w, double, "angular velocity of the last step (counter-clockwise)",                      \
      DISC_MIGRATES | DISC_GHOSTED | DISC_REFRESHED)                                            \
    X(rad, double, "radius a_i", DISC_MIGRATES | DISC_GHOSTED)                                  \
    X(gid, int64_t, "global id: flowing 0..N-1, bottom wall, then top wall",                   \
      DISC_MIGRATES | DISC_GHOSTED)                                                             \
    X(shift, int8_t, "periodic image used for binning (set by the receiver)", 0)                \
    X(wall_index, int, "wall images: disc index within its wall, else -1", 0)                   \
    X(fx, double, "contact force x (owned)", 0)                                                 \
    X(fy, double, "contact force y (owned)", 0)                                                 \
    X(tq, double, "contact torque (owned)", 0)                                                  \
    X(x_build, double, "x at the last neighbour-list build (owned)", 0)                         \
    X(y_build, double, "y at the last neighbour-list build (owned)", 0)

typedef struct {
    int n_owned, n_ghost, n_wall;
    int capacity;
#define DISC_MEMBER(name, type, what, flags) type *name;
    DISC_FIELDS(DISC_MEMBER)
#undef DISC_MEMBER
} disc_arrays;

/* Bytes of one disc's entry over every field. */
#define DISC_SIZE_OF(name, type, what, flags) +sizeof(type)
enum { DISC_ENTRY_BYTES = 0 DISC_FIELDS(DISC_SIZE_OF) };
/* Doubles sent to a ghost every step (halo_update). */
#define DISC_COUNT_REFRESHED(name, type, what, flags) +(((flags) & DISC_REFRESHED) ? 1 : 0)
enum { DISC_N_REFRESHED = 0 DISC_FIELDS(DISC_COUNT_REFRESHED) };
#undef DISC_COUNT_REFRESHED

void discs_init(disc_arrays *d);
void discs_free(disc_arrays *d);
/* Grows every array to hold at least n local entries (keeps contents). */
void discs_reserve(disc_arrays *d, int n);
static inline int discs_n_local(const disc_arrays *d) { return d->n_owned + d->n_ghost + d->n_wall; }
/* Copies local entry src to dst (all per-disc fields). */
void discs_copy(disc_arrays *d, int dst, int src);
/* Copies the fields that carry `flag` (e.g. DISC_GHOSTED: a ghost of src). */
void discs_copy_fields(disc_arrays *d, int dst, int src, int flag);
/* Entry k set to zero in every field (wall_index -1: not a wall image). */
void discs_clear_entry(disc_arrays *d, int k);
/* Appends the fields of entry i that carry `flag` to buffer b (packed bytes). */
void discs_pack(par_buffer *b, const disc_arrays *d, int i, int flag);
/* Reads the fields that carry `flag` from *p into entry i; advances *p. */
void discs_unpack(const char **p, disc_arrays *d, int i, int flag);
/* Bytes discs_pack writes for `flag`. */
size_t discs_packed_bytes(int flag);

#endif
