/* snapshot_io.c: parallel HDF5 snapshots and their XDMF sidecar. */
#include "snapshot_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"
#include "h5_par.h"
#include "parallel.h"
#include "h5_schema.h"

/* Rows are DISC_DATASETS' disc_row and CONTACT_DATASETS' contact_row (h5_schema.h). */

void snapshot_catalog_free(snapshot_catalog *c)
{
    free(c->index);
    free(c->time);
    free(c->n_contacts);
    memset(c, 0, sizeof *c);
}

void snapshot_catalog_add(snapshot_catalog *c, int64_t index, double time, int64_t n_contacts)
{
    if (c->n == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 64;
        c->index = sc_realloc(c->index, (size_t)c->cap * sizeof *c->index);
        c->time = sc_realloc(c->time, (size_t)c->cap * sizeof *c->time);
        c->n_contacts = sc_realloc(c->n_contacts, (size_t)c->cap * sizeof *c->n_contacts);
    }
    c->index[c->n] = index;
    c->time[c->n] = time;
    c->n_contacts[c->n] = n_contacts;
    c->n++;
}

/* Contacts of owned disc i with partners of higher id (walls last), evaluated
 * at the current positions with the stored springs, into out (room for i's
 * list entries); returns their count. */
static int disc_contacts(const simulation *s, int i, contact_row *out)
{
    const disc_arrays *d = &s->d;
    const neighbor_list *nl = &s->nl;
    int n = 0;
    for (int k = nl->start[i]; k < nl->start[i + 1]; k++) {
        int j = nl->idx[k];
        if (d->gid[j] <= d->gid[i]) continue;
        double dx = periodic_dx(d->x[j] - d->x[i], s->length_x), dy = d->y[j] - d->y[i];
        double rs = d->rad[i] + d->rad[j], r2 = dx * dx + dy * dy;
        if (r2 >= rs * rs) continue;
        const contact_state c = contact_stored_state(&s->cp, rs - sqrt(r2), nl->xi ? &nl->xi[k] : NULL);
        out[n++] = (contact_row){.pairs = {d->gid[i], d->gid[j]}, .normal_force = {c.fn}, .tangential_force = {c.ft},
                                 .sliding = {c.sliding}};
    }
    return n;
}

/* Rows go to the file in rounds of H5PAR_ROUND_ROWS ids (h5_par.h): each
 * round redistributes the records of one id range and writes one hyperslab
 * of every dataset, so a snapshot holds one round's records, not all the
 * rank's.  Round r's owned discs: order[first[r] .. first[r + 1]). */
typedef struct {
    const simulation *s;
    int64_t n_total;
    int n_rounds;
    int *first, *order;
    int64_t max_records;     /* room for one round's disc records, whatever the ids */
    contact_row *scratch; /* one disc's contacts */
} snapshot_rounds;

/* The records of round [lo, hi): its owned discs, and rank 0 adds the wall
 * discs in the range.  Returns the count (<= hi - lo for consistent ids). */
static int64_t round_discs(const snapshot_rounds *sr, int r, int64_t lo, int64_t hi, disc_row *out)
{
    const simulation *s = sr->s;
    const walls *wl = &s->wl;
    int64_t m = 0;
    for (int q = sr->first[r]; q < sr->first[r + 1]; q++) {
        const int i = sr->order[q];
        out[m++] = (disc_row){.gid = {s->d.gid[i]}, .position = {periodic_wrap(s->d.x[i], s->length_x), s->d.y[i]},
                              .velocity = {s->d.vx[i], s->d.vy[i]}, .angular_velocity = {s->d.w[i]},
                              .diameter = {2.0 * s->d.rad[i]}, .wall = {0}};
    }
    if (par_rank() == 0)
        for (int w = 0; w < 2; w++)
            for (int64_t g = lo > wl->gid0[w] ? lo : wl->gid0[w]; g < hi && g < wl->gid0[w] + wl->n[w]; g++) {
                const int k = (int)(g - wl->gid0[w]);
                out[m++] = (disc_row){.gid = {g}, .position = {walls_disc_x(wl, w, k), wl->y[w]},
                                      .velocity = {wl->vx[w], wl->vy[w]}, .angular_velocity = {0.0},
                                      .diameter = {2.0 * wl->rad[w][k]}, .wall = {w + 1}};
            }
    return m;
}

/* Collective: whether the ids of all records are exactly 0..n_total-1 (each
 * once), found as a whole gather would (each round's ids, redistributed and
 * sorted, must be the range); *gathered gets the record count. */
