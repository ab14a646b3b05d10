/* parallel.c: every MPI call of the code lives here (see parallel.h). */
#include "parallel.h"

#include <mpi.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

static int g_rank = 0, g_size = 1;
static MPI_Op g_step_op = MPI_OP_NULL;
static MPI_Datatype g_step_type = MPI_DATATYPE_NULL;

enum { TAG_TO_LEFT = 101, TAG_TO_RIGHT = 102, TAG_SIZE_LEFT = 103, TAG_SIZE_RIGHT = 104 };

/* Step reduction payload: integer sums followed by one double max. */
#define STEP_MAX_SUMS 64
#define STEP_MAX_MAXES 4
typedef struct {
    int64_t sums[STEP_MAX_SUMS];
    double max_values[STEP_MAX_MAXES];
    int n_sum, n_max;
} step_payload;

static void step_reduce_op(void *in, void *inout, int *len, MPI_Datatype *type)
{
    (void)type;
    step_payload *a = in, *b = inout;
    for (int k = 0; k < *len; k++) {
        for (int s = 0; s < a[k].n_sum; s++) b[k].sums[s] += a[k].sums[s];
        for (int m = 0; m < a[k].n_max; m++)
            if (a[k].max_values[m] > b[k].max_values[m]) b[k].max_values[m] = a[k].max_values[m];
    }
}

void par_init(int *argc, char ***argv)
{
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    if (g_step_op == MPI_OP_NULL) {
        MPI_Type_contiguous((int)sizeof(step_payload), MPI_BYTE, &g_step_type);
        MPI_Type_commit(&g_step_type);
        MPI_Op_create(step_reduce_op, 1, &g_step_op);
    }
}

void par_finalize(void)
{
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (finalised) return;
    if (g_step_op != MPI_OP_NULL) {
        MPI_Op_free(&g_step_op);
        MPI_Type_free(&g_step_type);
    }
    MPI_Finalize();
}

int par_rank(void) { return g_rank; }
int par_size(void) { return g_size; }
int par_left(void) { return (g_rank + g_size - 1) % g_size; }
int par_right(void) { return (g_rank + 1) % g_size; }
double par_wtime(void) { return MPI_Wtime(); }
void par_barrier(void) { MPI_Barrier(MPI_COMM_WORLD); }

_Noreturn void par_abort(int code)
{
    MPI_Abort(MPI_COMM_WORLD, code);
    exit(code); /* not reached */
}

void par_sum_i64(int64_t *values, int n)
{
    if (n > 0) MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
}

/* One step reduction in flight at a time: started before the ghost refresh,
 * finished after it, so that its latency hides behind the halo messages. */
static struct {
    step_payload local, global;
    MPI_Request request;
    int in_flight;
} g_step;

void par_step_reduce_start(const int64_t *sums, int n_sum, const double *max_values, int n_max)
{
    SC_CHECK(n_sum <= STEP_MAX_SUMS && n_max <= STEP_MAX_MAXES,
             "step reduction of %d sums and %d maxima exceeds %d and %d", n_sum, n_max,
             STEP_MAX_SUMS, STEP_MAX_MAXES);
    SC_CHECK(!g_step.in_flight, "a step reduction is already in flight");
    memset(&g_step.local, 0, sizeof g_step.local);
    memcpy(g_step.local.sums, sums, (size_t)n_sum * sizeof *sums);
    memcpy(g_step.local.max_values, max_values, (size_t)n_max * sizeof *max_values);
    g_step.local.n_sum = n_sum;
    g_step.local.n_max = n_max;
    MPI_Iallreduce(&g_step.local, &g_step.global, 1, g_step_type, g_step_op, MPI_COMM_WORLD,
                   &g_step.request);
    g_step.in_flight = 1;
}

void par_step_reduce_finish(int64_t *sums, int n_sum, double *max_values, int n_max)
{
    SC_CHECK(g_step.in_flight, "no step reduction in flight");
    MPI_Wait(&g_step.request, MPI_STATUS_IGNORE);
    g_step.in_flight = 0;
    memcpy(sums, g_step.global.sums, (size_t)n_sum * sizeof *sums);
    memcpy(max_values, g_step.global.max_values, (size_t)n_max * sizeof *max_values);
}

double par_max_double(double v)
{
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return v;
}

void par_max_doubles(double *v, int n)
{
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
}

double par_min_double(double v)
{
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
    return v;
}

double par_sum_double(double v)
{
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    return v;
}

int64_t par_max_i64(int64_t v)
{
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_MAX, MPI_COMM_WORLD);
    return v;
}

void par_bcast_string(char **s)
{
    long long n = 0;
    if (g_rank == 0) n = (*s) ? (long long)strlen(*s) + 1 : 0;
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    if (g_rank != 0) {
        free(*s);
        *s = n ? sc_malloc((size_t)n) : NULL;
    }
    if (n) MPI_Bcast(*s, (int)n, MPI_CHAR, 0, MPI_COMM_WORLD);
}

void par_bcast_int(int *v) { MPI_Bcast(v, 1, MPI_INT, 0, MPI_COMM_WORLD); }

