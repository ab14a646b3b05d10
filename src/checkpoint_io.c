/* checkpoint_io.c: checkpoint writer, validating reader and restore. */
#include "checkpoint_io.h"

#include <hdf5.h>
#include <math.h>
#include <stddef.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"
#include "geometry.h"
#include "h5_par.h"
#include "parallel.h"
#include "h5_schema.h"

/* Discs and springs go through the file in rounds of H5PAR_ROUND_ROWS disc
 * ids (h5par_write_rounds): the write's and the read's buffers hold one
 * round, not the system.  Their datasets are DISC_DATASETS and
 * SPRING_DATASETS (h5_schema.h). */

typedef struct {
    const simulation *s;
    const int *first, *order; /* round r's owned discs: order[first[r] .. first[r + 1]) */
    int64_t *spring_gid;      /* one disc's springs (neighbor_live_springs) */
    double *spring_xi;
} ck_rounds;

static int64_t fill_discs(void *ctx, int r, int64_t lo, int64_t hi, void **records, int64_t *cap)
{
    (void)lo, (void)hi;
    const ck_rounds *cr = ctx;
    const disc_arrays *d = &cr->s->d;
    disc_row *row = h5par_reserve(records, cap, cr->first[r + 1] - cr->first[r], sizeof *row);
    int64_t m = 0;
    for (int k = cr->first[r]; k < cr->first[r + 1]; k++) {
        const int i = cr->order[k];
        row[m++] = (disc_row){.gid = {d->gid[i]}, .position = {d->x[i], d->y[i]}, .velocity = {d->vx[i], d->vy[i]},
                              .angular_velocity = {d->w[i]}, .diameter = {2.0 * d->rad[i]}};
    }
    return m;
}

static int64_t fill_springs(void *ctx, int r, int64_t lo, int64_t hi, void **records, int64_t *cap)
{
    (void)lo, (void)hi;
    const ck_rounds *cr = ctx;
    const simulation *s = cr->s;
    int64_t n = 0;
    for (int k = cr->first[r]; k < cr->first[r + 1]; k++)
        n += neighbor_live_springs(&s->nl, &s->d, cr->order[k], cr->spring_gid, cr->spring_xi);
    spring_row *row = h5par_reserve(records, cap, n, sizeof *row);
    int64_t m = 0;
    for (int k = cr->first[r]; k < cr->first[r + 1]; k++) {
        const int i = cr->order[k];
        const int c = neighbor_live_springs(&s->nl, &s->d, i, cr->spring_gid, cr->spring_xi);
        for (int q = 0; q < c; q++)
            row[m++] = (spring_row){.owner = {s->d.gid[i]}, .partner = {cr->spring_gid[q]}, .xi = {cr->spring_xi[q]}};
    }
    return m;
}

/* Room for one disc's springs, read straight from the neighbour lists. */
static void spring_scratch_new(ck_rounds *cr, const neighbor_list *nl, int n_owned)
{
    int max_deg = 1;
    for (int i = 0; i < n_owned; i++)
        if (nl->start[i + 1] - nl->start[i] > max_deg) max_deg = nl->start[i + 1] - nl->start[i];
    cr->spring_gid = sc_malloc((size_t)max_deg * sizeof(int64_t));
    cr->spring_xi = sc_malloc((size_t)max_deg * sizeof(double));
}

static const h5_column *ck_column(const char *name) { return h5_schema_column(H5_CHECKPOINT, name); }

static const char *const EQ_NAMES[EQUIL_N_Q] = {"H", "phi", "P"};

/* run.equilibrate: the counters and the samples the next tests need (rank 0 writes the rows). */
static int write_equilibrate(hid_t f, const equilibrator *e, int root)
{
    hid_t g = h5par_group(f, "equilibrate");
    h5_attr_int(g, "window", (long long)e->window);
    h5_attr_int(g, "n_seen", (long long)e->n_seen);
    h5_attr_int(g, "decided", e->decided);
    h5_attr_int(g, "equilibrated", e->equilibrated);
    h5_attr_int(g, "n_tests", e->n_tests);
    h5_attr_int(g, "window_start", (long long)e->window_start);
    const int64_t m = equil_saved_rows(e);
    double *v = sc_malloc((size_t)(m + 1) * sizeof *v);
    int rc = 0;
    char name[40];
    for (int q = 0; q < EQUIL_N_Q; q++) {
        equil_copy_rows(e, q, v);
        snprintf(name, sizeof name, "equilibrate/%s", EQ_NAMES[q]);
        rc |= h5par_write(g, ck_column(name), m, 0, root ? m : 0, v);
    }
    free(v);
    H5Gclose(g);
    return rc;
}

