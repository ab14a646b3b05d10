/* diagnostics_run.c: the [diagnostics] of a run: gathers on rank 0,
 * calls the kernels (diagnostics.c), writes diagnostics.h5 and the psi_6
 * columns of timeseries.h5 (docs/diagnostics.md, docs/hdf5-schema.md). */
#include "diagnostics_run.h"

#include <complex.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnostics.h"
#include "error.h"
#include "geometry.h"
#include "h5_schema.h"
#include "h5_util.h"
#include "parallel.h"

typedef struct {
    int64_t gid;
    double x, y, rad;
} diag_record;

/* /periods: PERIOD_COLUMNS (h5_schema.h), one growing dataset each */
#define PERIOD_CHUNK_ROWS 64

static const h5_column *dg_column(const char *name) { return h5_schema_column(H5_DIAGNOSTICS, name); }

struct diag_run {
    sc_diag_config c;
    int structure, hexatic, reversibility, harmonics;
    int osc, spp;
    int64_t n_pre, sps;
    double lx, rc_gather;
    /* time-series columns */
    int col_psi_global, col_psi_local, col_hexatic;
    /* harmonics: this period's samples */
    double *h_sigma, *h_P, *h_gamma, *h_gdot;
    int h_count;
    /* strobe reference */
    double *ref_x, *ref_y, ref_gamma, ref_ymid, ref_lo, ref_hi;
    int64_t ref_m;
    /* structure */
    diag_sk_plan sk;
    int nk, n_r, n_phase;
    double *S_k, *S_rad, *S_cnt, *kx, *ky, *g_r;
    double *avg_S, *avg_rad, *avg_g, *avg_ky, *avg_n; /* n_phase blocks */
    double *avg_phase;
    /* output (rank 0) */
    hid_t file, periods[PD_COUNT];
    hsize_t n_periods;
    char progress[256];
    int failed;
};

/* A fixed dataset of the schema's /structure (replaced if it exists). */
static int write_fixed(hid_t loc, const char *schema_name, int rank, const hsize_t *dims, const double *data)
{
    return h5_write_fixed(loc, dg_column(schema_name), rank, dims, data);
}

/* Gathers the flowing discs with lo <= y <= hi on rank 0, sorted by gid. */
static int cmp_gid(const void *a, const void *b)
{
    int64_t x = ((const diag_record *)a)->gid, y = ((const diag_record *)b)->gid;
    return (x > y) - (x < y);
}

static int gather(const simulation *s, double lo, double hi, diag_record **out)
{
    const disc_arrays *d = &s->d;
    diag_record *mine = sc_malloc((size_t)(d->n_owned + 1) * sizeof *mine);
    int m = 0;
    for (int i = 0; i < d->n_owned; i++)
        if (d->y[i] >= lo && d->y[i] <= hi) mine[m++] = (diag_record){d->gid[i], d->x[i], d->y[i], d->rad[i]};
    char *all = NULL;
    size_t *sizes = NULL;
    par_gather_bytes(mine, (size_t)m * sizeof *mine, &all, &sizes);
    free(mine);
    int n = 0;
    if (par_rank() == 0) {
        size_t total = 0;
        for (int r = 0; r < par_size(); r++) total += sizes[r];
        n = (int)(total / sizeof(diag_record));
        qsort(all, (size_t)n, sizeof(diag_record), cmp_gid);
        free(sizes);
        *out = (diag_record *)all;
    } else {
        *out = NULL;
    }
    return n;
}

static void split(const diag_record *r, int n, double *x, double *y)
{
    for (int i = 0; i < n; i++) {
        x[i] = r[i].x;
        y[i] = r[i].y;
    }
}

static int enabled(int all, int one) { return all || one; }

