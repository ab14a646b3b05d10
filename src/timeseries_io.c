/* timeseries_io.c: HDF5 writer of the time series (docs/hdf5-schema.md). */
#include "timeseries_io.h"

#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <libgen.h>
#include <sys/statvfs.h>

#include "error.h"
#include "h5_par.h"
#include "h5_util.h"

/* free bytes a restart needs before it rewrites the time series' metadata */
#define TIMESERIES_REOPEN_MIN_FREE (1 << 20)

#define N_COLUMNS N_TIMESERIES_SCALARS
#define CHUNK_ROWS 256
static const char *const FABRIC_NAMES[3] = {"fabric_count", "fabric_fn", "fabric_ft"};
#define TS_NAME(name, units, what) #name,
static const char *const SCALAR_NAMES[N_COLUMNS] = {TIMESERIES_SCALARS(TS_NAME)};
#undef TS_NAME

static const h5_column *ts_column(const char *name) { return h5_schema_column(H5_TIMESERIES, name); }

struct timeseries_writer {
    hid_t file;
    hid_t columns[N_COLUMNS], measuring, fabric[3];
    int n_bins;
    hsize_t n_rows;  /* written to the file */
    int n_buffered;
    double *buf;     /* TIMESERIES_BLOCK x N_COLUMNS */
    signed char *buf_measuring;
    double *buf_fabric[3]; /* TIMESERIES_BLOCK x n_bins */
    /* optional diagnostic columns (timeseries_add_column) */
    int n_extra;
    hid_t *extra;
    double *buf_extra;     /* TIMESERIES_BLOCK x n_extra */
    double *next_extra;    /* values of the next row */
    int write_failed;      /* a flush failed (disk full): see h5par_close_file */
};

timeseries_writer *timeseries_create(const char *path, const sc_config *c, const shear_schedule *s,
                                     const char *config_ini)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fcreate(path, H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) {
        fprintf(stderr, "shearcell: cannot create %s (it exists, or the directory is not writable)\n", path);
        return NULL;
    }
    timeseries_writer *w = sc_calloc(1, sizeof *w);
    w->file = file;
    w->n_bins = (int)c->fabric_bins;
    h5_write_provenance(file, H5_TIMESERIES, config_ini);
    h5_attr_string(file, "mode", c->mode == SHEAR_STEADY ? "steady" : "oscillatory");
    h5_attr_double(file, "J", c->J);
    h5_attr_double(file, "gamma0", s->mode == SHEAR_OSCILLATORY ? s->gamma0 : 0.0);
    h5_attr_double(file, "omega", s->omega);
    h5_attr_double(file, "gdot0", s->gdot0);
    h5_attr_double(file, "mu_p", c->mu_p);
    h5_attr_int(file, "n_discs", (long long)c->n_discs);
    h5_attr_double(file, "length_x", c->length_x);
    double t_sample = s->dt * (double)s->steps_per_sample;
    h5_attr_double(file, "pre_shear_end_time", t_sample * (double)s->n_pre_samples);
    h5_attr_double(file, "measure_end_time", t_sample * (double)(s->n_samples - 1));
    h5_attr_double(file, "dt", s->dt);
    h5_attr_int(file, "steps_per_sample", (long long)s->steps_per_sample);
    h5_attr_int(file, "samples_per_period", s->mode == SHEAR_OSCILLATORY ? (long long)c->samples_per_period : 0);
    h5_attr_double(file, "sample_strain", s->mode == SHEAR_STEADY ? c->sample_strain : 0.0);
    h5_attr_int(file, "n_fabric_bins", w->n_bins);
    h5_attr_double(file, "bulk_margin", c->bulk_margin);
    h5_attr_double(file, "pressure_step_factor", c->pressure_step_factor);
    h5_attr_double(file, "pressure_step_strain", c->pressure_step_strain);
    if (c->equilibrate) h5_attr_int(file, "equilibrate", 1);

    for (int k = 0; k < N_COLUMNS; k++) w->columns[k] = h5_growing_create(file, ts_column(SCALAR_NAMES[k]), 0, CHUNK_ROWS);
    w->measuring = h5_growing_create(file, ts_column("measuring"), 0, CHUNK_ROWS);
    for (int f = 0; f < 3; f++) w->fabric[f] = h5_growing_create(file, ts_column(FABRIC_NAMES[f]), w->n_bins, CHUNK_ROWS);
    {
        double *edges = sc_malloc((size_t)(w->n_bins + 1) * sizeof *edges);
        for (int b = 0; b <= w->n_bins; b++) edges[b] = 3.14159265358979323846 * b / w->n_bins;
        hsize_t dim = (hsize_t)w->n_bins + 1;
        h5_write_fixed(file, ts_column("fabric_theta_edges"), 1, &dim, edges);
        free(edges);
    }
    w->buf = sc_malloc(TIMESERIES_BLOCK * N_COLUMNS * sizeof(double));
    w->buf_measuring = sc_malloc(TIMESERIES_BLOCK);
    for (int f = 0; f < 3; f++)
        w->buf_fabric[f] = sc_malloc((size_t)TIMESERIES_BLOCK * (size_t)w->n_bins * sizeof(double));
    if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) {
        fprintf(stderr, "shearcell: cannot write %s\n", path);
        w->write_failed = 1;
        timeseries_close(w);
        return NULL;
    }
    return w;
}