/* The walls and the snapshot catalogue (rank 0's rows). */
static int write_walls_and_catalog(hid_t f, const walls *wl, const snapshot_catalog *cat, int root)
{
    hid_t g = h5par_group(f, "walls");
    const int64_t r2 = root ? 2 : 0;
    const double dv[4][2] = {{wl->y[0], wl->y[1]}, {wl->X[0], wl->X[1]}, {wl->vx[0], wl->vx[1]},
                             {wl->vy[0], wl->vy[1]}};
    static const char *names[4] = {"walls/y", "walls/X", "walls/vx", "walls/vy"};
    int rc = 0;
    for (int k = 0; k < 4; k++) rc |= h5par_write(g, ck_column(names[k]), 2, 0, r2, dv[k]);
    static const char *wn[2] = {"walls/diameter_bottom", "walls/diameter_top"};
    for (int w = 0; w < 2; w++) {
        double *dd = sc_malloc((size_t)wl->n[w] * sizeof *dd);
        for (int k = 0; k < wl->n[w]; k++) dd[k] = 2.0 * wl->rad[w][k];
        rc |= h5par_write(g, ck_column(wn[w]), wl->n[w], 0, root ? wl->n[w] : 0, dd);
        free(dd);
    }
    H5Gclose(g);
    g = h5par_group(f, "snapshots");
    h5_attr_int(g, "n_total", (long long)cat->n_total);
    const int64_t rn = root ? cat->n : 0;
    rc |= h5par_write(g, ck_column("snapshots/index"), cat->n, 0, rn, cat->index);
    rc |= h5par_write(g, ck_column("snapshots/time"), cat->n, 0, rn, cat->time);
    rc |= h5par_write(g, ck_column("snapshots/n_contacts"), cat->n, 0, rn, cat->n_contacts);
    H5Gclose(g);
    return rc;
}

int checkpoint_write(simulation *s, const char *dir, int64_t n_rows, const snapshot_catalog *cat,
                     double *bytes)
{
    const int root = par_rank() == 0;
    const int64_t N = s->cfg.n_discs;
    const disc_arrays *d = &s->d;
    int *first, *order;
    h5par_bucket_by_round(d->gid, d->n_owned, N, &first, &order);
    ck_rounds cr = {.s = s, .first = first, .order = order};
    spring_scratch_new(&cr, &s->nl, d->n_owned);
    int64_t nh_total = 0;
    for (int i = 0; i < d->n_owned; i++) nh_total += neighbor_live_springs(&s->nl, d, i, cr.spring_gid, cr.spring_xi);
    par_sum_i64(&nh_total, 1);

    char path[1300], tmp[1300];
    snprintf(path, sizeof path, "%s/%s", dir, CHECKPOINT_NAME);
    snprintf(tmp, sizeof tmp, "%s/%s.tmp", dir, CHECKPOINT_NAME);
    const double t = (double)s->step * s->sched.dt;
    int rc = 0;
    hid_t f = h5par_create(tmp);
    if (f < 0) {
        if (root) fprintf(stderr, "shearcell: cannot create checkpoint %s\n", tmp);
        rc = -1;
    } else {
        char *ini = config_to_ini(&s->cfg);
        h5_write_provenance(f, H5_CHECKPOINT, ini);
        free(ini);
        h5_attr_int(f, "step", (long long)s->step);
        h5_attr_double(f, "time", t);
        h5_attr_double(f, "strain", shear_abs_strain(&s->sched, t));
        h5_attr_int(f, "n_samples", (long long)n_rows);
        h5_attr_int(f, "n_discs", (long long)N);
        h5_attr_int(f, "n_history", (long long)nh_total);
        h5_attr_int(f, "n_ranks", par_size());
        hid_t g = h5par_group(f, "discs");
        rc |= h5par_write_rounds(g, DISC_COLUMNS, N_DISC_COLUMNS, H5_CHECKPOINT, sizeof(disc_row), N, -1, 1,
                                 fill_discs, &cr);
        H5Gclose(g);
        g = h5par_group(f, "history");
        rc |= h5par_write_rounds(g, SPRING_COLUMNS, N_SPRING_COLUMNS, H5_CHECKPOINT, sizeof(spring_row), N,
                                 nh_total, 2, fill_springs, &cr);
        H5Gclose(g);
        rc |= write_walls_and_catalog(f, &s->wl, cat, root);
        if (s->eq) rc |= write_equilibrate(f, s->eq, root);
        rc |= h5par_close_commit(f, tmp, path, 1);
    }
    free(first);
    free(order);
    free(cr.spring_gid);
    free(cr.spring_xi);
    *bytes = (double)N * (double)h5_row_bytes(DISC_COLUMNS, N_DISC_COLUMNS, H5_CHECKPOINT) +
             (double)nh_total * (double)h5_row_bytes(SPRING_COLUMNS, N_SPRING_COLUMNS, H5_CHECKPOINT);
    if (rc) {
        if (root) fprintf(stderr, "shearcell: writing the checkpoint %s failed\n", path);
        return EXIT_RUNTIME;
    }
    return 0;
}

/* ---- reader ---- */

typedef struct {
    const char *path;
    char *msg;
    size_t len;
    int failed;
} reader;