static hid_t open_periods(diag_run *dg, hid_t g, int reopen, int64_t m_first)
{
    for (int k = 0; k < PD_COUNT; k++) {
        const char *leaf = h5_column_leaf(&PERIOD_COLUMNS[k]);
        if (reopen && H5Lexists(g, leaf, H5P_DEFAULT) > 0) {
            dg->periods[k] = H5Dopen2(g, leaf, H5P_DEFAULT);
            continue;
        }
        dg->periods[k] = h5_growing_create(g, &PERIOD_COLUMNS[k], 0, PERIOD_CHUNK_ROWS);
        if (dg->periods[k] < 0) return -1;
    }
    /* restart: keep the periods that ended before the checkpoint */
    hid_t sp = H5Dget_space(dg->periods[PD_SAMPLE]);
    hsize_t n = 0;
    H5Sget_simple_extent_dims(sp, &n, NULL);
    H5Sclose(sp);
    double *smp = sc_malloc((size_t)(n + 1) * sizeof *smp);
    if (n) H5Dread(dg->periods[PD_SAMPLE], H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, smp);
    hsize_t keep = 0;
    while (keep < n && smp[keep] < (double)m_first) keep++;
    free(smp);
    for (int k = 0; k < PD_COUNT; k++) {
        hsize_t dims[2] = {keep, (hsize_t)PERIOD_COLUMNS[k].cols};
        if (H5Dset_extent(dg->periods[k], dims) < 0) return -1;
    }
    dg->n_periods = keep;
    return 0;
}

/* Rank 0: creates diagnostics.h5 (or reopens it after a restart, keeping
 * the periods before the checkpoint) with its fixed axes.  0 or EXIT_RUNTIME. */
static int open_output(diag_run *dg, simulation *s, const char *out_dir, int64_t m_first)
{
    const sc_diag_config *c = &s->cfg.diag;
    int rc = 0;
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", out_dir, DIAGNOSTICS_FILE);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    int reopen = 0;
    if (s->step > 0) {
        dg->file = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
        reopen = dg->file >= 0;
    }
    if (dg->file < 0) dg->file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (dg->file < 0) {
        fprintf(stderr, "shearcell: cannot create %s\n", path);
        rc = EXIT_RUNTIME;
    } else {
        char *ini = config_to_ini(&s->cfg);
        h5_write_provenance(dg->file, H5_DIAGNOSTICS, ini);
        free(ini);
        h5_attr_double(dg->file, "length_x", dg->lx);
        h5_attr_double(dg->file, "omega", s->sched.omega);
        h5_attr_double(dg->file, "samples_per_period", dg->spp);
        if (dg->reversibility || dg->harmonics) {
            hid_t g = h5_group_open_or_create(dg->file, "periods");
            if (g < 0 || open_periods(dg, g, reopen, m_first)) rc = EXIT_RUNTIME;
            if (g >= 0) H5Gclose(g);
        }
        if (dg->structure) {
            hid_t g = h5_group_open_or_create(dg->file, "structure");
            double *kr = sc_malloc((size_t)dg->sk.n_radial * sizeof *kr), *r = sc_malloc((size_t)dg->n_r * sizeof *r);
            for (int b = 0; b < dg->sk.n_radial; b++) kr[b] = (b + 1) * dg->sk.dk;
            for (int b = 0; b < dg->n_r; b++) r[b] = (b + 0.5) * c->gr_dr;
            for (int i = 0; i < dg->sk.mx; i++) dg->kx[i] = 2.0 * M_PI * (i - dg->sk.mx / 2) / dg->lx;
            hsize_t d1 = (hsize_t)dg->sk.mx, d2 = (hsize_t)dg->sk.n_radial, d3 = (hsize_t)dg->n_r;
            if (g < 0 || write_fixed(g, "structure/kx", 1, &d1, dg->kx) ||
                write_fixed(g, "structure/k_radial", 1, &d2, kr) ||
                write_fixed(g, "structure/r", 1, &d3, r))
                rc = EXIT_RUNTIME;
            if (g >= 0) {
                h5_attr_double(g, "dk", dg->sk.dk);
                h5_attr_double(g, "sk_grid_x", dg->lx / dg->sk.mx);
                h5_attr_double(g, "my", dg->sk.my);
                H5Gclose(g);
            }
            free(kr);
            free(r);
        }
        if (!rc && H5Fflush(dg->file, H5F_SCOPE_GLOBAL) < 0) rc = EXIT_RUNTIME;
    }
    return rc;
}

