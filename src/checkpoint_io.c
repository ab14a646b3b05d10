/* checkpoint_io.c: checkpoint writer, validating reader and restore. */
#include "checkpoint_io.h"

#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"
#include "geometry.h"
#include "h5_par.h"
#include "parallel.h"
#include "timeseries_io.h"

/* Discs and springs go through the file in rounds of H5PAR_ROUND_ROWS disc
 * ids: each round redistributes and writes (or reads) the rows of one id
 * range, so the write's and the read's buffers hold one round, not the system. */

typedef struct {
    int64_t gid;
    double v[6]; /* x, y, vx, vy, w, radius */
} ck_disc;

typedef struct {
    int64_t owner, partner;
    double xi;
} ck_hist;

static const char *disc_names[6] = {"x", "y", "vx", "vy", "w", "radius"};

static int write_discs(hid_t g, const disc_arrays *d, int64_t N, int n_rounds, const int *first, const int *order)
{
    static const char *units[6] = {"d", "d", "d P_ext/eta_f", "d P_ext/eta_f", "P_ext/eta_f", "d"};
    static const char *desc[6] = {"centre x, unwrapped (as in memory; wrap with L_x for display)",
                                  "centre y", "velocity x during the last step",
                                  "velocity y during the last step",
                                  "angular velocity during the last step (counter-clockwise)",
                                  "radius a_i"};
    h5par_dataset ds[7];
    int rc = h5par_dataset_create(&ds[0], g, "gid", H5T_STD_I64LE, N, 0);
    for (int c = 0; c < 6; c++) rc |= h5par_dataset_create(&ds[c + 1], g, disc_names[c], H5T_IEEE_F64LE, N, 0);
    ck_disc *mine = sc_malloc((H5PAR_ROUND_ROWS + 1) * sizeof *mine);
    int64_t *gcol = sc_malloc((H5PAR_ROUND_ROWS + 1) * sizeof *gcol);
    double *col = sc_malloc((H5PAR_ROUND_ROWS + 1) * sizeof *col);
    for (int r = 0; r < n_rounds; r++) {
        int64_t lo, hi;
        h5par_round_range(r, N, &lo, &hi);
        int m = 0;
        for (int k = first[r]; k < first[r + 1]; k++) {
            const int i = order[k];
            mine[m++] = (ck_disc){d->gid[i], {d->x[i], d->y[i], d->vx[i], d->vy[i], d->w[i], d->rad[i]}};
        }
        char *buf;
        const int64_t n = h5par_redistribute(mine, m, sizeof *mine, lo, hi, 1, &buf);
        const ck_disc *rec = (const ck_disc *)buf;
        const int64_t off = lo + par_exscan_i64(n); /* rows are ids: this rank's block of the range */
        for (int64_t i = 0; i < n; i++) gcol[i] = rec[i].gid;
        h5par_dataset_write(&ds[0], H5T_NATIVE_INT64, off, n, gcol);
        for (int c = 0; c < 6; c++) {
            for (int64_t i = 0; i < n; i++) col[i] = rec[i].v[c];
            h5par_dataset_write(&ds[c + 1], H5T_NATIVE_DOUBLE, off, n, col);
        }
        free(buf);
    }
    free(mine); free(gcol); free(col);
    rc |= h5par_dataset_close(&ds[0], "1", "global id (row = id)");
    for (int c = 0; c < 6; c++) rc |= h5par_dataset_close(&ds[c + 1], units[c], desc[c]);
    return rc;
}

/* Scratch for one disc's springs, read straight from the neighbour lists
 * (no copy of the whole history). */
typedef struct {
    int64_t *gid;
    double *xi;
} spring_scratch;

static spring_scratch spring_scratch_new(const neighbor_list *nl, int n_owned)
{
    int max_deg = 1;
    for (int i = 0; i < n_owned; i++)
        if (nl->start[i + 1] - nl->start[i] > max_deg) max_deg = nl->start[i + 1] - nl->start[i];
    return (spring_scratch){sc_malloc((size_t)max_deg * sizeof(int64_t)), sc_malloc((size_t)max_deg * sizeof(double))};
}