__attribute__((format(printf, 2, 3))) static void fail(reader *r, const char *fmt, ...)
{
    if (r->failed) return;
    r->failed = 1;
    char what[600];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    snprintf(r->msg, r->len, "checkpoint '%s' refused: %s", r->path, what);
}

static int read_attr_int(reader *r, hid_t f, const char *name, long long *v)
{
    if (r->failed) return -1;
    hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    if (a < 0 || H5Aread(a, H5T_NATIVE_LLONG, v) < 0) {
        if (a >= 0) H5Aclose(a);
        fail(r, "attribute '%s' is missing or not an integer", name);
        return -1;
    }
    H5Aclose(a);
    return 0;
}

static int read_attr_double(reader *r, hid_t f, const char *name, double *v)
{
    if (r->failed) return -1;
    hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    if (a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, v) < 0 || !isfinite(*v)) {
        if (a >= 0) H5Aclose(a);
        fail(r, "attribute '%s' is missing or not a finite number", name);
        return -1;
    }
    H5Aclose(a);
    return 0;
}

static char *read_attr_string(reader *r, hid_t f, const char *name)
{
    if (r->failed) return NULL;
    hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    if (a < 0) {
        fail(r, "attribute '%s' is missing", name);
        return NULL;
    }
    hid_t t = H5Aget_type(a);
    char *v = NULL;
    if (H5Tget_class(t) == H5T_STRING && !H5Tis_variable_str(t)) {
        size_t n = H5Tget_size(t);
        v = sc_calloc(n + 1, 1);
        if (H5Aread(a, t, v) < 0) {
            free(v);
            v = NULL;
        }
    }
    H5Tclose(t);
    H5Aclose(a);
    if (!v) fail(r, "attribute '%s' is not a fixed-length string", name);
    return v;
}

/* Length of a 1-D dataset; -1 if it is missing or not 1-D. */
static int64_t dataset_length_1d(hid_t f, const char *name)
{
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    if (ds < 0) return -1;
    hsize_t dim = 0;
    hid_t sp = H5Dget_space(ds);
    int ok = H5Sget_simple_extent_ndims(sp) == 1;
    if (ok) H5Sget_simple_extent_dims(sp, &dim, NULL);
    H5Sclose(sp);
    H5Dclose(ds);
    return ok ? (int64_t)dim : -1;
}

/* Rows [lo, lo + n) of an open dataset of cols columns (0: 1-D) into buf;
 * < 0 on a read error. */
static herr_t read_rows(hid_t ds, hid_t mem_type, int64_t lo, int64_t n, int cols, void *buf)
{
    const int rank = cols > 0 ? 2 : 1;
    hid_t fs = H5Dget_space(ds);
    hsize_t start[2] = {(hsize_t)lo, 0}, count[2] = {(hsize_t)n, (hsize_t)(cols > 0 ? cols : 1)};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t ms = H5Screate_simple(rank, count, NULL);
    herr_t e = H5Dread(ds, mem_type, ms, fs, H5P_DEFAULT, buf);
    H5Sclose(ms);
    H5Sclose(fs);
    return e;
}

static int64_t round_rows(int64_t lo, int64_t rows)
{
    return rows - lo < H5PAR_ROUND_ROWS ? rows - lo : H5PAR_ROUND_ROWS;
}

/* Sees rows [first, first + n) of a dataset as they are read. */
typedef void (*chunk_fn)(void *ctx, int64_t first, int64_t n, const void *data);

/* Reads a dataset of exactly `rows` rows of cols (0: 1-D) 8-byte elements
 * of the expected class in rounds of H5PAR_ROUND_ROWS rows, handing each to
 * visit (may be NULL), and checks its finiteness (floats) and checksum, in
 * the order a whole read would find the faults.  0, or -1 after fail(). */