diag_run *diag_run_create(simulation *s, timeseries_writer *tw, const char *out_dir)
{
    const sc_diag_config *c = &s->cfg.diag;
    const int osc = s->cfg.mode == SHEAR_OSCILLATORY;
    int st = enabled(c->all, c->structure), hx = enabled(c->all, c->hexatic);
    int rv = enabled(c->all, c->reversibility), hm = enabled(c->all, c->harmonics);
    if (!st && !hx && !rv && !hm) return NULL;
    if (!osc && (rv || hm) && par_rank() == 0)
        fprintf(stderr, "shearcell: note: diagnostics.reversibility and diagnostics.harmonics need "
                        "oscillatory shear; off in this steady run\n");
    if (!osc) rv = hm = 0;
    diag_run *dg = sc_calloc(1, sizeof *dg);
    timers_start(&s->tm, TIMER_DIAGNOSTICS);
    dg->c = *c;
    dg->structure = st;
    dg->hexatic = hx;
    dg->reversibility = rv;
    dg->harmonics = hm;
    dg->osc = osc;
    dg->spp = osc ? (int)s->cfg.samples_per_period : 0;
    /* run.equilibrate: the window is known only at the end; count from run.pre_strain */
    dg->n_pre = s->eq ? s->eq->n_min_pre : s->sched.n_pre_samples;
    dg->sps = s->sched.steps_per_sample;
    dg->lx = s->length_x;
    dg->rc_gather = hx ? c->hexatic_cutoff : 0;
    dg->col_psi_global = dg->col_psi_local = dg->col_hexatic = -1;
    dg->ref_m = INT64_MIN / 2; /* no reference yet */
    dg->file = -1;
    const int root = par_rank() == 0;
    const int64_t m_first = (s->step + dg->sps - 1) / dg->sps; /* first sample this segment sees */
    if (hm) {
        dg->h_sigma = sc_malloc(4 * (size_t)dg->spp * sizeof(double));
        dg->h_P = dg->h_sigma + dg->spp;
        dg->h_gamma = dg->h_P + dg->spp;
        dg->h_gdot = dg->h_gamma + dg->spp;
    }
    if (rv) {
        dg->ref_x = sc_malloc((size_t)s->cfg.n_discs * sizeof(double));
        dg->ref_y = sc_malloc((size_t)s->cfg.n_discs * sizeof(double));
    }
    int rc = 0;
    if (root && hx) {
        dg->col_psi_global = timeseries_add_column(tw, "psi6_global");
        dg->col_psi_local = timeseries_add_column(tw, "psi6_local");
        dg->col_hexatic = timeseries_add_column(tw, "hexatic_fraction");
        if (dg->col_psi_global < 0 || dg->col_psi_local < 0 || dg->col_hexatic < 0) rc = EXIT_RUNTIME;
    }
    double y_lo, y_hi;
    sim_bulk_region(s, &y_lo, &y_hi);
    /* the schedule of S(k) evaluations is needed on every rank (the gathers are collective) */
    if (st) dg->n_phase = osc ? (int)(c->structure_phases < dg->spp ? c->structure_phases : dg->spp) : 1;
    if (st && root) {
        diag_sk_plan_init(&dg->sk, dg->lx, y_hi - y_lo, c->sk_grid);
        dg->nk = dg->sk.mx * (dg->sk.my + 1);
        dg->n_r = (int)ceil(c->gr_rmax / c->gr_dr);
        dg->S_k = sc_malloc((size_t)dg->nk * sizeof(double));
        dg->S_rad = sc_malloc((size_t)dg->sk.n_radial * sizeof(double));
        dg->S_cnt = sc_malloc((size_t)dg->sk.n_radial * sizeof(double));
        dg->kx = sc_malloc((size_t)dg->sk.mx * sizeof(double));
        dg->ky = sc_malloc((size_t)(dg->sk.my + 1) * sizeof(double));
        dg->g_r = sc_malloc((size_t)dg->n_r * sizeof(double));
        dg->avg_S = sc_calloc((size_t)dg->n_phase * (size_t)dg->nk, sizeof(double));
        dg->avg_rad = sc_calloc((size_t)dg->n_phase * (size_t)dg->sk.n_radial, sizeof(double));
        dg->avg_g = sc_calloc((size_t)dg->n_phase * (size_t)dg->n_r, sizeof(double));
        dg->avg_ky = sc_calloc((size_t)dg->n_phase * (size_t)(dg->sk.my + 1), sizeof(double));
        dg->avg_n = sc_calloc((size_t)dg->n_phase, sizeof(double));
        dg->avg_phase = sc_calloc((size_t)dg->n_phase, sizeof(double));
    }
    if (root && (st || rv || hm) && !rc) rc = open_output(dg, s, out_dir, m_first);
    rc = par_agree_status(rc);
    timers_stop(&s->tm, TIMER_DIAGNOSTICS);
    if (rc) {
        dg->failed = 1;
        diag_run_finish(dg, s);
        SC_FATAL(EXIT_RUNTIME, "diagnostics: cannot set up the output (see above)");
    }
    return dg;
}