static int ids_consistent(const snapshot_rounds *sr, int64_t *gathered)
{
    disc_row *rec = sc_malloc((size_t)(sr->max_records + 1) * sizeof *rec);
    int64_t *ids = sc_malloc((size_t)(sr->max_records + 1) * sizeof *ids);
    int64_t v[2] = {0, 0}; /* inconsistent rounds, records */
    for (int r = 0; r < sr->n_rounds; r++) {
        int64_t lo, hi;
        h5par_round_range(r, sr->n_total, &lo, &hi);
        const int64_t m = round_discs(sr, r, lo, hi, rec);
        for (int64_t k = 0; k < m; k++) ids[k] = rec[k].gid[0];
        char *buf;
        const int64_t n = h5par_redistribute(ids, m, sizeof *ids, lo, hi, 1, &buf);
        const int64_t *got = (const int64_t *)buf, off = lo + par_exscan_i64(n);
        int ok = 1;
        for (int64_t k = 0; k < n; k++) ok &= got[k] == off + k;
        free(buf);
        v[0] += !ok;
        v[1] += n;
    }
    free(rec);
    free(ids);
    par_sum_i64(v, 2);
    *gathered = v[1];
    return v[0] == 0 && v[1] == sr->n_total;
}

static int64_t fill_discs(void *ctx, int r, int64_t lo, int64_t hi, void **records, int64_t *cap)
{
    const snapshot_rounds *sr = ctx;
    return round_discs(sr, r, lo, hi, h5par_reserve(records, cap, sr->max_records, sizeof(disc_row)));
}

/* Owned discs whose contacts are written: those the lists cover (a fault
 * dump may come before the lists hold every owned disc). */
static int listed(const simulation *s, int i) { return i < s->nl.n_owned; }

static int64_t fill_contacts(void *ctx, int r, int64_t lo, int64_t hi, void **records, int64_t *cap)
{
    (void)lo, (void)hi;
    const snapshot_rounds *sr = ctx;
    int64_t m = 0;
    for (int q = sr->first[r]; q < sr->first[r + 1]; q++) {
        if (!listed(sr->s, sr->order[q])) continue;
        const int c = disc_contacts(sr->s, sr->order[q], sr->scratch); /* each disc's contacts once */
        contact_row *rec = h5par_reserve(records, cap, m + c, sizeof *rec);
        memcpy(rec + m, sr->scratch, (size_t)c * sizeof *rec);
        m += c;
    }
    return m;
}

static void snapshot_path(char *out, size_t n, const char *dir, int64_t index, const char *suffix)
{
    snprintf(out, n, "%s/snapshot_%06lld.h5%s", dir, (long long)index, suffix);
}

/* Collective: writes the snapshot file `path` (under the name `tmp` until
 * complete).  note != NULL: a fault dump, whose state may be broken, so an
 * inconsistent gather is an error (returned) instead of an abort, and the
 * note is stored in the root attribute `fault`.  *n_contacts gets the
 * contact count (-1: none written). */