static int scan(reader *r, hid_t f, const char *name, int is_float, int64_t rows, int cols, chunk_fn visit,
                void *ctx)
{
    if (r->failed) return -1;
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    if (ds < 0) {
        fail(r, "dataset '%s' is missing", name);
        return -1;
    }
    const int want_nd = cols > 0 ? 2 : 1, c = cols > 0 ? cols : 1;
    hid_t t = H5Dget_type(ds), sp = H5Dget_space(ds);
    hsize_t dims[2] = {0, 0};
    int nd = H5Sget_simple_extent_ndims(sp);
    if (nd == want_nd) H5Sget_simple_extent_dims(sp, dims, NULL);
    int ok_type = H5Tget_class(t) == (is_float ? H5T_FLOAT : H5T_INTEGER) && H5Tget_size(t) == 8;
    H5Tclose(t);
    H5Sclose(sp);
    if (nd != want_nd || (int64_t)dims[0] != rows || (cols > 0 && (int)dims[1] != cols) || !ok_type) {
        H5Dclose(ds);
        fail(r, "dataset '%s' has shape/type %s%lld rows, expected (%lld%s) of 8-byte %s", name,
             nd == want_nd ? "" : "of another rank, ", (long long)dims[0], (long long)rows,
             cols > 0 ? ", cols" : ",", is_float ? "floats" : "integers");
        return -1;
    }
    long long want = 0;
    hid_t a = H5Aopen(ds, "checksum", H5P_DEFAULT);
    int bad_sum = a < 0 || H5Aread(a, H5T_NATIVE_LLONG, &want) < 0;
    if (a >= 0) H5Aclose(a);
    void *buf = sc_malloc((size_t)(round_rows(0, rows) + 1) * 8 * (size_t)c);
    int64_t sum = 0, non_finite = -1;
    int unreadable = 0;
    for (int64_t lo = 0; lo < rows; lo += H5PAR_ROUND_ROWS) {
        const int64_t n = round_rows(lo, rows);
        if (read_rows(ds, is_float ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64, lo, n, cols, buf) < 0) {
            unreadable = 1;
            break;
        }
        for (int64_t i = 0; is_float && non_finite < 0 && i < n * c; i++)
            if (!isfinite(((double *)buf)[i])) non_finite = lo + i / c;
        sum += h5_checksum(buf, 8, lo * c, n * c);
        if (visit) visit(ctx, lo, n, buf);
    }
    free(buf);
    H5Dclose(ds);
    if (unreadable) fail(r, "dataset '%s' cannot be read (truncated or corrupt file)", name);
    else if (non_finite >= 0)
        fail(r, "dataset '%s' holds a non-finite value at row %lld", name, (long long)non_finite);
    else if (bad_sum || sum != (int64_t)want) fail(r, "dataset '%s' fails its checksum (corrupt file)", name);
    return r->failed ? -1 : 0;
}

static int scan_1d(reader *r, hid_t f, const char *name, int is_float, int64_t rows, chunk_fn visit, void *ctx)
{
    return scan(r, f, name, is_float, rows, 0, visit, ctx);
}

static void copy_rows(void *ctx, int64_t first, int64_t n, const void *data)
{
    memcpy((char *)ctx + (size_t)first * 8, data, (size_t)n * 8);
}

/* A small dataset read whole (walls, snapshot catalogue); NULL after fail(). */
static void *read_1d(reader *r, hid_t f, const char *name, int is_float, int64_t rows)
{
    if (r->failed) return NULL;
    void *data = sc_malloc((size_t)(rows + 1) * 8);
    if (scan_1d(r, f, name, is_float, rows, copy_rows, data)) {
        free(data);
        return NULL;
    }
    return data;
}

/* The first row whose gid is not the row number, or whose size is not positive. */
typedef struct {
    int64_t row;
    int64_t gid;
    double rad;
} first_bad;

static void check_gid(void *ctx, int64_t first, int64_t n, const void *data)
{
    first_bad *b = ctx;
    const int64_t *g = data;
    for (int64_t i = 0; b->row < 0 && i < n; i++)
        if (g[i] != first + i) *b = (first_bad){first + i, g[i], 0};
}

static void check_size(void *ctx, int64_t first, int64_t n, const void *data)
{
    first_bad *b = ctx;
    const double *v = data;
    for (int64_t i = 0; b->row < 0 && i < n; i++)
        if (!(v[i] > 0)) *b = (first_bad){first + i, 0, v[i]};
}

/* /history rows in range and strictly sorted by (owner, partner), read in rounds. */
static void check_history_rows(reader *r, hid_t f, int64_t N, int64_t n_all, int64_t n_hist)
{
    if (r->failed || n_hist == 0) return;
    hid_t ds_o = H5Dopen2(f, "/history/owner", H5P_DEFAULT), ds_p = H5Dopen2(f, "/history/partner", H5P_DEFAULT);
    int64_t *own = sc_malloc((size_t)round_rows(0, n_hist) * sizeof *own);
    int64_t *par = sc_malloc((size_t)round_rows(0, n_hist) * sizeof *par);
    int64_t prev_o = -1, prev_p = -1;
    for (int64_t lo = 0; !r->failed && lo < n_hist; lo += H5PAR_ROUND_ROWS) {
        const int64_t n = round_rows(lo, n_hist);
        if (read_rows(ds_o, H5T_NATIVE_INT64, lo, n, 0, own) < 0 || read_rows(ds_p, H5T_NATIVE_INT64, lo, n, 0, par) < 0) {
            fail(r, "dataset '/history' cannot be read (truncated or corrupt file)");
            break;
        }
        for (int64_t i = 0; !r->failed && i < n; i++) {
            const int64_t k = lo + i, o = own[i], p = par[i];
            int sorted = k == 0 || prev_o < o || (prev_o == o && prev_p < p);
            if (o < 0 || o >= N || p < 0 || p >= n_all || p == o || !sorted)
                fail(r, "/history row %lld (owner %lld, partner %lld) is out of range or out of order",
                     (long long)k, (long long)o, (long long)p);
            prev_o = o;
            prev_p = p;
        }
    }
    free(own);
    free(par);
    H5Dclose(ds_o);
    H5Dclose(ds_p);
}