static int append_period_row(diag_run *dg, const double *v, const double complex *cv)
{
    int rc = 0;
    for (int k = 0; k < PD_COUNT && !rc; k++) {
        const int cols = PERIOD_COLUMNS[k].cols;
        double buf[2] = {v[k], 0};
        if (cols) {
            buf[0] = creal(cv[k - PD_SIG_C1]);
            buf[1] = cimag(cv[k - PD_SIG_C1]);
        }
        rc = h5_growing_write(dg->periods[k], cols, dg->n_periods, 1, H5T_NATIVE_DOUBLE, buf, 1, 0);
    }
    if (!rc && H5Fflush(dg->file, H5F_SCOPE_GLOBAL) < 0) rc = -1;
    dg->n_periods++;
    return rc;
}

/* S(k), S(|k|), g(r) of the bulk into dg->S_k, S_rad, g_r, ky (rank 0). */
static int structure_of(diag_run *dg, const diag_record *r, int n, double y_lo, double y_hi)
{
    double *x = sc_malloc((size_t)(n + 1) * sizeof *x), *y = sc_malloc((size_t)(n + 1) * sizeof *y);
    split(r, n, x, y);
    int used = diag_structure_factor(&dg->sk, n, x, y, dg->lx, y_lo, y_hi, dg->S_k, dg->S_rad, dg->S_cnt,
                                     dg->kx, dg->ky);
    diag_pair_correlation(n, x, y, dg->lx, y_lo, y_hi, dg->n_r, dg->c.gr_dr, dg->g_r);
    free(x);
    free(y);
    return used;
}

