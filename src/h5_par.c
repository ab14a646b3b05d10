/* h5_par.c: parallel HDF5 helpers (see h5_par.h).  MPI itself is reached
 * only through parallel.h; the communicator for the MPI-IO driver comes
 * from par_comm_world(). */
#include "h5_par.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "error.h"
#include "parallel.h"

static size_t g_rec_size; /* qsort has no context argument */
static int g_unrecoverable; /* an H5Fclose failed: HDF5 cannot be shut down cleanly */

int h5par_unrecoverable(void) { return g_unrecoverable; }

int h5par_close_file(hid_t file, int write_failed)
{
    int bad = H5Fclose(file) < 0;
    if (bad || write_failed) g_unrecoverable = 1;
    return bad ? -1 : 0;
}

static int g_n_sort;

static int compare_records(const void *a, const void *b)
{
    for (int k = 0; k < g_n_sort; k++) {
        int64_t x, y;
        memcpy(&x, (const char *)a + 8 * k, 8);
        memcpy(&y, (const char *)b + 8 * k, 8);
        if (x != y) return x < y ? -1 : 1;
    }
    return 0;
}

int64_t h5par_redistribute(const void *records, int64_t n, size_t rec_size, int64_t key_lo,
                           int64_t key_hi, int n_sort, char **out)
{
    const int64_t n_keys = key_hi - key_lo;
    const int P = par_size();
    size_t *counts = sc_calloc((size_t)P, sizeof *counts);
    int *dest = sc_malloc((size_t)(n > 0 ? n : 1) * sizeof *dest);
    const char *r = records;
    for (int64_t i = 0; i < n; i++) {
        int64_t key;
        memcpy(&key, r + (size_t)i * rec_size, 8);
        SC_CHECK(key >= key_lo && key < key_hi, "record key %lld outside [%lld, %lld)", (long long)key,
                 (long long)key_lo, (long long)key_hi);
        dest[i] = (int)((key - key_lo) * P / n_keys);
        counts[dest[i]] += rec_size;
    }
    size_t *pos = sc_calloc((size_t)P, sizeof *pos);
    for (int q = 1; q < P; q++) pos[q] = pos[q - 1] + counts[q - 1];
    char *send = sc_malloc((size_t)n * rec_size + 1);
    for (int64_t i = 0; i < n; i++) {
        memcpy(send + pos[dest[i]], r + (size_t)i * rec_size, rec_size);
        pos[dest[i]] += rec_size;
    }
    size_t got = par_alltoallv_bytes(send, counts, out);
    free(send);
    free(pos);
    free(dest);
    free(counts);
    int64_t m = (int64_t)(got / rec_size);
    g_rec_size = rec_size;
    g_n_sort = n_sort;
    qsort(*out, (size_t)m, rec_size, compare_records);
    return m;
}

int64_t h5par_redistribute_rows(const void *records, int64_t n, size_t rec_size, int64_t key_lo, int64_t key_hi,
                                int n_sort, char **out, int64_t *rows_before, int64_t *offset)
{
    const int64_t m = h5par_redistribute(records, n, rec_size, key_lo, key_hi, n_sort, out);
    int64_t round_total = m;
    par_sum_i64(&round_total, 1);
    *offset = *rows_before + par_exscan_i64(m);
    *rows_before += round_total;
    return m;
}

int h5par_n_rounds(int64_t n_keys)
{
    return (int)((n_keys + H5PAR_ROUND_ROWS - 1) / H5PAR_ROUND_ROWS);
}

void h5par_round_range(int r, int64_t n_keys, int64_t *lo, int64_t *hi)
{
    *lo = (int64_t)r * H5PAR_ROUND_ROWS;
    *hi = *lo + H5PAR_ROUND_ROWS < n_keys ? *lo + H5PAR_ROUND_ROWS : n_keys;
}

void h5par_bucket_by_round(const int64_t *keys, int n, int64_t n_keys, int **first, int **order)
{
    const int n_rounds = h5par_n_rounds(n_keys);
    int *f = sc_calloc((size_t)n_rounds + 1, sizeof *f), *o = sc_malloc((size_t)(n + 1) * sizeof *o);
    for (int i = 0; i < n; i++) {
        SC_CHECK(keys[i] >= 0 && keys[i] < n_keys, "record key %lld outside [0, %lld)", (long long)keys[i],
                 (long long)n_keys);
        f[keys[i] / H5PAR_ROUND_ROWS + 1]++;
    }
    for (int r = 0; r < n_rounds; r++) f[r + 1] += f[r];
    int *pos = sc_malloc((size_t)(n_rounds + 1) * sizeof *pos);
    memcpy(pos, f, (size_t)n_rounds * sizeof *pos);
    for (int i = 0; i < n; i++) o[pos[keys[i] / H5PAR_ROUND_ROWS]++] = i;
    free(pos);
    *first = f;
    *order = o;
}