/* Where a checkpoint keeps the per-disc state: from version 2 the
 * checkpoint columns of DISC_DATASETS; version 1 one 1-D dataset per
 * component (x, y, vx, vy, w, radius), read into the same disc_row. */
enum { N_DISC_SOURCES = 8 };
typedef struct {
    char name[48];
    int cols;
    size_t offset; /* in disc_row */
    double scale;  /* file value times scale is the row's (a v1 radius is half the diameter) */
} disc_source;

static int disc_sources(int version, disc_source *out)
{
    int n = 0;
    if (version >= 2) {
        for (int k = 0; k < N_DISC_COLUMNS; k++)
            if (DISC_COLUMNS[k].files & H5_IN_CHECKPOINT) {
                out[n] = (disc_source){"", DISC_COLUMNS[k].cols, DISC_COLUMNS[k].offset, 1};
                snprintf(out[n++].name, sizeof out->name, "/%s", DISC_COLUMNS[k].name);
            }
        return n;
    }
    static const disc_source V1[] = {
        {"/discs/gid", 0, offsetof(disc_row, gid), 1},
        {"/discs/x", 0, offsetof(disc_row, position), 1},
        {"/discs/y", 0, offsetof(disc_row, position) + 8, 1},
        {"/discs/vx", 0, offsetof(disc_row, velocity), 1},
        {"/discs/vy", 0, offsetof(disc_row, velocity) + 8, 1},
        {"/discs/w", 0, offsetof(disc_row, angular_velocity), 1},
        {"/discs/radius", 0, offsetof(disc_row, diameter), 2},
    };
    memcpy(out, V1, sizeof V1);
    return (int)(sizeof V1 / sizeof V1[0]);
}

/* The root attributes: schema and version, configuration, counts. */
static void read_header(reader *r, hid_t f, checkpoint_data *cd)
{
    char *schema = read_attr_string(r, f, "schema");
    long long version = -1, v;
    read_attr_int(r, f, "schema_version", &version);
    const h5_file_spec *spec = &H5_FILES[H5_CHECKPOINT];
    if (!r->failed && strcmp(schema, spec->schema)) fail(r, "schema is '%s', expected '%s'", schema, spec->schema);
    if (!r->failed && (version < 1 || version > spec->version))
        fail(r, "schema_version is %lld; this shearcell reads versions 1 to %d", version, spec->version);
    cd->version = (int)version;
    free(schema);
    cd->config_ini = read_attr_string(r, f, "config");
    cd->code_revision = read_attr_string(r, f, "code_revision");
    read_attr_double(r, f, "strain", &cd->strain);
    if (!read_attr_int(r, f, "step", &v)) cd->step = v;
    if (!read_attr_int(r, f, "n_samples", &v)) cd->n_rows = v;
    if (!read_attr_int(r, f, "n_discs", &v)) cd->n_discs = v;
    if (!read_attr_int(r, f, "n_history", &v)) cd->n_hist = v;
    if (!r->failed && (cd->n_discs < 2 || cd->n_hist < 0 || cd->step < 1 || cd->n_rows < 1))
        fail(r, "implausible counts (n_discs %lld, n_history %lld, step %lld, n_samples %lld)",
             (long long)cd->n_discs, (long long)cd->n_hist, (long long)cd->step, (long long)cd->n_rows);
}

/* /discs: every row checked (ids are the rows, sizes positive), in rounds; checkpoint_restore reads them again and keeps its rank's. */
static void read_discs(reader *r, hid_t f, checkpoint_data *cd)
{
    const int64_t N = cd->n_discs;
    first_bad bad_gid = {-1, 0, 0}, bad_size = {-1, 0, 0};
    disc_source src[N_DISC_SOURCES];
    const int n_src = disc_sources(cd->version, src);
    const char *size_name = "";
    for (int k = 0; k < n_src; k++) {
        const int is_gid = src[k].offset == offsetof(disc_row, gid), is_size = src[k].offset == offsetof(disc_row, diameter);
        if (is_size) size_name = src[k].name;
        scan(r, f, src[k].name, !is_gid, N, src[k].cols, is_gid ? check_gid : is_size ? check_size : NULL,
             is_gid ? &bad_gid : &bad_size);
    }
    if (!r->failed && bad_gid.row >= 0 && (bad_size.row < 0 || bad_gid.row <= bad_size.row))
        fail(r, "/discs/gid[%lld] = %lld, expected the row number", (long long)bad_gid.row, (long long)bad_gid.gid);
    else if (!r->failed && bad_size.row >= 0)
        fail(r, "%s[%lld] = %g is not positive", size_name, (long long)bad_size.row, bad_size.rad);
}