int diag_run_sample(diag_run *dg, simulation *s, timeseries_writer *tw, int64_t n,
                    const sample_values *sv, double gdot)
{
    if (!dg) return 0;
    timers_start(&s->tm, TIMER_DIAGNOSTICS);
    const int root = par_rank() == 0;
    const shear_schedule *sc = &s->sched;
    const int64_t m = n / dg->sps;
    const int spp = dg->spp;
    const int q = spp ? (int)(m % spp) : 0;
    const double t_pos = (double)s->step * sc->dt; /* positions after the sampled step */
    double y_lo, y_hi;
    sim_bulk_region(s, &y_lo, &y_hi);
    const int need_all = dg->reversibility && spp && q == spp - 1; /* strobe: last sample of each period */
    int phase_bin = -1;
    if (dg->structure && m >= dg->n_pre) {
        if (dg->osc) {
            for (int b = 0; b < dg->n_phase; b++)
                if (q == (int)((int64_t)b * spp / dg->n_phase)) phase_bin = b;
        } else if ((m - dg->n_pre) % dg->c.structure_every == 0) {
            phase_bin = 0;
        }
    }
    const int need = need_all || dg->hexatic || phase_bin >= 0;
    diag_record *rec = NULL;
    int nr = 0;
    if (need) {
        double pad = dg->rc_gather;
        nr = need_all ? gather(s, -INFINITY, INFINITY, &rec) : gather(s, y_lo - pad, y_hi + pad, &rec);
    }
    int rc = 0;
    if (root) {
        double *x = sc_malloc((size_t)(nr + 1) * sizeof *x), *y = sc_malloc((size_t)(nr + 1) * sizeof *y);
        split(rec, nr, x, y);
        if (dg->hexatic) {
            diag_psi6_result p = diag_psi6(nr, x, y, dg->lx, y_lo, y_hi, dg->c.hexatic_cutoff,
                                           dg->c.hexatic_threshold, NULL);
            timeseries_set_column(tw, dg->col_psi_global, p.global);
            timeseries_set_column(tw, dg->col_psi_local, p.local);
            timeseries_set_column(tw, dg->col_hexatic, p.hexatic);
        }
        if (phase_bin >= 0) {
            structure_of(dg, rec, nr, y_lo, y_hi);
            int b = phase_bin, mk = dg->sk.my + 1;
            for (int k = 0; k < dg->nk; k++) dg->avg_S[(size_t)b * dg->nk + k] += dg->S_k[k];
            for (int k = 0; k < dg->sk.n_radial; k++) dg->avg_rad[(size_t)b * dg->sk.n_radial + k] += dg->S_rad[k];
            for (int k = 0; k < dg->n_r; k++) dg->avg_g[(size_t)b * dg->n_r + k] += dg->g_r[k];
            for (int k = 0; k < mk; k++) dg->avg_ky[(size_t)b * mk + k] += dg->ky[k];
            dg->avg_n[b] += 1;
            dg->avg_phase[b] = dg->osc ? fmod(sc->omega * t_pos, 2 * M_PI) : 0;
        }
        if (dg->harmonics) {
            if (q == 0) dg->h_count = 0;
            if (dg->h_count == q) { /* a period entered mid-way (restart) is skipped */
                dg->h_sigma[q] = sv->sxy;
                dg->h_P[q] = sv->P;
                dg->h_gamma[q] = shear_strain(sc, (double)n * sc->dt);
                dg->h_gdot[q] = gdot;
                dg->h_count++;
            }
        }
        if (spp && q == spp - 1 && (dg->harmonics || dg->reversibility)) {
            double v[PD_COUNT];
            double complex cv[4] = {NAN, NAN, NAN, NAN};
            for (int k = 0; k < PD_COUNT; k++) v[k] = NAN;
            const int64_t p = m / spp;
            v[PD_PERIOD] = (double)p;
            v[PD_SAMPLE] = (double)m;
            v[PD_TIME] = (double)(p * spp * dg->sps) * sc->dt;
            v[PD_MEASURING] = p * spp >= dg->n_pre;
            char text_h[128] = "", text_r[128] = "";
            if (dg->harmonics && dg->h_count == spp) {
                diag_harmonics_result h = diag_harmonics(spp, dg->h_sigma, dg->h_P, dg->h_gamma, dg->h_gdot, sc->omega);
                v[PD_ETA1] = h.eta_prime;
                v[PD_ETA2] = h.eta_dprime;
                v[PD_SIG_I3I1] = h.sigma_I3_I1;
                v[PD_P_MEAN] = h.P_mean;
                v[PD_P_I3I1] = h.P_I3_I1;
                cv[0] = h.sigma_c[1];
                cv[1] = h.sigma_c[3];
                cv[2] = h.P_c[1];
                cv[3] = h.P_c[3];
                snprintf(text_h, sizeof text_h, "  eta' %.4g eta'' %.4g I3/I1 %.3g", h.eta_prime, h.eta_dprime,
                         h.sigma_I3_I1);
            }
            if (dg->reversibility && dg->ref_m == m - spp) {
                diag_strobe_result r = diag_strobe(nr, dg->ref_x, dg->ref_y, x, y, dg->lx, dg->ref_lo, dg->ref_hi,
                                                   shear_strain(sc, t_pos) - dg->ref_gamma, dg->ref_ymid,
                                                   dg->c.return_tolerance, dg->c.d2min_cutoff);
                v[PD_MSD] = r.msd;
                v[PD_RETURN] = r.return_fraction;
                v[PD_TRACKED] = r.n_tracked;
                v[PD_D2MEAN] = r.d2min_mean;
                v[PD_D2MAX] = r.d2min_max;
                snprintf(text_r, sizeof text_r, "  MSD %.3g returned %.3f D2min %.3g", r.msd, r.return_fraction,
                         r.d2min_mean);
            }
            if (*text_h || *text_r) {
                if (append_period_row(dg, v, cv)) rc = EXIT_RUNTIME;
                snprintf(dg->progress, sizeof dg->progress, "  | period %lld:%s%s", (long long)p,
                         text_h, text_r);
            }
        }
        if (need_all && nr == (int)s->cfg.n_discs) { /* the new strobe reference */
            memcpy(dg->ref_x, x, (size_t)nr * sizeof *x);
            memcpy(dg->ref_y, y, (size_t)nr * sizeof *y);
            dg->ref_m = m;
            dg->ref_gamma = shear_strain(sc, t_pos);
            dg->ref_ymid = 0.5 * (s->wl.y[0] + s->wl.y[1]);
            dg->ref_lo = y_lo;
            dg->ref_hi = y_hi;
        }
        free(x);
        free(y);
        free(rec);
    }
    rc = par_agree_status(rc);
    timers_stop(&s->tm, TIMER_DIAGNOSTICS);
    return rc;
}