int par_agree_status(int local_status)
{
    MPI_Allreduce(MPI_IN_PLACE, &local_status, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return local_status;
}

void par_bcast_bytes(void *buf, size_t bytes)
{
    SC_CHECK(bytes < (size_t)1 << 31, "broadcast of %zu bytes is too large", bytes);
    if (bytes) MPI_Bcast(buf, (int)bytes, MPI_BYTE, 0, MPI_COMM_WORLD);
}

void par_buffer_reserve(par_buffer *b, size_t bytes)
{
    if (bytes <= b->capacity) return;
    size_t cap = b->capacity ? b->capacity : 4096;
    while (cap < bytes) cap *= 2;
    b->data = sc_realloc(b->data, cap);
    b->capacity = cap;
}

void par_buffer_free(par_buffer *b)
{
    free(b->data);
    b->data = NULL;
    b->size = b->capacity = 0;
}

static void exchange_payload(const par_buffer *to_left, const par_buffer *to_right,
                             par_buffer *from_left, par_buffer *from_right)
{
    MPI_Request req[4];
    MPI_Irecv(from_right->data, (int)from_right->size, MPI_BYTE, par_right(), TAG_TO_LEFT,
              MPI_COMM_WORLD, &req[0]);
    MPI_Irecv(from_left->data, (int)from_left->size, MPI_BYTE, par_left(), TAG_TO_RIGHT,
              MPI_COMM_WORLD, &req[1]);
    MPI_Isend(to_left->data, (int)to_left->size, MPI_BYTE, par_left(), TAG_TO_LEFT,
              MPI_COMM_WORLD, &req[2]);
    MPI_Isend(to_right->data, (int)to_right->size, MPI_BYTE, par_right(), TAG_TO_RIGHT,
              MPI_COMM_WORLD, &req[3]);
    MPI_Waitall(4, req, MPI_STATUSES_IGNORE);
}

void par_exchange(const par_buffer *to_left, const par_buffer *to_right,
                  par_buffer *from_left, par_buffer *from_right)
{
    unsigned long long send_sizes[2] = {to_left->size, to_right->size};
    unsigned long long from_right_size = 0, from_left_size = 0;
    MPI_Request req[4];
    MPI_Irecv(&from_right_size, 1, MPI_UNSIGNED_LONG_LONG, par_right(), TAG_SIZE_LEFT,
              MPI_COMM_WORLD, &req[0]);
    MPI_Irecv(&from_left_size, 1, MPI_UNSIGNED_LONG_LONG, par_left(), TAG_SIZE_RIGHT,
              MPI_COMM_WORLD, &req[1]);
    MPI_Isend(&send_sizes[0], 1, MPI_UNSIGNED_LONG_LONG, par_left(), TAG_SIZE_LEFT,
              MPI_COMM_WORLD, &req[2]);
    MPI_Isend(&send_sizes[1], 1, MPI_UNSIGNED_LONG_LONG, par_right(), TAG_SIZE_RIGHT,
              MPI_COMM_WORLD, &req[3]);
    MPI_Waitall(4, req, MPI_STATUSES_IGNORE);
    par_buffer_reserve(from_left, (size_t)from_left_size + 1);
    par_buffer_reserve(from_right, (size_t)from_right_size + 1);
    from_left->size = (size_t)from_left_size;
    from_right->size = (size_t)from_right_size;
    exchange_payload(to_left, to_right, from_left, from_right);
}

void par_exchange_known(const par_buffer *to_left, const par_buffer *to_right,
                        par_buffer *from_left, par_buffer *from_right)
{
    exchange_payload(to_left, to_right, from_left, from_right);
}

void par_gather_bytes(const void *send, size_t bytes, char **recv_all, size_t **sizes_out)
{
    int n = (int)bytes;
    int *counts = NULL, *displs = NULL;
    if (g_rank == 0) {
        counts = sc_malloc((size_t)g_size * sizeof *counts);
        displs = sc_malloc((size_t)g_size * sizeof *displs);
    }
    MPI_Gather(&n, 1, MPI_INT, counts, 1, MPI_INT, 0, MPI_COMM_WORLD);
    char *all = NULL;
    if (g_rank == 0) {
        int total = 0;
        for (int r = 0; r < g_size; r++) {
            displs[r] = total;
            total += counts[r];
        }
        all = sc_malloc((size_t)total + 1);
        *sizes_out = sc_malloc((size_t)g_size * sizeof **sizes_out);
        for (int r = 0; r < g_size; r++) (*sizes_out)[r] = (size_t)counts[r];
    }
    MPI_Gatherv(send, n, MPI_BYTE, all, counts, displs, MPI_BYTE, 0, MPI_COMM_WORLD);
    if (g_rank == 0) *recv_all = all;
    free(counts);
    free(displs);
}

int64_t par_exscan_i64(int64_t v)
{
    int64_t out = 0;
    MPI_Exscan(&v, &out, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
    return g_rank == 0 ? 0 : out; /* MPI leaves rank 0's result undefined */
}

size_t par_alltoallv_bytes(const char *send, const size_t *send_counts, char **recv)
{
    int *sc = sc_malloc(4 * (size_t)g_size * sizeof *sc);
    int *rc = sc + g_size, *sd = sc + 2 * g_size, *rd = sc + 3 * g_size;
    size_t off = 0;
    for (int r = 0; r < g_size; r++) {
        SC_CHECK(send_counts[r] < (size_t)1 << 31, "message of %zu bytes is too large", send_counts[r]);
        sc[r] = (int)send_counts[r];
        sd[r] = (int)off;
        off += send_counts[r];
    }
    MPI_Alltoall(sc, 1, MPI_INT, rc, 1, MPI_INT, MPI_COMM_WORLD);
    size_t total = 0;
    for (int r = 0; r < g_size; r++) {
        rd[r] = (int)total;
        total += (size_t)rc[r];
    }
    SC_CHECK(total < (size_t)1 << 31, "received %zu bytes, too many for one exchange", total);
    *recv = sc_malloc(total + 1);
    MPI_Alltoallv(send, sc, sd, MPI_BYTE, *recv, rc, rd, MPI_BYTE, MPI_COMM_WORLD);
    free(sc);
    return total;
}

static MPI_Comm g_world = MPI_COMM_WORLD;
const void *par_comm_world(void) { return &g_world; }