/* /walls: positions, velocities and the wall discs. */
static void read_walls(reader *r, hid_t f, checkpoint_data *cd)
{
    double *wy = read_1d(r, f, "/walls/y", 1, 2), *wX = read_1d(r, f, "/walls/X", 1, 2);
    double *wvx = read_1d(r, f, "/walls/vx", 1, 2), *wvy = read_1d(r, f, "/walls/vy", 1, 2);
    if (!r->failed)
        for (int w = 0; w < 2; w++) {
            cd->wall_y[w] = wy[w]; cd->wall_X[w] = wX[w];
            cd->wall_vx[w] = wvx[w]; cd->wall_vy[w] = wvy[w];
        }
    free(wy); free(wX); free(wvx); free(wvy);
    static const char *wn[2] = {"/walls/diameter_bottom", "/walls/diameter_top"};
    for (int w = 0; w < 2 && !r->failed; w++) {
        int64_t dim = dataset_length_1d(f, wn[w]);
        if (dim < 2 || dim > (int64_t)1 << 30) {
            fail(r, "dataset '%s' is missing or has an implausible size", wn[w]);
            break;
        }
        cd->n_wall[w] = (int)dim;
        cd->wall_diam[w] = read_1d(r, f, wn[w], 1, dim);
        for (int k = 0; !r->failed && k < cd->n_wall[w]; k++)
            if (!(cd->wall_diam[w][k] > 0)) fail(r, "%s[%d] is not positive", wn[w], k);
    }
}

/* /history: the springs, checked in rounds (read again by checkpoint_restore). */
static void read_history(reader *r, hid_t f, checkpoint_data *cd)
{
    scan_1d(r, f, "/history/owner", 0, cd->n_hist, NULL, NULL);
    scan_1d(r, f, "/history/partner", 0, cd->n_hist, NULL, NULL);
    scan_1d(r, f, "/history/xi", 1, cd->n_hist, NULL, NULL);
    check_history_rows(r, f, cd->n_discs, cd->n_discs + cd->n_wall[0] + cd->n_wall[1], cd->n_hist);
}

/* /snapshots: the catalogue of the snapshots written so far. */
static void read_catalog(reader *r, hid_t f, checkpoint_data *cd)
{
    if (!r->failed) {
        hid_t g = H5Gopen2(f, "/snapshots", H5P_DEFAULT);
        long long nt = 0;
        if (g < 0) fail(r, "group /snapshots is missing");
        else {
            read_attr_int(r, g, "n_total", &nt);
            H5Gclose(g);
        }
        int64_t dim = r->failed ? 0 : dataset_length_1d(f, "/snapshots/index");
        if (dim < 0) {
            fail(r, "dataset '/snapshots/index' is missing");
            dim = 0;
        }
        cd->cat.index = read_1d(r, f, "/snapshots/index", 0, (int64_t)dim);
        cd->cat.time = read_1d(r, f, "/snapshots/time", 1, (int64_t)dim);
        cd->cat.n_contacts = read_1d(r, f, "/snapshots/n_contacts", 0, (int64_t)dim);
        cd->cat.n = cd->cat.cap = (int)dim;
        cd->cat.n_total = nt;
    }
}

/* /equilibrate (run.equilibrate runs only): the drift test's state. */
static void read_equilibrate(reader *r, hid_t f, checkpoint_data *cd)
{
    if (!r->failed && H5Lexists(f, "/equilibrate", H5P_DEFAULT) > 0) {
        hid_t g = H5Gopen2(f, "/equilibrate", H5P_DEFAULT);
        long long a[6] = {0, 0, 0, 0, 0, 0};
        static const char *an[6] = {"window", "n_seen", "decided", "equilibrated", "n_tests", "window_start"};
        for (int k = 0; k < 6; k++) read_attr_int(r, g, an[k], &a[k]);
        H5Gclose(g);
        cd->eq_present = 1;
        cd->eq_window = a[0];
        cd->eq_n_seen = a[1];
        cd->eq_decided = (int)a[2];
        cd->eq_equilibrated = (int)a[3];
        cd->eq_n_tests = (int)a[4];
        cd->eq_window_start = a[5];
        cd->eq_n_rows = dataset_length_1d(f, "/equilibrate/H");
        if (!r->failed && (cd->eq_n_rows < 1 || cd->eq_window < 1 || cd->eq_n_seen != cd->n_rows))
            fail(r, "/equilibrate is inconsistent (%lld rows, window %lld, %lld samples seen; the time series "
                     "has %lld)", (long long)cd->eq_n_rows, (long long)cd->eq_window, (long long)cd->eq_n_seen,
                 (long long)cd->n_rows);
        char name[40];
        for (int q = 0; q < EQUIL_N_Q; q++) {
            snprintf(name, sizeof name, "/equilibrate/%s", EQ_NAMES[q]);
            cd->eq_rows[q] = read_1d(r, f, name, 1, cd->eq_n_rows);
        }
    }
}

