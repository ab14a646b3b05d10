/* h5_par.h: parallel HDF5 helpers shared by the snapshot and checkpoint
 * writers (and their readers).
 *
 * Writers: every rank holds some records keyed by global id; they go in
 * rounds of H5PAR_ROUND_ROWS ids: each round's records are redistributed so
 * that rank r holds one contiguous, sorted part of the round's range, then
 * each rank writes its rows of every dataset at the offset given by an
 * exclusive scan of the row counts, one collective hyperslab write per
 * dataset and round (MPI-IO driver).  The file therefore does not depend
 * on the number of ranks, and no rank holds more than a round of records.
 * Every dataset carries `units` and `description`, and a
 * `checksum` attribute (order-free, see h5_checksum) that readers verify.
 * Files are written under a temporary name and renamed when complete. */
#ifndef SHEARCELL_H5_PAR_H
#define SHEARCELL_H5_PAR_H

#include <hdf5.h>
#include <stddef.h>
#include <stdint.h>

#include "h5_schema.h"
#include "h5_util.h"

/* Sends every fixed-size record (its first int64 is the key, a global id in
 * [key_lo, key_hi)) to the rank writing that key's block of the range, sorts
 * what arrives by the first n_sort int64 fields (1 or 2) and returns the
 * count; *out is malloc'd.  Collective.  A writer that goes through the ids
 * in rounds (one range at a time) holds only one round's records. */
int64_t h5par_redistribute(const void *records, int64_t n, size_t rec_size, int64_t key_lo,
                           int64_t key_hi, int n_sort, char **out);

/* Writers and readers that go through the global ids in ranges of
 * H5PAR_ROUND_ROWS ("rounds") hold one round's rows at a time, whatever N. */
#ifndef H5PAR_ROUND_ROWS /* a test build may make the rounds tiny */
#define H5PAR_ROUND_ROWS 16384
#endif
/* The number of rounds of n_keys ids, and round r's range [*lo, *hi). */
int h5par_n_rounds(int64_t n_keys);
void h5par_round_range(int r, int64_t n_keys, int64_t *lo, int64_t *hi);
/* Indices 0..n-1 bucketed by the round of keys[i] (a counting sort):
 * round r's are order[first[r] .. first[r + 1]), in index order.  Both
 * malloc'd.  Aborts on a key outside [0, n_keys). */
void h5par_bucket_by_round(const int64_t *keys, int n, int64_t n_keys, int **first, int **order);

/* One round of rows that are not ids (springs, contacts: any number per
 * id): redistributes as h5par_redistribute and returns the count; *offset
 * gets the file row of this rank's first record, and *rows_before (the rows
 * of all earlier rounds) grows by this round's total.  Collective. */
int64_t h5par_redistribute_rows(const void *records, int64_t n, size_t rec_size, int64_t key_lo, int64_t key_hi,
                                int n_sort, char **out, int64_t *rows_before, int64_t *offset);

/* Collective create (truncate) of path with the MPI-IO driver; < 0 on error
 * (on every rank). */
hid_t h5par_create(const char *path);
hid_t h5par_group(hid_t file, const char *name);

/* A dataset of column c (h5_schema.h: leaf name, type, columns, units,
 * description) with n_global rows, written in one or more collective calls
 * (rounds), each rank writing n_local rows at `offset` in each (n_local may
 * be 0); the checksum is summed over the calls and stored, with units and
 * description, by h5par_dataset_close (0 or -1 on every rank). */
typedef struct {
    const h5_column *c;
    hid_t ds, fspace;
    int rank, cols;
    int64_t n_global, checksum;
    int bad;
} h5par_dataset;
int h5par_dataset_create(h5par_dataset *w, hid_t loc, const h5_column *c, int64_t n_global);
void h5par_dataset_write(h5par_dataset *w, int64_t offset, int64_t n_local, const void *data);
int h5par_dataset_close(h5par_dataset *w);
/* The three in one call: a dataset written at once. */
int h5par_write(hid_t loc, const h5_column *c, int64_t n_global, int64_t offset, int64_t n_local, const void *data);

/* THE BOUNDED-ROUNDS WRITER.  A table of records (row records of
 * h5_schema.h: each column's values at its offset, H5_I8 values as int64)
 * written under loc, one dataset per column of `columns` held by file kind
 * `kind`.  Round r covers keys [lo, hi) of n_keys: fill() puts this rank's
 * records of the round into *records (grown with h5par_reserve) and returns
 * their count; they are redistributed and sorted by their first n_sort
 * int64 fields, and each dataset gets one collective hyperslab write.
 * n_rows < 0: the rows are the keys (one record per key, row = key), else
 * the table has n_rows rows in key order.  0 or -1 on every rank. */
typedef int64_t (*h5par_fill_fn)(void *ctx, int r, int64_t lo, int64_t hi, void **records, int64_t *cap);
int h5par_write_rounds(hid_t loc, const h5_column *columns, int n_columns, h5_file_kind kind, size_t rec_size,
                       int64_t n_keys, int64_t n_rows, int n_sort, h5par_fill_fn fill, void *ctx);
/* Room for n records of rec_size in *buf (capacity *cap records). */
void *h5par_reserve(void **buf, int64_t *cap, int64_t n, size_t rec_size);

/* Order-free checksum of n elements of elem_size (<= 8) bytes whose first
 * has global index first_index: the sum of the high 32 bits of a 64-bit mix
 * of (index, bits).  Sums of partial checksums over ranks are exact. */
int64_t h5_checksum(const void *data, size_t elem_size, int64_t first_index, int64_t n);

/* Closes the file, fsyncs it, renames tmp_path to path and fsyncs the
 * directory (rank 0 does the file system part).  SHEARCELL_TEST_CHECKPOINT_DELAY
 * (seconds, test hook) sleeps between the fsync and the rename when
 * test_delay is set.  Returns 0 or -1 on every rank. */
int h5par_close_commit(hid_t file, const char *tmp_path, const char *path, int test_delay);

/* 1 after an H5Fclose failed on this rank (e.g. disk full): HDF5 then
 * crashes in its own clean-up at MPI_Finalize, so the process must end
 * without finalizing (main.c's finish). */
int h5par_unrecoverable(void);
/* H5Fclose of a file this rank writes alone (the time series).  A failed
 * close, or a close after a failed write (write_failed: HDF5 still holds
 * the dirty metadata and retries it in its clean-up), marks the process
 * unrecoverable like h5par_close_commit.  Returns 0 or -1. */
int h5par_close_file(hid_t file, int write_failed);

/* Rank 0 only (no MPI): the same atomic commit for a file written with stdio. */
int file_commit_atomic(const char *tmp_path, const char *path);

#endif
