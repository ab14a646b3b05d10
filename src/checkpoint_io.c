/* checkpoint_io.c: checkpoint writer, validating reader and restore. */
#include "checkpoint_io.h"

#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"
#include "h5_par.h"
#include "parallel.h"
#include "timeseries_io.h"

typedef struct {
    int64_t gid;
    double x, y, vx, vy, w, rad;
} ck_disc;

typedef struct {
    int64_t owner, partner;
    double xi;
} ck_hist;

int checkpoint_write(simulation *s, const char *dir, int64_t n_rows, const snapshot_catalog *cat,
                     double *bytes)
{
    const int root = par_rank() == 0;
    const walls *wl = &s->wl;
    const int64_t N = s->cfg.n_discs;
    const disc_arrays *d = &s->d;

    ck_disc *mine = sc_malloc((size_t)(d->n_owned + 1) * sizeof *mine);
    for (int i = 0; i < d->n_owned; i++)
        mine[i] = (ck_disc){d->gid[i], d->x[i], d->y[i], d->vx[i], d->vy[i], d->w[i], d->rad[i]};
    char *buf;
    int64_t n = h5par_redistribute(mine, d->n_owned, sizeof *mine, N, 1, &buf);
    free(mine);
    const ck_disc *rec = (const ck_disc *)buf;
    const int64_t off = par_exscan_i64(n);

    contact_history h;
    history_init(&h);
    neighbor_extract_history(&s->nl, d, &h);
    int n_h = h.start[h.n_discs];
    ck_hist *hm = sc_malloc((size_t)(n_h + 1) * sizeof *hm);
    for (int i = 0; i < h.n_discs; i++)
        for (int k = h.start[i]; k < h.start[i + 1]; k++) hm[k] = (ck_hist){d->gid[i], h.gid[k], h.xi[k]};
    history_free(&h);
    char *hbuf;
    int64_t nh = h5par_redistribute(hm, n_h, sizeof *hm, N, 2, &hbuf);
    free(hm);
    const ck_hist *hr = (const ck_hist *)hbuf;
    const int64_t hoff = par_exscan_i64(nh);
    int64_t nh_total = nh;
    par_sum_i64(&nh_total, 1);

    /* columns */
    int64_t *gid = sc_malloc((size_t)(n + 1) * sizeof *gid);
    double *col[6];
    for (int c = 0; c < 6; c++) col[c] = sc_malloc((size_t)(n + 1) * sizeof(double));
    for (int64_t i = 0; i < n; i++) {
        gid[i] = rec[i].gid;
        col[0][i] = rec[i].x; col[1][i] = rec[i].y; col[2][i] = rec[i].vx;
        col[3][i] = rec[i].vy; col[4][i] = rec[i].w; col[5][i] = rec[i].rad;
    }
    int64_t *hown = sc_malloc((size_t)(nh + 1) * sizeof *hown), *hpar = sc_malloc((size_t)(nh + 1) * sizeof *hpar);
    double *hxi = sc_malloc((size_t)(nh + 1) * sizeof *hxi);
    for (int64_t k = 0; k < nh; k++) {
        hown[k] = hr[k].owner;
        hpar[k] = hr[k].partner;
        hxi[k] = hr[k].xi;
    }
    free(buf);
    free(hbuf);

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
        static const char *names[6] = {"x", "y", "vx", "vy", "w", "radius"};
        static const char *units[6] = {"d", "d", "d P_ext/eta_f", "d P_ext/eta_f", "P_ext/eta_f", "d"};
        static const char *desc[6] = {"centre x, unwrapped (as in memory; wrap with L_x for display)",
                                      "centre y", "velocity x during the last step",
                                      "velocity y during the last step",
                                      "angular velocity during the last step (counter-clockwise)",
                                      "radius a_i"};
        rc |= h5par_write(g, "gid", H5T_STD_I64LE, H5T_NATIVE_INT64, N, 0, off, n, gid, "1",
                          "global id (row = id)");
        for (int c = 0; c < 6; c++)
            rc |= h5par_write(g, names[c], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, N, 0, off, n, col[c],
                              units[c], desc[c]);
        H5Gclose(g);
        g = h5par_group(f, "history");
        rc |= h5par_write(g, "owner", H5T_STD_I64LE, H5T_NATIVE_INT64, nh_total, 0, hoff, nh, hown, "1",
                          "global id of the flowing disc holding the spring (sorted)");
        rc |= h5par_write(g, "partner", H5T_STD_I64LE, H5T_NATIVE_INT64, nh_total, 0, hoff, nh, hpar, "1",
                          "global id of the partner (sorted within an owner)");
        rc |= h5par_write(g, "xi", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, nh_total, 0, hoff, nh, hxi, "d",
                          "tangential spring xi of the contact, seen from the owner");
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
        rc |= h5par_close_commit(f, tmp, path, 1);
    }
    free(gid);
    for (int c = 0; c < 6; c++) free(col[c]);
    free(hown); free(hpar); free(hxi);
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