/* The springs of round r's discs into *rec (grown as needed); returns the count. */
static int round_springs(const simulation *s, const int *first, const int *order, int r, spring_scratch *t,
                         ck_hist **rec, int *cap)
{
    int n = 0;
    for (int k = first[r]; k < first[r + 1]; k++) n += neighbor_live_springs(&s->nl, &s->d, order[k], t->gid, t->xi);
    if (n + 1 > *cap) {
        *cap = n + 1;
        *rec = sc_realloc(*rec, (size_t)*cap * sizeof **rec);
    }
    int m = 0;
    for (int k = first[r]; k < first[r + 1]; k++) {
        const int i = order[k];
        const int c = neighbor_live_springs(&s->nl, &s->d, i, t->gid, t->xi);
        for (int q = 0; q < c; q++) (*rec)[m++] = (ck_hist){s->d.gid[i], t->gid[q], t->xi[q]};
    }
    return m;
}

static int write_history(hid_t g, const simulation *s, int64_t N, int64_t nh_total, int n_rounds, const int *first,
                         const int *order, spring_scratch *t)
{
    h5par_dataset ds[3];
    int rc = h5par_dataset_create(&ds[0], g, "owner", H5T_STD_I64LE, nh_total, 0);
    rc |= h5par_dataset_create(&ds[1], g, "partner", H5T_STD_I64LE, nh_total, 0);
    rc |= h5par_dataset_create(&ds[2], g, "xi", H5T_IEEE_F64LE, nh_total, 0);
    ck_hist *mine = NULL;
    int cap = 0;
    int64_t base = 0, col_cap = 0, *own = NULL, *par = NULL;
    double *xi = NULL;
    for (int r = 0; r < n_rounds; r++) {
        int64_t lo, hi;
        h5par_round_range(r, N, &lo, &hi);
        const int m = round_springs(s, first, order, r, t, &mine, &cap);
        char *buf;
        int64_t off;
        const int64_t n = h5par_redistribute_rows(mine, m, sizeof *mine, lo, hi, 2, &buf, &base, &off);
        const ck_hist *rec = (const ck_hist *)buf;
        if (n + 1 > col_cap) {
            col_cap = n + 1;
            own = sc_realloc(own, (size_t)col_cap * sizeof *own);
            par = sc_realloc(par, (size_t)col_cap * sizeof *par);
            xi = sc_realloc(xi, (size_t)col_cap * sizeof *xi);
        }
        for (int64_t k = 0; k < n; k++) {
            own[k] = rec[k].owner;
            par[k] = rec[k].partner;
            xi[k] = rec[k].xi;
        }
        free(buf);
        h5par_dataset_write(&ds[0], H5T_NATIVE_INT64, off, n, own);
        h5par_dataset_write(&ds[1], H5T_NATIVE_INT64, off, n, par);
        h5par_dataset_write(&ds[2], H5T_NATIVE_DOUBLE, off, n, xi);
    }
    free(mine); free(own); free(par); free(xi);
    rc |= h5par_dataset_close(&ds[0], "1", "global id of the flowing disc holding the spring (sorted)");
    rc |= h5par_dataset_close(&ds[1], "1", "global id of the partner (sorted within an owner)");
    rc |= h5par_dataset_close(&ds[2], "d", "tangential spring xi of the contact, seen from the owner");
    return rc;
}

static const char *const EQ_NAMES[EQUIL_N_Q] = {"H", "phi", "P"};

/* run.equilibrate: the counters and the samples the next tests need (rank 0 writes the rows). */
static int write_equilibrate(hid_t f, const equilibrator *e, int root)
{
    static const char *units[EQUIL_N_Q] = {"d", "1", "P_ext"};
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
    for (int q = 0; q < EQUIL_N_Q; q++) {
        equil_copy_rows(e, q, v);
        rc |= h5par_write(g, EQ_NAMES[q], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m, 0, 0, root ? m : 0, v, units[q],
                          "run.equilibrate: the samples of the last window (at most), oldest first");
    }
    free(v);
    H5Gclose(g);
    return rc;
}