int timeseries_set_source(timeseries_writer *w, const char *path, const char *revision, const char *config_ini,
                          long long step, double strain)
{
    h5_attr_string(w->file, "start_from", path);
    h5_attr_string(w->file, "start_from_revision", revision);
    h5_attr_string(w->file, "start_from_config", config_ini);
    h5_attr_int(w->file, "start_from_step", step);
    h5_attr_double(w->file, "start_from_strain", strain);
    return H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0 ? -1 : 0;
}

int timeseries_mark_window(timeseries_writer *w, int64_t first, int64_t end, double t_first, double t_last,
                           int equilibrated, double strain, int n_tests, const char *reason)
{
    if (timeseries_flush(w)) return -1;
    const hsize_t start = (hsize_t)first, count = (hsize_t)(end - first);
    signed char *ones = sc_malloc((size_t)count + 1);
    memset(ones, 1, (size_t)count + 1);
    hid_t fs = H5Dget_space(w->measuring);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, NULL, &count, NULL);
    hid_t ms = H5Screate_simple(1, &count, NULL);
    int rc = H5Dwrite(w->measuring, H5T_NATIVE_SCHAR, ms, fs, H5P_DEFAULT, ones) < 0 ? -1 : 0;
    H5Sclose(ms);
    H5Sclose(fs);
    free(ones);
    /* a run that died after this and restarted from the checkpoint before it writes them again */
    h5_attr_double(w->file, "pre_shear_end_time", t_first);
    h5_attr_double(w->file, "measure_end_time", t_last);
    h5_attr_int(w->file, "equilibrated", equilibrated);
    h5_attr_double(w->file, "equilibration_strain", strain);
    h5_attr_int(w->file, "equilibration_tests", n_tests);
    h5_attr_string(w->file, "equilibration_reason", reason);
    if (!rc && H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0) rc = -1;
    if (rc) {
        w->write_failed = 1;
        fprintf(stderr, "shearcell: flagging the measured window in the time series failed (disk full?)\n");
    }
    return rc;
}

char *timeseries_read_config(const char *path)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return NULL;
    char *v = NULL;
    hid_t a = H5Aopen(f, "config", H5P_DEFAULT);
    if (a >= 0) {
        hid_t t = H5Aget_type(a);
        if (H5Tget_class(t) == H5T_STRING && !H5Tis_variable_str(t)) {
            v = sc_calloc(H5Tget_size(t) + 1, 1);
            if (H5Aread(a, t, v) < 0) {
                free(v);
                v = NULL;
            }
        }
        H5Tclose(t);
        H5Aclose(a);
    }
    H5Fclose(f);
    return v;
}