int checkpoint_read(const char *path, checkpoint_data *cd, char *msg, size_t msg_len)
{
    memset(cd, 0, sizeof *cd);
    reader r = {.path = path, .msg = msg, .len = msg_len};
    /* only a regular file: HDF5 would open a FIFO and wait on it forever */
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        fail(&r, "%s, not a checkpoint file", S_ISDIR(st.st_mode) ? "a directory" : "not a regular file");
        return 1;
    }
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) {
        fail(&r, "cannot open it as HDF5 (missing, truncated or not a checkpoint)");
        return 1;
    }
    /* every dataset is read in rounds and checked, in this order */
    read_header(&r, f, cd);
    read_discs(&r, f, cd);
    read_walls(&r, f, cd);
    read_history(&r, f, cd);
    read_catalog(&r, f, cd);
    read_equilibrate(&r, f, cd);
    /* kept open for checkpoint_restore: it reads what was checked, even if
     * the path is replaced meanwhile */
    if (r.failed) H5Fclose(f);
    else cd->file = f;
    return r.failed;
}

int checkpoint_check_config(const checkpoint_data *cd, const sc_config *c, char *msg, size_t msg_len)
{
    shear_schedule sc;
    shear_schedule_init(&sc, c);
    const int64_t sps = sc.steps_per_sample;
    if (cd->n_discs != c->n_discs)
        snprintf(msg, msg_len, "the checkpoint holds %lld discs, its configuration says %lld",
                 (long long)cd->n_discs, (long long)c->n_discs);
    else if ((cd->step - 1) % sps != 0 || (cd->step - 1) / sps + 1 != cd->n_rows)
        snprintf(msg, msg_len, "step %lld and %lld samples do not fit the schedule (%lld steps per sample)",
                 (long long)cd->step, (long long)cd->n_rows, (long long)sps);
    else if (!c->equilibrate != !cd->eq_present)
        snprintf(msg, msg_len, "run.equilibrate = %s, but the checkpoint %s run.equilibrate's state (/equilibrate)",
                 c->equilibrate ? "true" : "false", cd->eq_present ? "holds" : "lacks");
    else return 0;
    return 1;
}

/* v as %g when that reads back as v, else with all 17 digits (values that differ in the last bits). */
static void format_exact(double v, char *out, size_t n)
{
    snprintf(out, n, "%g", v);
    if (strtod(out, NULL) != v) snprintf(out, n, "%.17g", v);
}

int checkpoint_check_source(const checkpoint_data *cd, const char *path, const sc_config *c, char *msg,
                            size_t msg_len)
{
    sc_config src;
    config_errors errs = {0};
    config_set_defaults(&src);
    config_parse(&src, cd->config_ini, path, NULL, 0, &errs);
    if (errs.count) {
        snprintf(msg, msg_len, "system.start_from = '%s': the configuration saved in it cannot be read: %s",
                 path, errs.lines[0]);
        config_errors_free(&errs);
        return 1;
    }
    char here[64] = "", there[64] = "";
    const char *key = NULL;
    if (cd->n_discs != c->n_discs || src.n_discs != c->n_discs) {
        key = "system.n_discs";
        snprintf(here, sizeof here, "%lld", (long long)c->n_discs);
        snprintf(there, sizeof there, "%lld", (long long)cd->n_discs);
    } else if (src.length_x != c->length_x) {
        key = "system.length_x";
        format_exact(c->length_x, here, sizeof here);
        format_exact(src.length_x, there, sizeof there);
    } else if (src.polydispersity != c->polydispersity) {
        key = "system.polydispersity";
        format_exact(c->polydispersity, here, sizeof here);
        format_exact(src.polydispersity, there, sizeof there);
    }
    if (!key) return 0;
    snprintf(msg, msg_len, "system.start_from = '%s': %s = %s in this configuration but %s in the run that "
             "wrote the checkpoint; they must agree (the discs and walls come from the file)", path, key, here,
             there);
    return 1;
}

void checkpoint_data_free(checkpoint_data *cd)
{
    if (cd->file > 0) H5Fclose(cd->file);
    free(cd->config_ini);
    free(cd->code_revision);
    for (int q = 0; q < EQUIL_N_Q; q++) free(cd->eq_rows[q]);
    free(cd->wall_diam[0]); free(cd->wall_diam[1]);
    snapshot_catalog_free(&cd->cat);
    memset(cd, 0, sizeof *cd);
}

/* Reads rows [lo, lo + n) of the open dataset (checked by checkpoint_read). */
static void reread_rows(hid_t f, const char *name, hid_t mem_type, int64_t lo, int64_t n, int cols, void *buf)
{
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    herr_t e = ds < 0 ? -1 : read_rows(ds, mem_type, lo, n, cols, buf);
    if (ds >= 0) H5Dclose(ds);
    SC_CHECK(e >= 0, "checkpoint: rereading rows %lld.. of %s failed", (long long)lo, name);
}

/* Rows [lo, lo + n) of the checkpoint's discs into row (scratch: n rows of
 * the widest dataset). */