int checkpoint_write(simulation *s, const char *dir, int64_t n_rows, const snapshot_catalog *cat,
                     double *bytes)
{
    const int root = par_rank() == 0;
    const walls *wl = &s->wl;
    const int64_t N = s->cfg.n_discs;
    const disc_arrays *d = &s->d;
    const int n_rounds = h5par_n_rounds(N);
    int *first, *order;
    h5par_bucket_by_round(d->gid, d->n_owned, N, &first, &order);
    spring_scratch sp = spring_scratch_new(&s->nl, d->n_owned);
    int64_t nh_total = 0;
    for (int i = 0; i < d->n_owned; i++) nh_total += neighbor_live_springs(&s->nl, d, i, sp.gid, sp.xi);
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
        h5_attr_string(f, "schema", CHECKPOINT_SCHEMA);
        h5_attr_int(f, "schema_version", CHECKPOINT_SCHEMA_VERSION);
        h5_attr_string(f, "code_version", SHEARCELL_VERSION);
        h5_attr_string(f, "code_revision", shearcell_revision());
        h5_attr_string(f, "config", ini);
        free(ini);
        h5_attr_int(f, "step", (long long)s->step);
        h5_attr_double(f, "time", t);
        h5_attr_double(f, "strain", shear_abs_strain(&s->sched, t));
        h5_attr_int(f, "n_samples", (long long)n_rows);
        h5_attr_int(f, "n_discs", (long long)N);
        h5_attr_int(f, "n_history", (long long)nh_total);
        h5_attr_int(f, "n_ranks", par_size());
        hid_t g = h5par_group(f, "discs");
        rc |= write_discs(g, d, N, n_rounds, first, order);
        H5Gclose(g);
        g = h5par_group(f, "history");
        rc |= write_history(g, s, N, nh_total, n_rounds, first, order, &sp);
        H5Gclose(g);
        g = h5par_group(f, "walls");
        const int64_t r2 = root ? 2 : 0;
        double dv[4][2] = {{wl->y[0], wl->y[1]}, {wl->X[0], wl->X[1]}, {wl->vx[0], wl->vx[1]}, {wl->vy[0], wl->vy[1]}};
        rc |= h5par_write(g, "y", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, 0, 0, r2, dv[0], "d", "reference line (bottom, top)");
        rc |= h5par_write(g, "X", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, 0, 0, r2, dv[1], "d", "cumulative x displacement (bottom, top)");
        rc |= h5par_write(g, "vx", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, 0, 0, r2, dv[2], "d P_ext/eta_f", "x velocity during the last step");
        rc |= h5par_write(g, "vy", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, 0, 0, r2, dv[3], "d P_ext/eta_f", "y velocity during the last step");
        static const char *wn[2] = {"diameter_bottom", "diameter_top"};
        for (int w = 0; w < 2; w++) {
            double *dd = sc_malloc((size_t)wl->n[w] * sizeof *dd);
            for (int k = 0; k < wl->n[w]; k++) dd[k] = 2.0 * wl->rad[w][k];
            rc |= h5par_write(g, wn[w], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, wl->n[w], 0, 0, root ? wl->n[w] : 0,
                              dd, "d", "wall disc diameters in x order from x = 0");
            free(dd);
        }
        H5Gclose(g);
        g = h5par_group(f, "snapshots");
        h5_attr_int(g, "n_total", (long long)cat->n_total);
        const int64_t rn = root ? cat->n : 0;
        rc |= h5par_write(g, "index", H5T_STD_I64LE, H5T_NATIVE_INT64, cat->n, 0, 0, rn, cat->index, "1",
                          "snapshot file numbers written so far");
        rc |= h5par_write(g, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, cat->n, 0, 0, rn, cat->time,
                          "eta_f/P_ext", "their times");
        rc |= h5par_write(g, "n_contacts", H5T_STD_I64LE, H5T_NATIVE_INT64, cat->n, 0, 0, rn, cat->n_contacts,
                          "1", "their contact counts (-1: no contacts written)");
        H5Gclose(g);
        if (s->eq) rc |= write_equilibrate(f, s->eq, root);
        rc |= h5par_close_commit(f, tmp, path, 1);
    }
    free(first);
    free(order);
    free(sp.gid);
    free(sp.xi);
    *bytes = (double)N * 56 + (double)nh_total * 24;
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