static int write_snapshot_file(simulation *s, const char *path, const char *tmp, int64_t index,
                               const char *note, double *bytes, int64_t *n_contacts)
{
    const shear_schedule *sc = &s->sched;
    const walls *wl = &s->wl;
    const int64_t N = s->cfg.n_discs, n_wall = wl->n[0] + wl->n[1], n_total = N + n_wall;
    const double t = (double)s->step * sc->dt;
    walls_update_images(wl, &s->d); /* idempotent: the next step does the same */

    const int root = par_rank() == 0;
    snapshot_rounds sr = {.s = s, .n_total = n_total, .n_rounds = h5par_n_rounds(n_total)};
    h5par_bucket_by_round(s->d.gid, s->d.n_owned, n_total, &sr.first, &sr.order);
    int max_owned = 0; /* in one round: the range's size unless ids repeat (a broken state) */
    for (int r = 0; r < sr.n_rounds; r++)
        if (sr.first[r + 1] - sr.first[r] > max_owned) max_owned = sr.first[r + 1] - sr.first[r];
    sr.max_records = max_owned + H5PAR_ROUND_ROWS; /* and the walls in the range */
    int64_t gathered;
    if (!ids_consistent(&sr, &gathered)) {
        free(sr.first);
        free(sr.order);
        if (note) {
            if (root)
                fprintf(stderr, "shearcell: fault snapshot skipped: %lld of %lld discs gathered, ids not contiguous\n",
                        (long long)gathered, (long long)n_total);
            *bytes = 0;
            *n_contacts = -1;
            return EXIT_RUNTIME;
        }
        SC_CHECK(0, "snapshot: %lld of %lld discs gathered, ids not contiguous", (long long)gathered,
                 (long long)n_total);
    }
    int64_t nc_total = -1;
    if (s->cfg.contacts) {
        int max_deg = 1;
        for (int i = 0; i < s->d.n_owned && listed(s, i); i++)
            if (s->nl.start[i + 1] - s->nl.start[i] > max_deg) max_deg = s->nl.start[i + 1] - s->nl.start[i];
        sr.scratch = sc_malloc((size_t)max_deg * sizeof *sr.scratch);
        nc_total = 0;
        for (int i = 0; i < s->d.n_owned && listed(s, i); i++) nc_total += disc_contacts(s, i, sr.scratch);
        par_sum_i64(&nc_total, 1);
    }

    hid_t f = h5par_create(tmp);
    int rc = 0;
    if (f < 0) {
        if (root) fprintf(stderr, "shearcell: cannot create snapshot %s\n", tmp);
        rc = -1;
    } else {
        char *ini = config_to_ini(&s->cfg);
        h5_write_provenance(f, H5_SNAPSHOT, ini);
        free(ini);
        h5_attr_int(f, "index", (long long)index);
        h5_attr_double(f, "time", t);
        h5_attr_int(f, "step", (long long)s->step);
        h5_attr_double(f, "strain", shear_abs_strain(sc, t));
        h5_attr_double(f, "gamma", shear_strain(sc, t));
        h5_attr_double(f, "gdot", shear_rate(sc, t));
        h5_attr_double(f, "phase", sc->mode == SHEAR_OSCILLATORY ? fmod(sc->omega * t, 2.0 * M_PI) : 0.0);
        h5_attr_double(f, "length_x", s->length_x);
        h5_attr_double(f, "y_bottom", wl->y[0]);
        h5_attr_double(f, "y_top", wl->y[1]);
        h5_attr_double(f, "H", walls_height(wl));
        h5_attr_double(f, "X_bottom", wl->X[0]);
        h5_attr_double(f, "X_top", wl->X[1]);
        h5_attr_int(f, "n_discs", (long long)N);
        h5_attr_int(f, "n_wall_bottom", wl->n[0]);
        h5_attr_int(f, "n_wall_top", wl->n[1]);
        h5_attr_int(f, "n_total", (long long)n_total);
        h5_attr_int(f, "n_contacts", (long long)nc_total);
        if (note) h5_attr_string(f, "fault", note);
        hid_t g = h5par_group(f, "discs");
        rc |= h5par_write_rounds(g, DISC_COLUMNS, N_DISC_COLUMNS, H5_SNAPSHOT, sizeof(disc_row), n_total, -1, 1,
                                 fill_discs, &sr);
        H5Gclose(g);
        if (s->cfg.contacts) {
            g = h5par_group(f, "contacts");
            rc |= h5par_write_rounds(g, CONTACT_COLUMNS, N_CONTACT_COLUMNS, H5_SNAPSHOT, sizeof(contact_row),
                                     n_total, nc_total, 2, fill_contacts, &sr);
            H5Gclose(g);
        }
        rc |= h5par_close_commit(f, tmp, path, 0);
    }
    free(sr.first); free(sr.order); free(sr.scratch);
    *bytes = (double)n_total * (double)h5_row_bytes(DISC_COLUMNS, N_DISC_COLUMNS, H5_SNAPSHOT) +
             (nc_total > 0 ? (double)nc_total * (double)h5_row_bytes(CONTACT_COLUMNS, N_CONTACT_COLUMNS, H5_SNAPSHOT) : 0);
    *n_contacts = nc_total;
    if (rc) {
        if (root) fprintf(stderr, "shearcell: writing snapshot %s failed\n", path);
        return EXIT_RUNTIME;
    }
    return 0;
}

int snapshot_write(simulation *s, const char *dir, int64_t index, snapshot_catalog *cat,
                   double *bytes)
{
    char path[1300], tmp[1300];
    snapshot_path(path, sizeof path, dir, index, "");
    snapshot_path(tmp, sizeof tmp, dir, index, ".tmp");
    int64_t nc_total = -1;
    if (write_snapshot_file(s, path, tmp, index, NULL, bytes, &nc_total)) return EXIT_RUNTIME;
    cat->n_total = s->cfg.n_discs + s->wl.n[0] + s->wl.n[1];
    snapshot_catalog_add(cat, index, (double)s->step * s->sched.dt, nc_total);
    const int xrc = par_rank() == 0 && snapshot_write_xdmf(dir, cat) ? EXIT_RUNTIME : 0;
    return par_agree_status(xrc);
}