timeseries_writer *timeseries_open_append(const char *path, int64_t n_keep, const sc_config *c,
                                          const shear_schedule *s, const char *config_ini,
                                          char *msg, size_t msg_len, int *io_error)
{
    *io_error = 0;
    /* Reopening rewrites metadata (extents, attributes) in place; a write
     * that fails half-way for want of space leaves a file HDF5 cannot open
     * again, so a nearly full disk is refused before anything is touched. */
    char dir[1100];
    snprintf(dir, sizeof dir, "%s", path);
    struct statvfs fs;
    if (statvfs(dirname(dir), &fs) == 0 &&
        (unsigned long long)fs.f_bavail * fs.f_frsize < TIMESERIES_REOPEN_MIN_FREE) {
        snprintf(msg, msg_len, "cannot append to the time series %s: only %llu bytes free on its file "
                               "system, %d needed (disk full?); nothing was changed", path,
                 (unsigned long long)fs.f_bavail * fs.f_frsize, TIMESERIES_REOPEN_MIN_FREE);
        *io_error = 1;
        return NULL;
    }
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (file < 0) {
        snprintf(msg, msg_len, "cannot open the time series %s for appending (missing or corrupt)", path);
        return NULL;
    }
    char schema[64] = "";
    long long version = -1;
    hid_t a = H5Aopen(file, "schema", H5P_DEFAULT);
    if (a >= 0) {
        hid_t t = H5Aget_type(a);
        if (H5Tget_class(t) == H5T_STRING && H5Tget_size(t) < sizeof schema) H5Aread(a, t, schema);
        H5Tclose(t);
        H5Aclose(a);
    }
    a = H5Aopen(file, "schema_version", H5P_DEFAULT);
    if (a >= 0) {
        H5Aread(a, H5T_NATIVE_LLONG, &version);
        H5Aclose(a);
    }
    const h5_file_spec *spec = &H5_FILES[H5_TIMESERIES];
    if (strcmp(schema, spec->schema) || version != spec->version) {
        snprintf(msg, msg_len, "%s is not a %s file of schema_version %d", path, spec->schema, spec->version);
        H5Fclose(file);
        return NULL;
    }
    timeseries_writer *w = sc_calloc(1, sizeof *w);
    w->file = file;
    w->n_bins = (int)c->fabric_bins;
    hid_t *all[N_COLUMNS + 4];
    const char *names[N_COLUMNS + 4];
    for (int k = 0; k < N_COLUMNS; k++) {
        all[k] = &w->columns[k];
        names[k] = SCALAR_NAMES[k];
    }
    all[N_COLUMNS] = &w->measuring;
    names[N_COLUMNS] = "measuring";
    for (int f = 0; f < 3; f++) {
        all[N_COLUMNS + 1 + f] = &w->fabric[f];
        names[N_COLUMNS + 1 + f] = FABRIC_NAMES[f];
    }
    int bad = 0, write_failed = 0;
    for (int k = 0; k < N_COLUMNS + 4; k++) *all[k] = -1;
    for (int k = 0; k < N_COLUMNS + 4 && !bad; k++) {
        *all[k] = H5Dopen2(file, names[k], H5P_DEFAULT);
        hsize_t dims[2] = {0, 0};
        int nd = -1;
        if (*all[k] >= 0) {
            hid_t sp = H5Dget_space(*all[k]);
            nd = H5Sget_simple_extent_ndims(sp);
            if (nd >= 1 && nd <= 2) H5Sget_simple_extent_dims(sp, dims, NULL);
            H5Sclose(sp);
        }
        int want_nd = k > N_COLUMNS ? 2 : 1;
        if (*all[k] < 0 || nd != want_nd || (want_nd == 2 && dims[1] != (hsize_t)w->n_bins)) {
            snprintf(msg, msg_len, "%s: dataset '%s' is missing or has the wrong shape", path, names[k]);
            bad = 1;
        } else if (dims[0] < (hsize_t)n_keep) {
            snprintf(msg, msg_len, "%s: dataset '%s' has %llu rows, fewer than the checkpoint's %lld samples "
                                   "(a time series from another run?)", path, names[k],
                     (unsigned long long)dims[0], (long long)n_keep);
            bad = 1;
        } else {
            dims[0] = (hsize_t)n_keep;
            if (H5Dset_extent(*all[k], dims) < 0) {
                snprintf(msg, msg_len, "%s: cannot drop the rows after the checkpoint", path);
                bad = 1;
            }
        }
    }
    if (!bad) {
        double t_sample = s->dt * (double)s->steps_per_sample;
        h5_attr_double(file, "measure_end_time", t_sample * (double)(s->n_samples - 1));
        h5_attr_string(file, "config", config_ini);
        if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) {
            snprintf(msg, msg_len, "cannot write the time series %s (disk full?)", path);
            bad = write_failed = 1;
        }
    }
    if (bad) {
        for (int k = 0; k < N_COLUMNS + 4; k++)
            if (*all[k] >= 0) H5Dclose(*all[k]);
        h5par_close_file(file, write_failed);
        *io_error = write_failed;
        free(w);
        return NULL;
    }
    w->n_rows = (hsize_t)n_keep;
    w->buf = sc_malloc(TIMESERIES_BLOCK * N_COLUMNS * sizeof(double));
    w->buf_measuring = sc_malloc(TIMESERIES_BLOCK);
    for (int f = 0; f < 3; f++)
        w->buf_fabric[f] = sc_malloc((size_t)TIMESERIES_BLOCK * (size_t)w->n_bins * sizeof(double));
    return w;
}