int diag_run_snapshot(diag_run *dg, simulation *s, int64_t index)
{
    if (!dg || !dg->structure) return 0;
    timers_start(&s->tm, TIMER_DIAGNOSTICS);
    double y_lo, y_hi;
    sim_bulk_region(s, &y_lo, &y_hi);
    diag_record *rec = NULL;
    int nr = gather(s, y_lo, y_hi, &rec), rc = 0;
    if (par_rank() == 0) {
        int used = structure_of(dg, rec, nr, y_lo, y_hi);
        char name[64];
        snprintf(name, sizeof name, "/structure/snapshot_%06lld", (long long)index);
        if (H5Lexists(dg->file, name, H5P_DEFAULT) > 0) H5Ldelete(dg->file, name, H5P_DEFAULT);
        hid_t g = H5Gcreate2(dg->file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        hsize_t dk[2] = {(hsize_t)dg->sk.mx, (hsize_t)(dg->sk.my + 1)}, dr = (hsize_t)dg->sk.n_radial;
        hsize_t dg_r = (hsize_t)dg->n_r, dky = (hsize_t)(dg->sk.my + 1);
        if (g < 0 || write_fixed(g, "structure/snapshot_NNNNNN/S_k", 2, dk, dg->S_k) ||
            write_fixed(g, "structure/snapshot_NNNNNN/ky", 1, &dky, dg->ky) ||
            write_fixed(g, "structure/snapshot_NNNNNN/S_radial", 1, &dr, dg->S_rad) ||
            write_fixed(g, "structure/snapshot_NNNNNN/g_r", 1, &dg_r, dg->g_r))
            rc = EXIT_RUNTIME;
        if (g >= 0) {
            const double t = (double)s->step * s->sched.dt;
            h5_attr_double(g, "time", t);
            h5_attr_double(g, "phase", dg->osc ? fmod(s->sched.omega * t, 2 * M_PI) : 0);
            h5_attr_double(g, "n_bulk", used);
            h5_attr_double(g, "y_lo", y_lo);
            h5_attr_double(g, "y_hi", y_hi);
            H5Gclose(g);
        }
        if (!rc && H5Fflush(dg->file, H5F_SCOPE_GLOBAL) < 0) rc = EXIT_RUNTIME;
        free(rec);
    }
    rc = par_agree_status(rc);
    timers_stop(&s->tm, TIMER_DIAGNOSTICS);
    return rc;
}

const char *diag_run_progress(const diag_run *dg) { return dg ? dg->progress : ""; }

int diag_run_finish(diag_run *dg, simulation *s)
{
    if (!dg) return 0;
    timers_start(&s->tm, TIMER_DIAGNOSTICS);
    int rc = 0;
    if (par_rank() == 0 && dg->file >= 0) {
        if (dg->structure && !dg->failed) {
            hid_t g = H5Lexists(dg->file, "/structure/phase_average", H5P_DEFAULT) > 0
                ? H5Gopen2(dg->file, "/structure/phase_average", H5P_DEFAULT)
                : H5Gcreate2(dg->file, "/structure/phase_average", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
            int np = dg->n_phase, mk = dg->sk.my + 1;
            for (int b = 0; b < np; b++) {
                double w = dg->avg_n[b] > 0 ? 1.0 / dg->avg_n[b] : NAN;
                for (int k = 0; k < dg->nk; k++) dg->avg_S[(size_t)b * dg->nk + k] *= w;
                for (int k = 0; k < dg->sk.n_radial; k++) dg->avg_rad[(size_t)b * dg->sk.n_radial + k] *= w;
                for (int k = 0; k < dg->n_r; k++) dg->avg_g[(size_t)b * dg->n_r + k] *= w;
                for (int k = 0; k < mk; k++) dg->avg_ky[(size_t)b * mk + k] *= w;
            }
            hsize_t d3[3] = {(hsize_t)np, (hsize_t)dg->sk.mx, (hsize_t)mk};
            hsize_t dr[2] = {(hsize_t)np, (hsize_t)dg->sk.n_radial}, dgr[2] = {(hsize_t)np, (hsize_t)dg->n_r};
            hsize_t dky[2] = {(hsize_t)np, (hsize_t)mk}, d1 = (hsize_t)np;
            if (g < 0 || write_fixed(g, "structure/phase_average/S_k", 3, d3, dg->avg_S) ||
                write_fixed(g, "structure/phase_average/S_radial", 2, dr, dg->avg_rad) ||
                write_fixed(g, "structure/phase_average/g_r", 2, dgr, dg->avg_g) ||
                write_fixed(g, "structure/phase_average/ky", 2, dky, dg->avg_ky) ||
                write_fixed(g, "structure/phase_average/n_evaluations", 1, &d1, dg->avg_n) ||
                write_fixed(g, "structure/phase_average/phase", 1, &d1, dg->avg_phase))
                rc = EXIT_RUNTIME;
            if (g >= 0) H5Gclose(g);
        }
        for (int k = 0; k < PD_COUNT; k++)
            if (dg->periods[k] > 0) H5Dclose(dg->periods[k]);
        if (H5Fclose(dg->file) < 0) rc = EXIT_RUNTIME;
    }
    if (dg->structure && par_rank() == 0) {
        diag_sk_plan_free(&dg->sk);
        free(dg->S_k); free(dg->S_rad); free(dg->S_cnt); free(dg->kx); free(dg->ky); free(dg->g_r);
        free(dg->avg_S); free(dg->avg_rad); free(dg->avg_g); free(dg->avg_ky); free(dg->avg_n); free(dg->avg_phase);
    }
    free(dg->h_sigma);
    free(dg->ref_x);
    free(dg->ref_y);
    rc = par_agree_status(rc);
    timers_stop(&s->tm, TIMER_DIAGNOSTICS);
    free(dg);
    return rc;
}
