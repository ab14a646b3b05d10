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
#include "parallel.h"

typedef struct {
    int64_t gid;
    double x, y, rad;
} diag_record;

/* growing datasets of /periods */
enum {
    PD_PERIOD, PD_SAMPLE, PD_TIME, PD_MEASURING, PD_ETA1, PD_ETA2, PD_SIG_I3I1, PD_P_MEAN, PD_P_I3I1,
    PD_MSD, PD_RETURN, PD_TRACKED, PD_D2MEAN, PD_D2MAX, PD_SIG_C1, PD_SIG_C3, PD_P_C1, PD_P_C3, PD_COUNT
};
static const struct { const char *name, *units, *desc; int cols; } PD[PD_COUNT] = {
    {"period", "1", "period index p (samples p spp .. (p+1) spp - 1 since shear start)", 0},
    {"sample", "1", "time-series row of the period's last sample (where the strobe is taken)", 0},
    {"time_start", "eta_f/P_ext", "time of the period's first sample", 0},
    {"measuring", "1", "1 when the whole period lies after pre-shear", 0},
    {"eta_prime", "eta_f", "sum(sigma gdot)/sum(gdot^2) over the period's samples", 0},
    {"eta_dprime", "eta_f", "(1/w) sum(sigma gamma)/sum(gamma^2) over the period's samples", 0},
    {"sigma_I3_I1", "1", "|c3|/|c1| of sigma_xy over the period", 0},
    {"P_mean", "P_ext", "mean bulk P over the period", 0},
    {"P_I3_I1", "1", "|c3|/|c1| of P over the period", 0},
    {"msd", "d^2", "stroboscopic mean-squared non-affine displacement over the period", 0},
    {"return_fraction", "1", "fraction of tracked discs displaced less than return_tolerance", 0},
    {"n_tracked", "1", "discs tracked (centre in the bulk at the period start)", 0},
    {"d2min_mean", "d^2", "mean Falk-Langer D2_min per neighbour over the period", 0},
    {"d2min_max", "d^2", "largest D2_min per neighbour", 0},
    {"sigma_c1", "P_ext", "(re, im) of (2/spp) FFT(sigma_xy)[1] over the period", 2},
    {"sigma_c3", "P_ext", "(re, im) of (2/spp) FFT(sigma_xy)[3]", 2},
    {"P_c1", "P_ext", "(re, im) of (2/spp) FFT(P)[1]", 2},
    {"P_c3", "P_ext", "(re, im) of (2/spp) FFT(P)[3]", 2},
};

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

static void attr_string(hid_t obj, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(value) + 1);
    hid_t sp = H5Screate(H5S_SCALAR);
    if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, value);
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
}

static void attr_double(hid_t obj, const char *name, double v)
{
    hid_t sp = H5Screate(H5S_SCALAR);
    if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
    hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    H5Sclose(sp);
}