int timeseries_flush(timeseries_writer *w)
{
    if (!w || w->n_buffered == 0) return 0;
    int rc = 0, n = w->n_buffered;
    for (int k = 0; k < N_COLUMNS && !rc; k++)
        rc = h5_growing_write(w->columns[k], 0, w->n_rows, n, H5T_NATIVE_DOUBLE, w->buf, N_COLUMNS, (hsize_t)k);
    if (!rc) rc = h5_growing_write(w->measuring, 0, w->n_rows, n, H5T_NATIVE_SCHAR, w->buf_measuring, 1, 0);
    for (int f = 0; f < 3 && !rc; f++)
        rc = h5_growing_write(w->fabric[f], w->n_bins, w->n_rows, n, H5T_NATIVE_DOUBLE, w->buf_fabric[f], 0, 0);
    for (int k = 0; k < w->n_extra && !rc; k++)
        rc = h5_growing_write(w->extra[k], 0, w->n_rows, n, H5T_NATIVE_DOUBLE, w->buf_extra, (hsize_t)w->n_extra,
                          (hsize_t)k);
    if (!rc && H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0) rc = -1;
    if (rc) {
        w->write_failed = 1;
        fprintf(stderr, "shearcell: writing the time series failed (disk full?)\n");
        return -1;
    }
    w->n_rows += (hsize_t)n;
    w->n_buffered = 0;
    return 0;
}

int timeseries_append(timeseries_writer *w, const timeseries_row *r)
{
    double *row = w->buf + (size_t)w->n_buffered * N_COLUMNS;
#define TS_VALUE(name, units, what) r->name,
    const double values[N_COLUMNS] = {TIMESERIES_SCALARS(TS_VALUE)};
#undef TS_VALUE
    memcpy(row, values, sizeof values);
    w->buf_measuring[w->n_buffered] = (signed char)r->measuring;
    size_t off = (size_t)w->n_buffered * (size_t)w->n_bins;
    memcpy(w->buf_fabric[0] + off, r->fabric_count, (size_t)w->n_bins * sizeof(double));
    memcpy(w->buf_fabric[1] + off, r->fabric_fn, (size_t)w->n_bins * sizeof(double));
    memcpy(w->buf_fabric[2] + off, r->fabric_ft, (size_t)w->n_bins * sizeof(double));
    for (int k = 0; k < w->n_extra; k++) {
        w->buf_extra[(size_t)w->n_buffered * (size_t)w->n_extra + (size_t)k] = w->next_extra[k];
        w->next_extra[k] = NAN;
    }
    w->n_buffered++;
    return w->n_buffered == TIMESERIES_BLOCK ? timeseries_flush(w) : 0;
}

int timeseries_add_column(timeseries_writer *w, const char *name)
{
    if (!w || w->n_buffered) return -1;
    hid_t ds;
    if (H5Lexists(w->file, name, H5P_DEFAULT) > 0) {
        /* reopened after a restart: keep the rows before the checkpoint */
        ds = H5Dopen2(w->file, name, H5P_DEFAULT);
        hsize_t dims[1] = {w->n_rows};
        if (ds < 0 || H5Dset_extent(ds, dims) < 0) return -1;
    } else {
        ds = h5_growing_create(w->file, ts_column(name), 0, CHUNK_ROWS);
        if (ds < 0) return -1;
        if (w->n_rows) { /* switched on at a restart: earlier rows are NaN */
            double *nan = sc_malloc((size_t)w->n_rows * sizeof *nan);
            for (hsize_t r = 0; r < w->n_rows; r++) nan[r] = NAN;
            int rc = h5_growing_write(ds, 0, 0, (int)w->n_rows, H5T_NATIVE_DOUBLE, nan, 1, 0);
            free(nan);
            if (rc) return -1;
        }
    }
    int k = w->n_extra++;
    w->extra = sc_realloc(w->extra, (size_t)w->n_extra * sizeof *w->extra);
    w->extra[k] = ds;
    w->next_extra = sc_realloc(w->next_extra, (size_t)w->n_extra * sizeof *w->next_extra);
    w->next_extra[k] = NAN;
    free(w->buf_extra);
    w->buf_extra = sc_malloc((size_t)TIMESERIES_BLOCK * (size_t)w->n_extra * sizeof *w->buf_extra);
    return k;
}

void timeseries_set_column(timeseries_writer *w, int col, double v)
{
    if (w && col >= 0 && col < w->n_extra) w->next_extra[col] = v;
}

int timeseries_close(timeseries_writer *w)
{
    if (!w) return 0;
    int rc = timeseries_flush(w);
    for (int k = 0; k < N_COLUMNS; k++) H5Dclose(w->columns[k]);
    H5Dclose(w->measuring);
    for (int f = 0; f < 3; f++) H5Dclose(w->fabric[f]);
    for (int k = 0; k < w->n_extra; k++) H5Dclose(w->extra[k]);
    free(w->extra);
    free(w->buf_extra);
    free(w->next_extra);
    if (h5par_close_file(w->file, w->write_failed) < 0) rc = -1;
    free(w->buf);
    free(w->buf_measuring);
    for (int f = 0; f < 3; f++) free(w->buf_fabric[f]);
    free(w);
    return rc;
}