hid_t h5par_create(const char *path)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fapl_mpio(fapl, *(const MPI_Comm *)par_comm_world(), MPI_INFO_NULL);
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    int bad = f < 0;
    int64_t any = bad;
    par_sum_i64(&any, 1);
    if (any && !bad) {
        H5Fclose(f);
        f = -1;
    }
    return f;
}

hid_t h5par_group(hid_t file, const char *name)
{
    return H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
}

static uint64_t mix64(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

int64_t h5_checksum(const void *data, size_t elem_size, int64_t first_index, int64_t n)
{
    const char *p = data;
    int64_t sum = 0;
    for (int64_t i = 0; i < n; i++) {
        uint64_t bits = 0;
        memcpy(&bits, p + (size_t)i * elem_size, elem_size);
        sum += (int64_t)(mix64(bits ^ mix64((uint64_t)(first_index + i))) >> 32);
    }
    return sum;
}

int h5par_dataset_create(h5par_dataset *w, hid_t loc, const h5_column *c, int64_t n_global)
{
    memset(w, 0, sizeof *w);
    w->c = c;
    w->rank = c->cols > 0 ? 2 : 1;
    w->cols = c->cols > 0 ? c->cols : 1;
    w->n_global = n_global;
    hsize_t dims[2] = {(hsize_t)n_global, (hsize_t)w->cols};
    w->fspace = H5Screate_simple(w->rank, dims, NULL);
    w->ds = H5Dcreate2(loc, h5_column_leaf(c), h5_file_type(c->type), w->fspace, H5P_DEFAULT, H5P_DEFAULT,
                       H5P_DEFAULT);
    w->bad = w->ds < 0;
    return w->bad ? -1 : 0;
}

void h5par_dataset_write(h5par_dataset *w, int64_t offset, int64_t n_local, const void *data)
{
    const hid_t mem_type = h5_mem_type(w->c->type);
    const hsize_t cols = (hsize_t)w->cols;
    if (w->ds >= 0) {
        hsize_t start[2] = {(hsize_t)offset, 0}, count[2] = {(hsize_t)n_local, cols};
        if (n_local > 0) H5Sselect_hyperslab(w->fspace, H5S_SELECT_SET, start, NULL, count, NULL);
        else H5Sselect_none(w->fspace);
        hsize_t mcount[2] = {(hsize_t)(n_local > 0 ? n_local : 1), cols};
        hid_t mspace = H5Screate_simple(w->rank, mcount, NULL);
        if (n_local == 0) H5Sselect_none(mspace);
        hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
        H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE);
        if (w->n_global > 0 && H5Dwrite(w->ds, mem_type, mspace, w->fspace, dxpl, data) < 0) w->bad = 1;
        H5Pclose(dxpl);
        H5Sclose(mspace);
    }
    w->checksum += h5_checksum(data, H5Tget_size(mem_type), offset * w->cols, n_local * w->cols);
}

int h5par_dataset_close(h5par_dataset *w)
{
    H5Sclose(w->fspace);
    int64_t v[2] = {w->bad, w->checksum};
    par_sum_i64(v, 2);
    if (w->ds >= 0) {
        h5_attr_string(w->ds, "units", w->c->units);
        h5_attr_string(w->ds, "description", w->c->description);
        h5_attr_int(w->ds, "checksum", (long long)v[1]);
        H5Dclose(w->ds);
    }
    return v[0] ? -1 : 0;
}

int h5par_write(hid_t loc, const h5_column *c, int64_t n_global, int64_t offset, int64_t n_local, const void *data)
{
    h5par_dataset w;
    h5par_dataset_create(&w, loc, c, n_global);
    h5par_dataset_write(&w, offset, n_local, data);
    return h5par_dataset_close(&w);
}

void *h5par_reserve(void **buf, int64_t *cap, int64_t n, size_t rec_size)
{
    if (n + 1 > *cap) {
        *cap = 2 * n + 1;
        *buf = sc_realloc(*buf, (size_t)*cap * rec_size);
    }
    return *buf;
}

