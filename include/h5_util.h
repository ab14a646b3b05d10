/* h5_util.h: HDF5 helpers for files one rank writes (the time series,
 * diagnostics.h5) and attributes of any file: the growing-table appender,
 * fixed datasets, attributes.  Names, units and descriptions come from the
 * schema (h5_schema.h); parallel writes are h5_par.h's. */
#ifndef SHEARCELL_H5_UTIL_H
#define SHEARCELL_H5_UTIL_H

#include <hdf5.h>

#include "h5_schema.h"

/* Attributes, replaced if they exist.  In a parallel file every rank calls
 * them with the same values (collective metadata). */
void h5_attr_string(hid_t obj, const char *name, const char *value);
void h5_attr_double(hid_t obj, const char *name, double v);
void h5_attr_int(hid_t obj, const char *name, long long v);

/* A growing dataset (0 rows, chunks of chunk_rows) for column c (its leaf
 * name under loc; n_cols overrides c->cols when c->cols is not a number),
 * with units and description.  < 0 on error. */
hid_t h5_growing_create(hid_t loc, const h5_column *c, int n_cols, hsize_t chunk_rows);
/* Extends ds to row0 + n_rows rows and writes them.  data holds n_rows rows
 * of `stride` values in memory: a 2-D dataset (n_cols > 0) takes whole rows
 * (stride = n_cols), a 1-D one the values in column `col`.  0 or -1. */
int h5_growing_write(hid_t ds, int n_cols, hsize_t row0, int n_rows, hid_t mem_type, const void *data,
                     hsize_t stride, hsize_t col);

/* A fixed dataset of column c (leaf name under loc, replaced if it exists)
 * with the given shape, from doubles.  0 or -1. */
int h5_write_fixed(hid_t loc, const h5_column *c, int rank, const hsize_t *dims, const double *data);

/* Opens group `name` of loc, creating it if missing. */
hid_t h5_group_open_or_create(hid_t loc, const char *name);

#endif