/* Reads a 1-D dataset of exactly `rows` elements of the expected class,
 * checks its checksum (and finiteness for floats). */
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

static void *read_1d(reader *r, hid_t f, const char *name, int is_float, int64_t rows)
{
    if (r->failed) return NULL;
    hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    if (ds < 0) {
        fail(r, "dataset '%s' is missing", name);
        return NULL;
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
        return NULL;
    }
    void *data = sc_malloc((size_t)(rows + 1) * 8);
    long long want = 0;
    hid_t a = H5Aopen(ds, "checksum", H5P_DEFAULT);
    int bad_sum = a < 0 || H5Aread(a, H5T_NATIVE_LLONG, &want) < 0;
    if (a >= 0) H5Aclose(a);
    herr_t e = rows > 0 ? H5Dread(ds, is_float ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64, H5S_ALL, H5S_ALL,
                                  H5P_DEFAULT, data) : 0;
    H5Dclose(ds);
    if (e < 0) {
        free(data);
        fail(r, "dataset '%s' cannot be read (truncated or corrupt file)", name);
        return NULL;
    }
    if (is_float)
        for (int64_t i = 0; i < rows; i++)
            if (!isfinite(((double *)data)[i])) {
                free(data);
                fail(r, "dataset '%s' holds a non-finite value at row %lld", name, (long long)i);
                return NULL;
            }
    if (bad_sum || h5_checksum(data, 8, 0, rows) != (int64_t)want) {
        free(data);
        fail(r, "dataset '%s' fails its checksum (corrupt file)", name);
        return NULL;
    }
    return data;
}