/* A fixed dataset (replaced if it exists); returns 0 or -1. */
static int write_fixed(hid_t loc, const char *name, int rank, const hsize_t *dims, const double *data,
                       const char *units, const char *desc)
{
    if (H5Lexists(loc, name, H5P_DEFAULT) > 0) H5Ldelete(loc, name, H5P_DEFAULT);
    hid_t sp = H5Screate_simple(rank, dims, NULL);
    hid_t ds = H5Dcreate2(loc, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int rc = ds < 0 || H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0 ? -1 : 0;
    if (ds >= 0) {
        attr_string(ds, "units", units);
        attr_string(ds, "description", desc);
        H5Dclose(ds);
    }
    H5Sclose(sp);
    return rc;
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
        int cols = PD[k].cols, rank = cols ? 2 : 1;
        if (reopen && H5Lexists(g, PD[k].name, H5P_DEFAULT) > 0) {
            dg->periods[k] = H5Dopen2(g, PD[k].name, H5P_DEFAULT);
            continue;
        }
        hsize_t dims[2] = {0, (hsize_t)cols}, maxd[2] = {H5S_UNLIMITED, (hsize_t)cols}, chunk[2] = {64, (hsize_t)(cols ? cols : 1)};
        hid_t sp = H5Screate_simple(rank, dims, maxd), pl = H5Pcreate(H5P_DATASET_CREATE);
        H5Pset_chunk(pl, rank, chunk);
        dg->periods[k] = H5Dcreate2(g, PD[k].name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
        H5Pclose(pl);
        H5Sclose(sp);
        if (dg->periods[k] < 0) return -1;
        attr_string(dg->periods[k], "units", PD[k].units);
        attr_string(dg->periods[k], "description", PD[k].desc);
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
        hsize_t dims[2] = {keep, (hsize_t)PD[k].cols};
        if (H5Dset_extent(dg->periods[k], dims) < 0) return -1;
    }
    dg->n_periods = keep;
    return 0;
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
        dg->col_psi_global = timeseries_add_column(tw, "psi6_global", "1", "|<psi_6,i>| over bulk discs (Gabriel neighbours)");
        dg->col_psi_local = timeseries_add_column(tw, "psi6_local", "1", "<|psi_6,i|> over bulk discs");
        dg->col_hexatic = timeseries_add_column(tw, "hexatic_fraction", "1", "fraction of bulk discs with |psi_6,i| > hexatic_threshold");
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
    if (root && (st || rv || hm) && !rc) {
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
            attr_string(dg->file, "schema", DIAGNOSTICS_SCHEMA);
            hid_t sp = H5Screate(H5S_SCALAR);
            long long v = DIAGNOSTICS_SCHEMA_VERSION;
            if (H5Aexists(dg->file, "schema_version") > 0) H5Adelete(dg->file, "schema_version");
            hid_t a = H5Acreate2(dg->file, "schema_version", H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT);
            H5Awrite(a, H5T_NATIVE_LLONG, &v);
            H5Aclose(a);
            H5Sclose(sp);
            char *ini = config_to_ini(&s->cfg);
            attr_string(dg->file, "config", ini);
            free(ini);
            attr_double(dg->file, "length_x", dg->lx);
            attr_double(dg->file, "omega", s->sched.omega);
            attr_double(dg->file, "samples_per_period", dg->spp);
            if (rv || hm) {
                hid_t g = H5Lexists(dg->file, "periods", H5P_DEFAULT) > 0
                    ? H5Gopen2(dg->file, "periods", H5P_DEFAULT)
                    : H5Gcreate2(dg->file, "periods", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                if (g < 0 || open_periods(dg, g, reopen, m_first)) rc = EXIT_RUNTIME;
                if (g >= 0) H5Gclose(g);
            }
            if (st) {
                hid_t g = H5Lexists(dg->file, "structure", H5P_DEFAULT) > 0
                    ? H5Gopen2(dg->file, "structure", H5P_DEFAULT)
                    : H5Gcreate2(dg->file, "structure", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                double *kr = sc_malloc((size_t)dg->sk.n_radial * sizeof *kr), *r = sc_malloc((size_t)dg->n_r * sizeof *r);
                for (int b = 0; b < dg->sk.n_radial; b++) kr[b] = (b + 1) * dg->sk.dk;
                for (int b = 0; b < dg->n_r; b++) r[b] = (b + 0.5) * c->gr_dr;
                for (int i = 0; i < dg->sk.mx; i++) dg->kx[i] = 2.0 * M_PI * (i - dg->sk.mx / 2) / dg->lx;
                hsize_t d1 = (hsize_t)dg->sk.mx, d2 = (hsize_t)dg->sk.n_radial, d3 = (hsize_t)dg->n_r;
                if (g < 0 || write_fixed(g, "kx", 1, &d1, dg->kx, "1/d", "kx = 2 pi i / L_x, ascending (first axis of S_k)") ||
                    write_fixed(g, "k_radial", 1, &d2, kr, "1/d", "bin centres of S_radial (width dk)") ||
                    write_fixed(g, "r", 1, &d3, r, "d", "bin centres of g_r"))
                    rc = EXIT_RUNTIME;
                if (g >= 0) {
                    attr_double(g, "dk", dg->sk.dk);
                    attr_double(g, "sk_grid_x", dg->lx / dg->sk.mx);
                    attr_double(g, "my", dg->sk.my);
                    H5Gclose(g);
                }
                free(kr);
                free(r);
            }
            if (!rc && H5Fflush(dg->file, H5F_SCOPE_GLOBAL) < 0) rc = EXIT_RUNTIME;
        }
    }
    par_bcast_int(&rc);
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
        int cols = PD[k].cols, rank = cols ? 2 : 1;
        hsize_t dims[2] = {dg->n_periods + 1, (hsize_t)cols};
        if (H5Dset_extent(dg->periods[k], dims) < 0) { rc = -1; break; }
        hid_t fs = H5Dget_space(dg->periods[k]);
        hsize_t start[2] = {dg->n_periods, 0}, count[2] = {1, (hsize_t)(cols ? cols : 1)};
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
        hid_t ms = H5Screate_simple(rank, count, NULL);
        double buf[2];
        if (cols) {
            buf[0] = creal(cv[k - PD_SIG_C1]);
            buf[1] = cimag(cv[k - PD_SIG_C1]);
        } else {
            buf[0] = v[k];
        }
        if (H5Dwrite(dg->periods[k], H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, buf) < 0) rc = -1;
        H5Sclose(ms);
        H5Sclose(fs);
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
    par_bcast_int(&rc);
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
        if (g < 0 || write_fixed(g, "S_k", 2, dk, dg->S_k, "1", "S(kx, ky) of the bulk centres (kx, ky axes)") ||
            write_fixed(g, "ky", 1, &dky, dg->ky, "1/d", "ky = pi m / h_bulk") ||
            write_fixed(g, "S_radial", 1, &dr, dg->S_rad, "1", "S(|k|), mean over the modes of each k_radial bin") ||
            write_fixed(g, "g_r", 1, &dg_r, dg->g_r, "1", "pair correlation of the bulk centres"))
            rc = EXIT_RUNTIME;
        if (g >= 0) {
            const double t = (double)s->step * s->sched.dt;
            attr_double(g, "time", t);
            attr_double(g, "phase", dg->osc ? fmod(s->sched.omega * t, 2 * M_PI) : 0);
            attr_double(g, "n_bulk", used);
            attr_double(g, "y_lo", y_lo);
            attr_double(g, "y_hi", y_hi);
            H5Gclose(g);
        }
        if (!rc && H5Fflush(dg->file, H5F_SCOPE_GLOBAL) < 0) rc = EXIT_RUNTIME;
        free(rec);
    }
    par_bcast_int(&rc);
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
            if (g < 0 || write_fixed(g, "S_k", 3, d3, dg->avg_S, "1", "S(kx, ky) averaged per phase (measured samples)") ||
                write_fixed(g, "S_radial", 2, dr, dg->avg_rad, "1", "S(|k|) averaged per phase") ||
                write_fixed(g, "g_r", 2, dgr, dg->avg_g, "1", "g(r) averaged per phase") ||
                write_fixed(g, "ky", 2, dky, dg->avg_ky, "1/d", "mean ky per phase (the bulk height fluctuates)") ||
                write_fixed(g, "n_evaluations", 1, &d1, dg->avg_n, "1", "evaluations averaged per phase") ||
                write_fixed(g, "phase", 1, &d1, dg->avg_phase, "rad", "omega t mod 2 pi of each phase (0 in steady shear)"))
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
    par_bcast_int(&rc);
    timers_stop(&s->tm, TIMER_DIAGNOSTICS);
    free(dg);
    return rc;
}