static void read_disc_rows(const checkpoint_data *cd, int64_t lo, int64_t n, disc_row *row, double *scratch)
{
    disc_source src[N_DISC_SOURCES];
    const int n_src = disc_sources(cd->version, src);
    for (int k = 0; k < n_src; k++) {
        const int is_gid = src[k].offset == offsetof(disc_row, gid), c = src[k].cols > 0 ? src[k].cols : 1;
        reread_rows(cd->file, src[k].name, is_gid ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, lo, n, src[k].cols, scratch);
        for (int64_t i = 0; i < n; i++)
            for (int j = 0; j < c; j++) {
                double v = scratch[i * c + j];
                if (src[k].scale != 1) v *= src[k].scale;
                memcpy((char *)&row[i] + src[k].offset + 8 * (size_t)j, &v, 8);
            }
    }
}

/* Every rank reads the discs in rounds and keeps those of its strip, in id
 * order (as the scene's), with their exact (unwrapped) state. */
static void restore_discs(simulation *s, const checkpoint_data *cd)
{
    disc_arrays *d = &s->d;
    const int64_t round = round_rows(0, cd->n_discs);
    disc_row *row = sc_malloc((size_t)round * sizeof *row);
    double *scratch = sc_malloc(2 * (size_t)round * sizeof *scratch);
    for (int64_t lo = 0; lo < cd->n_discs; lo += H5PAR_ROUND_ROWS) {
        const int64_t n = round_rows(lo, cd->n_discs);
        read_disc_rows(cd, lo, n, row, scratch);
        for (int64_t i = 0; i < n; i++) {
            const disc_row *r = &row[i];
            int k = sim_add_disc(s, lo + i, r->position[0], r->position[1], 0.5 * r->diameter[0]);
            if (k < 0) continue;
            d->x[k] = r->position[0];
            d->vx[k] = r->velocity[0];
            d->vy[k] = r->velocity[1];
            d->w[k] = r->angular_velocity[0];
        }
    }
    free(row);
    free(scratch);
}

/* The springs of the kept discs, read in rounds: rows are sorted by owner and
 * the discs stored in id order, so one walk along both matches them.  A
 * first pass counts them per disc (h->start), the second stores them. */
static void restore_history(simulation *s, const checkpoint_data *cd)
{
    const disc_arrays *d = &s->d;
    contact_history *h = &s->hist;
    const int64_t nh = cd->n_hist;
    history_reserve(h, d->n_owned, 0);
    memset(h->start, 0, (size_t)(d->n_owned + 1) * sizeof *h->start);
    int64_t *own = sc_malloc((size_t)(round_rows(0, nh) + 1) * sizeof *own);
    int64_t *par = sc_malloc((size_t)(round_rows(0, nh) + 1) * sizeof *par);
    double *xi = sc_malloc((size_t)(round_rows(0, nh) + 1) * sizeof *xi);
    for (int pass = 0; pass < 2; pass++) {
        int j = 0, m = 0;
        for (int64_t lo = 0; lo < nh; lo += H5PAR_ROUND_ROWS) {
            const int64_t n = round_rows(lo, nh);
            reread_rows(cd->file, "/history/owner", H5T_NATIVE_INT64, lo, n, 0, own);
            if (pass) {
                reread_rows(cd->file, "/history/partner", H5T_NATIVE_INT64, lo, n, 0, par);
                reread_rows(cd->file, "/history/xi", H5T_NATIVE_DOUBLE, lo, n, 0, xi);
            }
            for (int64_t k = 0; k < n; k++) {
                while (j < d->n_owned && d->gid[j] < own[k]) j++;
                if (j == d->n_owned || d->gid[j] != own[k]) continue;
                if (!pass) {
                    h->start[j + 1]++;
                    continue;
                }
                h->gid[m] = par[k];
                h->xi[m] = xi[k];
                m++;
            }
        }
        if (!pass) {
            for (int i = 0; i < d->n_owned; i++) h->start[i + 1] += h->start[i];
            history_reserve(h, d->n_owned, h->start[d->n_owned]);
        }
    }
    h->n_discs = d->n_owned;
    free(own); free(par); free(xi);
}

void checkpoint_restore(simulation *s, const sc_config *c, const checkpoint_data *cd)
{
    sim_setup_walls(s, c, cd->n_discs, cd->wall_diam[0], cd->n_wall[0], cd->wall_diam[1], cd->n_wall[1],
                    cd->wall_y[0], cd->wall_y[1]);
    restore_discs(s, cd);
    restore_history(s, cd);
    for (int w = 0; w < 2; w++) {
        s->wl.X[w] = cd->wall_X[w];
        s->wl.vx[w] = cd->wall_vx[w];
        s->wl.vy[w] = cd->wall_vy[w];
        s->wl.y_build[w] = s->wl.y[w];
        s->wl.X_build[w] = s->wl.X[w];
    }
    s->step = cd->step;
    s->history_valid = 1;
    s->need_rebuild = 1;
}

void checkpoint_start_from(simulation *s, const sc_config *c, const checkpoint_data *cd)
{
    checkpoint_restore(s, c, cd);
    s->step = 0; /* time, strain and schedule start anew: only the state is the file's */
}