/* Column c of n records into out, as the memory type of its values. */
static void column_of(const h5_column *c, const char *rec, int64_t n, size_t rec_size, void *out)
{
    const int cols = c->cols > 0 ? c->cols : 1;
    for (int64_t i = 0; i < n; i++)
        for (int j = 0; j < cols; j++) {
            const char *v = rec + (size_t)i * rec_size + c->offset + 8 * (size_t)j;
            if (c->type == H5_I8) {
                int64_t x;
                memcpy(&x, v, 8);
                ((signed char *)out)[i * cols + j] = (signed char)x;
            } else {
                memcpy((char *)out + 8 * (size_t)(i * cols + j), v, 8);
            }
        }
}

int h5par_write_rounds(hid_t loc, const h5_column *columns, int n_columns, h5_file_kind kind, size_t rec_size,
                       int64_t n_keys, int64_t n_rows, int n_sort, h5par_fill_fn fill, void *ctx)
{
    const int rows_are_keys = n_rows < 0;
    h5par_dataset *ds = sc_malloc((size_t)n_columns * sizeof *ds);
    int n_ds = 0, rc = 0, max_cols = 1;
    const h5_column **col = sc_malloc((size_t)n_columns * sizeof *col);
    for (int k = 0; k < n_columns; k++) {
        if (!(columns[k].files >> kind & 1u)) continue;
        col[n_ds] = &columns[k];
        if (columns[k].cols > max_cols) max_cols = columns[k].cols;
        rc |= h5par_dataset_create(&ds[n_ds++], loc, &columns[k], rows_are_keys ? n_keys : n_rows);
    }
    void *mine = NULL, *values = NULL;
    int64_t cap = 0, values_cap = 0, rows_before = 0;
    for (int r = 0; r < h5par_n_rounds(n_keys); r++) {
        int64_t lo, hi, off;
        h5par_round_range(r, n_keys, &lo, &hi);
        const int64_t m = fill(ctx, r, lo, hi, &mine, &cap);
        char *rec;
        int64_t n;
        if (rows_are_keys) {
            n = h5par_redistribute(mine, m, rec_size, lo, hi, n_sort, &rec);
            off = lo + par_exscan_i64(n); /* this rank's block of the range */
        } else {
            n = h5par_redistribute_rows(mine, m, rec_size, lo, hi, n_sort, &rec, &rows_before, &off);
        }
        h5par_reserve(&values, &values_cap, n * max_cols, 8);
        for (int k = 0; k < n_ds; k++) {
            column_of(col[k], rec, n, rec_size, values);
            h5par_dataset_write(&ds[k], off, n, values);
        }
        free(rec);
    }
    for (int k = 0; k < n_ds; k++) rc |= h5par_dataset_close(&ds[k]);
    free(mine);
    free(values);
    free(ds);
    free(col);
    return rc;
}

static int fsync_path(const char *path, int directory)
{
    int fd = open(path, directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
    if (fd < 0) return -1;
    int rc = fsync(fd);
    close(fd);
    return rc;
}

int file_commit_atomic(const char *tmp_path, const char *path)
{
    if (fsync_path(tmp_path, 0)) return -1;
    if (rename(tmp_path, path)) return -1;
    char dir[1200];
    snprintf(dir, sizeof dir, "%s", path);
    fsync_path(dirname(dir), 1); /* best effort: some file systems refuse */
    return 0;
}

int h5par_close_commit(hid_t file, const char *tmp_path, const char *path, int test_delay)
{
    int bad = H5Fclose(file) < 0;
    /* A close that fails (disk full while flushing the metadata) leaves the
     * file half-open inside HDF5 1.10, whose own clean-up (at MPI_Finalize)
     * then crashes on it: remember, so the process ends without it. */
    if (bad) g_unrecoverable = 1;
    int64_t any = bad;
    par_sum_i64(&any, 1);
    int rc = any ? -1 : 0;
    if (par_rank() == 0 && !rc) {
        if (fsync_path(tmp_path, 0)) rc = -1;
        const char *delay = test_delay ? getenv("SHEARCELL_TEST_CHECKPOINT_DELAY") : NULL;
        if (!rc && delay && atof(delay) > 0) {
            fprintf(stderr, "shearcell: test hook: %s complete, sleeping %s s before the rename\n",
                    tmp_path, delay);
            double sec = atof(delay);
            struct timespec ts = {.tv_sec = (time_t)sec, .tv_nsec = (long)((sec - (double)(time_t)sec) * 1e9)};
            nanosleep(&ts, NULL);
        }
        if (!rc && rename(tmp_path, path)) rc = -1;
        if (!rc) {
            char dir[1200];
            snprintf(dir, sizeof dir, "%s", path);
            fsync_path(dirname(dir), 1);
        }
        if (rc) fprintf(stderr, "shearcell: cannot complete %s: %s\n", path, strerror(errno));
    }
    return par_agree_status(rc ? 1 : 0) ? -1 : 0;
}