static void xdmf_item(FILE *f, const char *file, const char *dataset, long long rows, int cols,
                      const char *number_type, int precision)
{
    if (cols > 0)
        fprintf(f, "          <DataItem Dimensions=\"%lld %d\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:%s</DataItem>\n",
                rows, cols, number_type, precision, file, dataset);
    else
        fprintf(f, "          <DataItem Dimensions=\"%lld\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:%s</DataItem>\n",
                rows, number_type, precision, file, dataset);
}

int snapshot_write_fault(simulation *s, const char *dir, const char *note)
{
    char path[1300], tmp[1300];
    snprintf(path, sizeof path, "%s/%s", dir, SNAPSHOT_FAULT_NAME);
    snprintf(tmp, sizeof tmp, "%s/%s.tmp", dir, SNAPSHOT_FAULT_NAME);
    double bytes = 0;
    int64_t nc = -1;
    return write_snapshot_file(s, path, tmp, -1, note, &bytes, &nc) ? EXIT_RUNTIME : 0;
}

int snapshot_write_xdmf(const char *dir, const snapshot_catalog *cat)
{
    char path[1300], tmp[1300];
    snprintf(path, sizeof path, "%s/%s", dir, SNAPSHOT_XDMF_NAME);
    snprintf(tmp, sizeof tmp, "%s/%s.tmp", dir, SNAPSHOT_XDMF_NAME);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "shearcell: cannot write %s\n", tmp);
        return -1;
    }
    const long long n = (long long)cat->n_total;
    fprintf(f, "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
               "<!-- shearcell snapshots (docs/hdf5-schema.md). In ParaView: open this file (Xdmf3 Reader),\n"
               "     representation Point Gaussian, Shader Preset Plain circle, Scale By Array = diameter,\n"
               "     Gaussian Radius 0.5, Use Scale Function off (advanced); colour by any attribute. -->\n"
               "<Xdmf Version=\"2.0\">\n  <Domain>\n"
               "    <Grid Name=\"discs\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (int s = 0; s < cat->n; s++) {
        char file[64];
        snprintf(file, sizeof file, "snapshot_%06lld.h5", (long long)cat->index[s]);
        fprintf(f, "      <Grid Name=\"%s\" GridType=\"Uniform\">\n", file);
        fprintf(f, "        <Time Value=\"%.17g\"/>\n", cat->time[s]);
        /* explicit connectivity (gid equals the row): without it ParaView's Xdmf3 readers (the one
         * OpenDataFile picks) make the points but no vertex cells, and only Point Gaussian draws them */
        fprintf(f, "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%lld\" NodesPerElement=\"1\">\n", n);
        xdmf_item(f, file, "/discs/gid", n, 0, "Int", 8);
        fprintf(f, "        </Topology>\n");
        fprintf(f, "        <Geometry GeometryType=\"XY\">\n");
        xdmf_item(f, file, "/discs/position", n, 2, "Float", 8);
        fprintf(f, "        </Geometry>\n");
        for (int a = 0; a < N_DISC_COLUMNS; a++) { /* every per-disc dataset but the geometry */
            const h5_column *c = &DISC_COLUMNS[a];
            if (!(c->files & H5_IN_SNAPSHOT) || !strcmp(c->name, "discs/position")) continue;
            char dataset[64];
            snprintf(dataset, sizeof dataset, "/%s", c->name);
            fprintf(f, "        <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"Node\">\n", h5_column_leaf(c),
                    c->cols == 2 ? "Vector" : "Scalar");
            xdmf_item(f, file, dataset, n, c->cols, c->type == H5_F64 ? "Float" : c->type == H5_I64 ? "Int" : "Char",
                      c->type == H5_I8 ? 1 : 8);
            fprintf(f, "        </Attribute>\n");
        }
        fprintf(f, "      </Grid>\n");
    }
    fprintf(f, "    </Grid>\n  </Domain>\n</Xdmf>\n");
    if (fflush(f) || fclose(f) || file_commit_atomic(tmp, path)) {
        fprintf(stderr, "shearcell: cannot write %s\n", path);
        return -1;
    }
    return 0;
}