/* Rows [lo, lo + n) of an open 1-D dataset into buf; < 0 on a read error. */
static herr_t read_rows(hid_t ds, hid_t mem_type, int64_t lo, int64_t n, void *buf)
{
    hid_t fs = H5Dget_space(ds);
    hsize_t start = (hsize_t)lo, count = (hsize_t)n;
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, NULL, &count, NULL);
    hid_t ms = H5Screate_simple(1, &count, NULL);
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

/* Reads a 1-D dataset of exactly `rows` 8-byte elements of the expected
 * class in rounds of H5PAR_ROUND_ROWS, handing each to visit (may be NULL),
 * and checks its finiteness (floats) and checksum, in the order a whole
 * read would find the faults.  0, or -1 after fail(). */
static int scan_1d(reader *r, hid_t f, const char *name, int is_float, int64_t rows, chunk_fn visit, void *ctx)
{
    if (r->failed) return -1;
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    if (ds < 0) {
        fail(r, "dataset '%s' is missing", name);
        return -1;
    }
    hid_t t = H5Dget_type(ds), sp = H5Dget_space(ds);
    hsize_t dims[2] = {0, 0};
    int nd = H5Sget_simple_extent_ndims(sp);
    if (nd == 1) H5Sget_simple_extent_dims(sp, dims, NULL);
    int ok_type = H5Tget_class(t) == (is_float ? H5T_FLOAT : H5T_INTEGER) && H5Tget_size(t) == 8;
    H5Tclose(t);
    H5Sclose(sp);
    if (nd != 1 || (int64_t)dims[0] != rows || !ok_type) {
        H5Dclose(ds);
        fail(r, "dataset '%s' has shape/type %s%lld, expected (%lld,) of 8-byte %s", name,
             nd == 1 ? "" : "of rank != 1, ", (long long)dims[0], (long long)rows, is_float ? "floats" : "integers");
        return -1;
    }
    long long want = 0;
    hid_t a = H5Aopen(ds, "checksum", H5P_DEFAULT);
    int bad_sum = a < 0 || H5Aread(a, H5T_NATIVE_LLONG, &want) < 0;
    if (a >= 0) H5Aclose(a);
    void *buf = sc_malloc((size_t)(round_rows(0, rows) + 1) * 8);
    int64_t sum = 0, non_finite = -1;
    int unreadable = 0;
    for (int64_t lo = 0; lo < rows; lo += H5PAR_ROUND_ROWS) {
        const int64_t n = round_rows(lo, rows);
        if (read_rows(ds, is_float ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64, lo, n, buf) < 0) {
            unreadable = 1;
            break;
        }
        for (int64_t i = 0; is_float && non_finite < 0 && i < n; i++)
            if (!isfinite(((double *)buf)[i])) non_finite = lo + i;
        sum += h5_checksum(buf, 8, lo, n);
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

/* The first row whose gid is not the row number, or whose radius is not positive. */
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

static void check_radius(void *ctx, int64_t first, int64_t n, const void *data)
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
        if (read_rows(ds_o, H5T_NATIVE_INT64, lo, n, own) < 0 || read_rows(ds_p, H5T_NATIVE_INT64, lo, n, par) < 0) {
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
    char *schema = read_attr_string(&r, f, "schema");
    long long version = -1, v;
    read_attr_int(&r, f, "schema_version", &version);
    if (!r.failed && strcmp(schema, CHECKPOINT_SCHEMA))
        fail(&r, "schema is '%s', expected '%s'", schema, CHECKPOINT_SCHEMA);
    if (!r.failed && version != CHECKPOINT_SCHEMA_VERSION)
        fail(&r, "schema_version is %lld; this shearcell reads version %d only", version,
             CHECKPOINT_SCHEMA_VERSION);
    free(schema);
    cd->config_ini = read_attr_string(&r, f, "config");
    cd->code_revision = read_attr_string(&r, f, "code_revision");
    read_attr_double(&r, f, "strain", &cd->strain);
    if (!read_attr_int(&r, f, "step", &v)) cd->step = v;
    if (!read_attr_int(&r, f, "n_samples", &v)) cd->n_rows = v;
    if (!read_attr_int(&r, f, "n_discs", &v)) cd->n_discs = v;
    if (!read_attr_int(&r, f, "n_history", &v)) cd->n_hist = v;
    if (!r.failed && (cd->n_discs < 2 || cd->n_hist < 0 || cd->step < 1 || cd->n_rows < 1))
        fail(&r, "implausible counts (n_discs %lld, n_history %lld, step %lld, n_samples %lld)",
             (long long)cd->n_discs, (long long)cd->n_hist, (long long)cd->step, (long long)cd->n_rows);
    /* every dataset is read in rounds and checked here; the discs and
     * springs are read again by checkpoint_restore, which keeps its rank's */
    const int64_t N = cd->n_discs;
    first_bad bad_gid = {-1, 0, 0}, bad_rad = {-1, 0, 0};
    scan_1d(&r, f, "/discs/gid", 0, N, check_gid, &bad_gid);
    char name[32];
    for (int c = 0; c < 6; c++) {
        snprintf(name, sizeof name, "/discs/%s", disc_names[c]);
        scan_1d(&r, f, name, 1, N, c == 5 ? check_radius : NULL, &bad_rad);
    }
    if (!r.failed && bad_gid.row >= 0 && (bad_rad.row < 0 || bad_gid.row <= bad_rad.row))
        fail(&r, "/discs/gid[%lld] = %lld, expected the row number", (long long)bad_gid.row, (long long)bad_gid.gid);
    else if (!r.failed && bad_rad.row >= 0)
        fail(&r, "/discs/radius[%lld] = %g is not positive", (long long)bad_rad.row, bad_rad.rad);
    double *wy = read_1d(&r, f, "/walls/y", 1, 2), *wX = read_1d(&r, f, "/walls/X", 1, 2);
    double *wvx = read_1d(&r, f, "/walls/vx", 1, 2), *wvy = read_1d(&r, f, "/walls/vy", 1, 2);
    if (!r.failed)
        for (int w = 0; w < 2; w++) {
            cd->wall_y[w] = wy[w]; cd->wall_X[w] = wX[w];
            cd->wall_vx[w] = wvx[w]; cd->wall_vy[w] = wvy[w];
        }
    free(wy); free(wX); free(wvx); free(wvy);
    static const char *wn[2] = {"/walls/diameter_bottom", "/walls/diameter_top"};
    for (int w = 0; w < 2 && !r.failed; w++) {
        int64_t dim = dataset_length_1d(f, wn[w]);
        if (dim < 2 || dim > (int64_t)1 << 30) {
            fail(&r, "dataset '%s' is missing or has an implausible size", wn[w]);
            break;
        }
        cd->n_wall[w] = (int)dim;
        cd->wall_diam[w] = read_1d(&r, f, wn[w], 1, dim);
        for (int k = 0; !r.failed && k < cd->n_wall[w]; k++)
            if (!(cd->wall_diam[w][k] > 0)) fail(&r, "%s[%d] is not positive", wn[w], k);
    }
    scan_1d(&r, f, "/history/owner", 0, cd->n_hist, NULL, NULL);
    scan_1d(&r, f, "/history/partner", 0, cd->n_hist, NULL, NULL);
    scan_1d(&r, f, "/history/xi", 1, cd->n_hist, NULL, NULL);
    check_history_rows(&r, f, N, N + cd->n_wall[0] + cd->n_wall[1], cd->n_hist);
    if (!r.failed) {
        hid_t g = H5Gopen2(f, "/snapshots", H5P_DEFAULT);
        long long nt = 0;
        if (g < 0) fail(&r, "group /snapshots is missing");
        else {
            read_attr_int(&r, g, "n_total", &nt);
            H5Gclose(g);
        }
        int64_t dim = r.failed ? 0 : dataset_length_1d(f, "/snapshots/index");
        if (dim < 0) {
            fail(&r, "dataset '/snapshots/index' is missing");
            dim = 0;
        }
        cd->cat.index = read_1d(&r, f, "/snapshots/index", 0, (int64_t)dim);
        cd->cat.time = read_1d(&r, f, "/snapshots/time", 1, (int64_t)dim);
        cd->cat.n_contacts = read_1d(&r, f, "/snapshots/n_contacts", 0, (int64_t)dim);
        cd->cat.n = cd->cat.cap = (int)dim;
        cd->cat.n_total = nt;
    }
    if (!r.failed && H5Lexists(f, "/equilibrate", H5P_DEFAULT) > 0) {
        hid_t g = H5Gopen2(f, "/equilibrate", H5P_DEFAULT);
        long long a[6] = {0, 0, 0, 0, 0, 0};
        static const char *an[6] = {"window", "n_seen", "decided", "equilibrated", "n_tests", "window_start"};
        for (int k = 0; k < 6; k++) read_attr_int(&r, g, an[k], &a[k]);
        H5Gclose(g);
        cd->eq_present = 1;
        cd->eq_window = a[0];
        cd->eq_n_seen = a[1];
        cd->eq_decided = (int)a[2];
        cd->eq_equilibrated = (int)a[3];
        cd->eq_n_tests = (int)a[4];
        cd->eq_window_start = a[5];
        cd->eq_n_rows = dataset_length_1d(f, "/equilibrate/H");
        if (!r.failed && (cd->eq_n_rows < 1 || cd->eq_window < 1 || cd->eq_n_seen != cd->n_rows))
            fail(&r, "/equilibrate is inconsistent (%lld rows, window %lld, %lld samples seen; the time series "
                     "has %lld)", (long long)cd->eq_n_rows, (long long)cd->eq_window, (long long)cd->eq_n_seen,
                 (long long)cd->n_rows);
        char name[40];
        for (int q = 0; q < EQUIL_N_Q; q++) {
            snprintf(name, sizeof name, "/equilibrate/%s", EQ_NAMES[q]);
            cd->eq_rows[q] = read_1d(&r, f, name, 1, cd->eq_n_rows);
        }
    }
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
static void reread_rows(hid_t f, const char *name, hid_t mem_type, int64_t lo, int64_t n, void *buf)
{
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    herr_t e = ds < 0 ? -1 : read_rows(ds, mem_type, lo, n, buf);
    if (ds >= 0) H5Dclose(ds);
    SC_CHECK(e >= 0, "checkpoint: rereading rows %lld.. of %s failed", (long long)lo, name);
}

/* Every rank reads the discs in rounds and keeps those of its strip, in id
 * order (as the scene's), with their exact (unwrapped) state. */
static void restore_discs(simulation *s, const checkpoint_data *cd)
{
    disc_arrays *d = &s->d;
    double *v[6];
    for (int c = 0; c < 6; c++) v[c] = sc_malloc((size_t)round_rows(0, cd->n_discs) * sizeof(double));
    char name[32];
    for (int64_t lo = 0; lo < cd->n_discs; lo += H5PAR_ROUND_ROWS) {
        const int64_t n = round_rows(lo, cd->n_discs);
        for (int c = 0; c < 6; c++) {
            snprintf(name, sizeof name, "/discs/%s", disc_names[c]);
            reread_rows(cd->file, name, H5T_NATIVE_DOUBLE, lo, n, v[c]);
        }
        for (int64_t i = 0; i < n; i++) {
            int k = sim_add_disc(s, lo + i, v[0][i], v[1][i], v[5][i]);
            if (k < 0) continue;
            d->x[k] = v[0][i];
            d->vx[k] = v[2][i];
            d->vy[k] = v[3][i];
            d->w[k] = v[4][i];
        }
    }
    for (int c = 0; c < 6; c++) free(v[c]);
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
            reread_rows(cd->file, "/history/owner", H5T_NATIVE_INT64, lo, n, own);
            if (pass) {
                reread_rows(cd->file, "/history/partner", H5T_NATIVE_INT64, lo, n, par);
                reread_rows(cd->file, "/history/xi", H5T_NATIVE_DOUBLE, lo, n, xi);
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