int checkpoint_read(const char *path, checkpoint_data *cd, char *msg, size_t msg_len)
{
    memset(cd, 0, sizeof *cd);
    reader r = {.path = path, .msg = msg, .len = msg_len};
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
    if (!read_attr_int(&r, f, "step", &v)) cd->step = v;
    if (!read_attr_int(&r, f, "n_samples", &v)) cd->n_rows = v;
    if (!read_attr_int(&r, f, "n_discs", &v)) cd->n_discs = v;
    if (!read_attr_int(&r, f, "n_history", &v)) cd->n_hist = v;
    if (!r.failed && (cd->n_discs < 2 || cd->n_hist < 0 || cd->step < 1 || cd->n_rows < 1))
        fail(&r, "implausible counts (n_discs %lld, n_history %lld, step %lld, n_samples %lld)",
             (long long)cd->n_discs, (long long)cd->n_hist, (long long)cd->step, (long long)cd->n_rows);
    const int64_t N = cd->n_discs;
    int64_t *gid = read_1d(&r, f, "/discs/gid", 0, N);
    cd->x = read_1d(&r, f, "/discs/x", 1, N);
    cd->y = read_1d(&r, f, "/discs/y", 1, N);
    cd->vx = read_1d(&r, f, "/discs/vx", 1, N);
    cd->vy = read_1d(&r, f, "/discs/vy", 1, N);
    cd->w = read_1d(&r, f, "/discs/w", 1, N);
    cd->rad = read_1d(&r, f, "/discs/radius", 1, N);
    for (int64_t i = 0; !r.failed && i < N; i++) {
        if (gid[i] != i) fail(&r, "/discs/gid[%lld] = %lld, expected the row number", (long long)i, (long long)gid[i]);
        else if (!(cd->rad[i] > 0)) fail(&r, "/discs/radius[%lld] = %g is not positive", (long long)i, cd->rad[i]);
    }
    free(gid);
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
    cd->h_owner = read_1d(&r, f, "/history/owner", 0, cd->n_hist);
    cd->h_partner = read_1d(&r, f, "/history/partner", 0, cd->n_hist);
    cd->h_xi = read_1d(&r, f, "/history/xi", 1, cd->n_hist);
    const int64_t n_all = N + cd->n_wall[0] + cd->n_wall[1];
    for (int64_t k = 0; !r.failed && k < cd->n_hist; k++) {
        int64_t o = cd->h_owner[k], p = cd->h_partner[k];
        int sorted = k == 0 || cd->h_owner[k - 1] < o || (cd->h_owner[k - 1] == o && cd->h_partner[k - 1] < p);
        if (o < 0 || o >= N || p < 0 || p >= n_all || p == o || !sorted)
            fail(&r, "/history row %lld (owner %lld, partner %lld) is out of range or out of order",
                 (long long)k, (long long)o, (long long)p);
    }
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
    if (H5Fclose(f) < 0) fail(&r, "cannot close it");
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
    else return 0;
    return 1;
}

void checkpoint_data_free(checkpoint_data *cd)
{
    free(cd->config_ini);
    free(cd->x); free(cd->y); free(cd->vx); free(cd->vy); free(cd->w); free(cd->rad);
    free(cd->h_owner); free(cd->h_partner); free(cd->h_xi);
    free(cd->wall_diam[0]); free(cd->wall_diam[1]);
    snapshot_catalog_free(&cd->cat);
    memset(cd, 0, sizeof *cd);
}

void checkpoint_restore(simulation *s, const sc_config *c, const checkpoint_data *cd)
{
    const int64_t N = cd->n_discs;
    double *diam = sc_malloc((size_t)N * sizeof *diam);
    for (int64_t i = 0; i < N; i++) diam[i] = 2.0 * cd->rad[i];
    /* places every disc on the rank owning its wrapped x; then the exact
     * (unwrapped) state is copied over */
    sim_setup_direct(s, c, N, cd->x, cd->y, diam, cd->wall_diam[0], cd->n_wall[0], cd->wall_diam[1],
                     cd->n_wall[1], cd->wall_y[0], cd->wall_y[1]);
    free(diam);
    disc_arrays *d = &s->d;
    int64_t *hstart = sc_calloc((size_t)N + 1, sizeof *hstart);
    for (int64_t k = 0; k < cd->n_hist; k++) hstart[cd->h_owner[k] + 1]++;
    for (int64_t i = 0; i < N; i++) hstart[i + 1] += hstart[i];
    int n_entries = 0;
    for (int i = 0; i < d->n_owned; i++) {
        int64_t g = d->gid[i];
        d->x[i] = cd->x[g];
        d->y[i] = cd->y[g];
        d->vx[i] = cd->vx[g];
        d->vy[i] = cd->vy[g];
        d->w[i] = cd->w[g];
        d->rad[i] = cd->rad[g];
        n_entries += (int)(hstart[g + 1] - hstart[g]);
    }
    history_reserve(&s->hist, d->n_owned, n_entries);
    s->hist.n_discs = d->n_owned;
    int m = 0;
    for (int i = 0; i < d->n_owned; i++) {
        int64_t g = d->gid[i];
        s->hist.start[i] = m;
        for (int64_t k = hstart[g]; k < hstart[g + 1]; k++) {
            s->hist.gid[m] = cd->h_partner[k];
            s->hist.xi[m] = cd->h_xi[k];
            m++;
        }
    }
    s->hist.start[d->n_owned] = m;
    free(hstart);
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
