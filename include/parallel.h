/* parallel.h: the only layer that talks to MPI.
 *
 * Physics code sees ranks as strips along x and calls these small wrappers:
 * reductions that are exact (integer) or order-free (max), a neighbour
 * exchange for the halo, and broadcasts.  Everything else is MPI-free. */
#ifndef SHEARCELL_PARALLEL_H
#define SHEARCELL_PARALLEL_H

#include <stddef.h>
#include <stdint.h>

void par_init(int *argc, char ***argv);
void par_finalize(void);
int par_rank(void);
int par_size(void);
int par_left(void);  /* rank owning the strip to the left (periodic)  */
int par_right(void); /* rank owning the strip to the right (periodic) */
double par_wtime(void);
void par_barrier(void);
/* Ends every rank at once after a fatal error that only some ranks saw. */
_Noreturn void par_abort(int code);

/* Exact, order-independent sums: integer addition is associative. */
void par_sum_i64(int64_t *values, int n);
/* One reduction per time step: n_sum integers summed, n_max doubles maxed.
 * Non-blocking: start it, do independent work (the ghost refresh), finish. */
void par_step_reduce_start(const int64_t *sums, int n_sum, const double *max_values, int n_max);
void par_step_reduce_finish(int64_t *sums, int n_sum, double *max_values, int n_max);
double par_max_double(double v);
void par_max_doubles(double *v, int n); /* in place, element by element */
double par_min_double(double v);
double par_sum_double(double v); /* diagnostics only (timers): order-dependent */
int64_t par_max_i64(int64_t v);

/* Broadcast a heap string from rank 0 (allocated on the others). */
void par_bcast_string(char **s);
void par_bcast_int(int *v);
/* The exit status every rank agrees on: the largest over ranks, so that a
 * refusal or error seen by rank 0 alone (or by any rank) stops them all. */
int par_agree_status(int local_status);
/* Broadcast `bytes` bytes of buf from rank 0 (< 2 GiB). */
void par_bcast_bytes(void *buf, size_t bytes);

/* Halo primitive: send one buffer to the left and one to the right
 * neighbour, receive theirs.  Buffers are resized (realloc) as needed; the
 * sizes travel first.  Works for 1 rank (self-exchange) and 2 ranks (both
 * neighbours are the same rank; tags keep the directions apart). */
typedef struct {
    char *data;
    size_t size;     /* bytes used */
    size_t capacity; /* bytes allocated */
} par_buffer;

void par_buffer_reserve(par_buffer *b, size_t bytes);
void par_buffer_free(par_buffer *b);
void par_exchange(const par_buffer *to_left, const par_buffer *to_right,
                  par_buffer *from_left, par_buffer *from_right);
/* Same, when both sides already know the sizes (forward ghost updates). */
void par_exchange_known(const par_buffer *to_left, const par_buffer *to_right,
                        par_buffer *from_left, par_buffer *from_right);

/* Exclusive prefix sum over ranks (rank 0 gets 0): file offsets of each
 * rank's block in a collective write. */
int64_t par_exscan_i64(int64_t v);
/* Sends send_counts[r] bytes (blocks of send, in rank order) to every rank r
 * and receives theirs, concatenated in rank order, into *recv (malloc'd);
 * returns the received byte count.  Used to sort output by global id. */
size_t par_alltoallv_bytes(const char *send, const size_t *send_counts, char **recv);
/* MPI_COMM_WORLD as an opaque pointer (a const MPI_Comm *) for the parallel
 * HDF5 layer (H5Pset_fapl_mpio), which is the only other user of MPI types. */
const void *par_comm_world(void);

/* Gather per-rank byte blocks on rank 0 (used for output and diagnostics). */
void par_gather_bytes(const void *send, size_t bytes, char **recv_all,
                      size_t **sizes_out);

#endif
