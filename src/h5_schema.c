/* h5_schema.c: the tables of h5_schema.h, the provenance writer and
 * --print-schema. */
#include "h5_schema.h"

#include <string.h>

#include "error.h"
#include "h5_util.h"
#include "version.h"

const h5_file_spec H5_FILES[H5_N_KINDS] = {
    [H5_TIMESERIES] = {"timeseries", "shearcell-timeseries", 1, "timeseries.h5"},
    [H5_SNAPSHOT] = {"snapshot", "shearcell-snapshot", 1, "snapshot_NNNNNN.h5"},
    /* 2: per-disc datasets named as in snapshots (gid, position, velocity,
     * angular_velocity, diameter); version 1 (x, y, vx, vy, w, radius) is still read */
    [H5_CHECKPOINT] = {"checkpoint", "shearcell-checkpoint", 2, "checkpoint.h5"},
    [H5_DIAGNOSTICS] = {"diagnostics", "shearcell-diagnostics", 1, "diagnostics.h5"},
};

void h5_write_provenance(hid_t file, h5_file_kind kind, const char *config_ini)
{
    h5_attr_string(file, "schema", H5_FILES[kind].schema);
    h5_attr_int(file, "schema_version", H5_FILES[kind].version);
    h5_attr_string(file, "code_version", SHEARCELL_VERSION);
    h5_attr_string(file, "code_revision", shearcell_revision());
    h5_attr_string(file, "config", config_ini);
}

hid_t h5_file_type(int type)
{
    return type == H5_F64 ? H5T_IEEE_F64LE : type == H5_I64 ? H5T_STD_I64LE : H5T_STD_I8LE;
}

hid_t h5_mem_type(int type)
{
    return type == H5_F64 ? H5T_NATIVE_DOUBLE : type == H5_I64 ? H5T_NATIVE_INT64 : H5T_NATIVE_SCHAR;
}

const char *h5_column_leaf(const h5_column *c)
{
    const char *slash = strrchr(c->name, '/');
    return slash ? slash + 1 : c->name;
}

#define DISC_COLUMN(...) H5_ROW_COLUMN("discs", disc_row, __VA_ARGS__)
#define CONTACT_COLUMN(...) H5_ROW_COLUMN("contacts", contact_row, __VA_ARGS__)
#define SPRING_COLUMN(...) H5_ROW_COLUMN("history", spring_row, __VA_ARGS__)
const h5_column DISC_COLUMNS[] = {DISC_DATASETS(DISC_COLUMN)};
const h5_column CONTACT_COLUMNS[] = {CONTACT_DATASETS(CONTACT_COLUMN)};
const h5_column SPRING_COLUMNS[] = {SPRING_DATASETS(SPRING_COLUMN)};
const int N_DISC_COLUMNS = sizeof DISC_COLUMNS / sizeof DISC_COLUMNS[0];
const int N_CONTACT_COLUMNS = sizeof CONTACT_COLUMNS / sizeof CONTACT_COLUMNS[0];
const int N_SPRING_COLUMNS = sizeof SPRING_COLUMNS / sizeof SPRING_COLUMNS[0];

size_t h5_row_bytes(const h5_column *columns, int n_columns, h5_file_kind kind)
{
    size_t bytes = 0;
    for (int k = 0; k < n_columns; k++)
        if (columns[k].files >> kind & 1u)
            bytes += (size_t)(columns[k].cols > 0 ? columns[k].cols : 1) * (columns[k].type == H5_I8 ? 1 : 8);
    return bytes;
}

#define TS (1u << H5_TIMESERIES)
#define CK H5_IN_CHECKPOINT
#define DG (1u << H5_DIAGNOSTICS)
#define TS_SCALAR(name, units, what) {#name, H5_F64, 0, 0, TS, units, what},
static const h5_column TIMESERIES_COLUMNS[] = {
    TIMESERIES_SCALARS(TS_SCALAR)
    {"measuring", H5_I8, 0, 0, TS, "1", "1 in the measured window (after pre-shear, or run.equilibrate's window), else 0"},
    {"fabric_count", H5_F64, H5_COLS_FABRIC, 0, TS, "1", "contacts (contact point in the bulk) per contact-angle bin"},
    {"fabric_fn", H5_F64, H5_COLS_FABRIC, 0, TS, "P_ext d", "mean normal force per contact-angle bin (0 where empty)"},
    {"fabric_ft", H5_F64, H5_COLS_FABRIC, 0, TS, "P_ext d",
     "mean signed tangential force -k_t xi per contact-angle bin (0 where empty)"},
    {"fabric_theta_edges", H5_F64, 0, 0, TS | H5_ONCE, "rad", "contact-angle bin edges theta_b = pi b / n_bins (n_bins + 1 values)"},
    /* [diagnostics] hexatic = true adds these (NaN in rows before they were switched on) */
    {"psi6_global", H5_F64, 0, 0, TS | H5_OPTIONAL, "1", "|<psi_6,i>| over bulk discs (Gabriel neighbours)"},
    {"psi6_local", H5_F64, 0, 0, TS | H5_OPTIONAL, "1", "<|psi_6,i|> over bulk discs"},
    {"hexatic_fraction", H5_F64, 0, 0, TS | H5_OPTIONAL, "1", "fraction of bulk discs with |psi_6,i| > hexatic_threshold"},
};

static const h5_column CHECKPOINT_COLUMNS[] = {
    {"walls/y", H5_F64, 0, 0, CK, "d", "reference line (bottom, top)"},
    {"walls/X", H5_F64, 0, 0, CK, "d", "cumulative x displacement (bottom, top)"},
    {"walls/vx", H5_F64, 0, 0, CK, "d P_ext/eta_f", "x velocity during the last step"},
    {"walls/vy", H5_F64, 0, 0, CK, "d P_ext/eta_f", "y velocity during the last step"},
    {"walls/diameter_bottom", H5_F64, 0, 0, CK, "d", "wall disc diameters in x order from x = 0"},
    {"walls/diameter_top", H5_F64, 0, 0, CK, "d", "wall disc diameters in x order from x = 0"},
    {"snapshots/index", H5_I64, 0, 0, CK, "1", "snapshot file numbers written so far"},
    {"snapshots/time", H5_F64, 0, 0, CK, "eta_f/P_ext", "their times"},
    {"snapshots/n_contacts", H5_I64, 0, 0, CK, "1", "their contact counts (-1: no contacts written)"},
    {"equilibrate/H", H5_F64, 0, 0, CK, "d", "run.equilibrate: the samples of the last window (at most), oldest first"},
    {"equilibrate/phi", H5_F64, 0, 0, CK, "1", "run.equilibrate: the samples of the last window (at most), oldest first"},
    {"equilibrate/P", H5_F64, 0, 0, CK, "P_ext", "run.equilibrate: the samples of the last window (at most), oldest first"},
};

const h5_column PERIOD_COLUMNS[PD_COUNT] = {
    {"periods/period", H5_F64, 0, 0, DG, "1", "period index p (samples p spp .. (p+1) spp - 1 since shear start)"},
    {"periods/sample", H5_F64, 0, 0, DG, "1", "time-series row of the period's last sample (where the strobe is taken)"},
    {"periods/time_start", H5_F64, 0, 0, DG, "eta_f/P_ext", "time of the period's first sample"},
    {"periods/measuring", H5_F64, 0, 0, DG, "1", "1 when the whole period lies after pre-shear"},
    {"periods/eta_prime", H5_F64, 0, 0, DG, "eta_f", "sum(sigma gdot)/sum(gdot^2) over the period's samples"},
    {"periods/eta_dprime", H5_F64, 0, 0, DG, "eta_f", "(1/w) sum(sigma gamma)/sum(gamma^2) over the period's samples"},
    {"periods/sigma_I3_I1", H5_F64, 0, 0, DG, "1", "|c3|/|c1| of sigma_xy over the period"},
    {"periods/P_mean", H5_F64, 0, 0, DG, "P_ext", "mean bulk P over the period"},
    {"periods/P_I3_I1", H5_F64, 0, 0, DG, "1", "|c3|/|c1| of P over the period"},
    {"periods/msd", H5_F64, 0, 0, DG, "d^2", "stroboscopic mean-squared non-affine displacement over the period"},
    {"periods/return_fraction", H5_F64, 0, 0, DG, "1", "fraction of tracked discs displaced less than return_tolerance"},
    {"periods/n_tracked", H5_F64, 0, 0, DG, "1", "discs tracked (centre in the bulk at the period start)"},
    {"periods/d2min_mean", H5_F64, 0, 0, DG, "d^2", "mean Falk-Langer D2_min per neighbour over the period"},
    {"periods/d2min_max", H5_F64, 0, 0, DG, "d^2", "largest D2_min per neighbour"},
    {"periods/sigma_c1", H5_F64, 2, 0, DG, "P_ext", "(re, im) of (2/spp) FFT(sigma_xy)[1] over the period"},
    {"periods/sigma_c3", H5_F64, 2, 0, DG, "P_ext", "(re, im) of (2/spp) FFT(sigma_xy)[3]"},
    {"periods/P_c1", H5_F64, 2, 0, DG, "P_ext", "(re, im) of (2/spp) FFT(P)[1]"},
    {"periods/P_c3", H5_F64, 2, 0, DG, "P_ext", "(re, im) of (2/spp) FFT(P)[3]"},
};

/* diagnostics.h5 /structure (fixed-size arrays; cols -2: a 2-D or 3-D shape given by the run) */
#define SHAPED (-2)
static const h5_column STRUCTURE_COLUMNS[] = {
    {"structure/kx", H5_F64, 0, 0, DG, "1/d", "kx = 2 pi i / L_x, ascending (first axis of S_k)"},
    {"structure/k_radial", H5_F64, 0, 0, DG, "1/d", "bin centres of S_radial (width dk)"},
    {"structure/r", H5_F64, 0, 0, DG, "d", "bin centres of g_r"},
    {"structure/snapshot_NNNNNN/S_k", H5_F64, SHAPED, 0, DG, "1", "S(kx, ky) of the bulk centres (kx, ky axes)"},
    {"structure/snapshot_NNNNNN/ky", H5_F64, 0, 0, DG, "1/d", "ky = pi m / h_bulk"},
    {"structure/snapshot_NNNNNN/S_radial", H5_F64, 0, 0, DG, "1", "S(|k|), mean over the modes of each k_radial bin"},
    {"structure/snapshot_NNNNNN/g_r", H5_F64, 0, 0, DG, "1", "pair correlation of the bulk centres"},
    {"structure/phase_average/S_k", H5_F64, SHAPED, 0, DG, "1", "S(kx, ky) averaged per phase (measured samples)"},
    {"structure/phase_average/S_radial", H5_F64, SHAPED, 0, DG, "1", "S(|k|) averaged per phase"},
    {"structure/phase_average/g_r", H5_F64, SHAPED, 0, DG, "1", "g(r) averaged per phase"},
    {"structure/phase_average/ky", H5_F64, SHAPED, 0, DG, "1/d", "mean ky per phase (the bulk height fluctuates)"},
    {"structure/phase_average/n_evaluations", H5_F64, 0, 0, DG, "1", "evaluations averaged per phase"},
    {"structure/phase_average/phase", H5_F64, 0, 0, DG, "rad", "omega t mod 2 pi of each phase (0 in steady shear)"},
};

typedef struct {
    const h5_column *columns;
    int n;
} column_table;
#define TABLE(t) {t, (int)(sizeof t / sizeof t[0])}

/* The tables of each file kind, in the order --print-schema lists them. */
static const column_table KIND_TABLES[H5_N_KINDS][3] = {
    [H5_TIMESERIES] = {TABLE(TIMESERIES_COLUMNS)},
    [H5_SNAPSHOT] = {TABLE(DISC_COLUMNS), TABLE(CONTACT_COLUMNS)},
    [H5_CHECKPOINT] = {TABLE(DISC_COLUMNS), TABLE(SPRING_COLUMNS), TABLE(CHECKPOINT_COLUMNS)},
    [H5_DIAGNOSTICS] = {TABLE(PERIOD_COLUMNS), TABLE(STRUCTURE_COLUMNS)},
};

const h5_column *h5_schema_column(h5_file_kind kind, const char *name)
{
    for (int t = 0; t < 3; t++)
        for (int k = 0; k < KIND_TABLES[kind][t].n; k++) {
            const h5_column *c = &KIND_TABLES[kind][t].columns[k];
            if ((c->files >> kind & 1u) && !strcmp(c->name, name)) return c;
        }
    SC_CHECK(0, "h5_schema: no dataset '%s' in the %s schema", name, H5_FILES[kind].key);
    return NULL;
}

#define PROVENANCE(opt)                                                                        \
    {"schema", "str", 0, "schema name"}, {"schema_version", "int", 0, "schema version"},         \
        {"code_version", "str", 0, "shearcell version"},                                        \
        {"code_revision", "str", 0, "git describe of the build that wrote the file"},          \
        {"config", "str", opt, "the run's configuration as INI (every key)"}

static const h5_attribute TIMESERIES_ATTRS[] = {
    PROVENANCE(0),
    {"mode", "str", 0, "steady or oscillatory"},
    {"J", "float", 0, "viscous number (steady) or peak J (oscillatory)"},
    {"gamma0", "float", 0, "strain amplitude (0 in steady shear)"},
    {"omega", "float", 0, "angular frequency (eta_f^-1 P_ext)"},
    {"gdot0", "float", 0, "imposed (peak) shear rate"},
    {"mu_p", "float", 0, "interparticle friction coefficient"},
    {"n_discs", "int", 0, "flowing discs N"},
    {"length_x", "float", 0, "cell length L_x (d)"},
    {"pre_shear_end_time", "float", 0, "first time of the measured window"},
    {"measure_end_time", "float", 0, "last sample time of the run (of the window after run.equilibrate)"},
    {"dt", "float", 0, "time step"},
    {"steps_per_sample", "int", 0, "steps between samples"},
    {"samples_per_period", "int", 0, "samples per period (0 in steady shear)"},
    {"sample_strain", "float", 0, "strain between samples in steady shear (0 in oscillatory)"},
    {"n_fabric_bins", "int", 0, "contact-angle bins of the fabric columns"},
    {"bulk_margin", "float", 0, "bulk region: wall layers of this many d excluded"},
    {"pressure_step_factor", "float", 0, "run.pressure_step_factor"},
    {"pressure_step_strain", "float", 0, "run.pressure_step_strain"},
    {"equilibrate", "int", 1, "1 in a run.equilibrate run"},
    {"equilibrated", "int", 1, "run.equilibrate: 1 when the drift test passed"},
    {"equilibration_strain", "float", 1, "run.equilibrate: absolute strain before the window"},
    {"equilibration_tests", "int", 1, "run.equilibrate: drift tests made"},
    {"equilibration_reason", "str", 1, "run.equilibrate: what failed at the cap (\"\" when steady)"},
    {"start_from", "str", 1, "system.start_from: the checkpoint the state came from"},
    {"start_from_revision", "str", 1, "its code revision"},
    {"start_from_config", "str", 1, "its configuration"},
    {"start_from_step", "int", 1, "its step"},
    {"start_from_strain", "float", 1, "its absolute strain"},
};

static const h5_attribute SNAPSHOT_ATTRS[] = {
    PROVENANCE(0),
    {"index", "int", 0, "snapshot number (-1: a fault dump)"},
    {"time", "float", 0, "time since shear start"},
    {"step", "int", 0, "steps since shear start"},
    {"strain", "float", 0, "absolute strain"},
    {"gamma", "float", 0, "imposed strain gamma(t)"},
    {"gdot", "float", 0, "imposed shear rate"},
    {"phase", "float", 0, "omega t mod 2 pi (0 in steady shear)"},
    {"length_x", "float", 0, "cell length L_x"},
    {"y_bottom", "float", 0, "bottom wall reference line"},
    {"y_top", "float", 0, "top wall reference line"},
    {"H", "float", 0, "wall separation"},
    {"X_bottom", "float", 0, "bottom wall x displacement"},
    {"X_top", "float", 0, "top wall x displacement"},
    {"n_discs", "int", 0, "flowing discs N"},
    {"n_wall_bottom", "int", 0, "bottom wall discs"},
    {"n_wall_top", "int", 0, "top wall discs"},
    {"n_total", "int", 0, "rows of /discs"},
    {"n_contacts", "int", 0, "rows of /contacts (-1: none written)"},
    {"fault", "str", 1, "fault dumps only: what went wrong"},
};

static const h5_attribute CHECKPOINT_ATTRS[] = {
    PROVENANCE(0),
    {"step", "int", 0, "steps done"},
    {"time", "float", 0, "time of the state"},
    {"strain", "float", 0, "absolute strain of the state"},
    {"n_samples", "int", 0, "rows of the time series that belong to the state"},
    {"n_discs", "int", 0, "flowing discs N"},
    {"n_history", "int", 0, "rows of /history"},
    {"n_ranks", "int", 0, "ranks of the run that wrote it (any number may read it)"},
};

static const h5_attribute DIAGNOSTICS_ATTRS[] = {
    PROVENANCE(0),
    {"length_x", "float", 0, "cell length L_x"},
    {"omega", "float", 0, "angular frequency"},
    {"samples_per_period", "float", 0, "samples per period (0 in steady shear)"},
};

static const struct {
    const h5_attribute *a;
    int n;
} KIND_ATTRS[H5_N_KINDS] = {
    [H5_TIMESERIES] = TABLE(TIMESERIES_ATTRS),
    [H5_SNAPSHOT] = TABLE(SNAPSHOT_ATTRS),
    [H5_CHECKPOINT] = TABLE(CHECKPOINT_ATTRS),
    [H5_DIAGNOSTICS] = TABLE(DIAGNOSTICS_ATTRS),
};

static void json_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') fprintf(out, "\\%c", *s);
        else if ((unsigned char)*s < 0x20) fprintf(out, "\\u%04x", *s);
        else fputc(*s, out);
    }
    fputc('"', out);
}

static void json_column(FILE *out, const h5_column *c)
{
    static const char *types[] = {"f64", "i64", "i8"};
    fprintf(out, "{\"name\": ");
    json_string(out, c->name);
    fprintf(out, ", \"type\": \"%s\", \"cols\": ", types[c->type]);
    if (c->cols == H5_COLS_FABRIC) fprintf(out, "\"n_fabric_bins\"");
    else if (c->cols == SHAPED) fprintf(out, "\"shaped\"");
    else fprintf(out, "%d", c->cols);
    fprintf(out, ", \"units\": ");
    json_string(out, c->units);
    fprintf(out, ", \"description\": ");
    json_string(out, c->description);
    fprintf(out, ", \"optional\": %s, \"once\": %s}", c->files & H5_OPTIONAL ? "true" : "false",
            c->files & H5_ONCE ? "true" : "false");
}

void h5_schema_print_json(FILE *out)
{
    fprintf(out, "{\n  \"code_version\": \"%s\",\n  \"files\": {", SHEARCELL_VERSION);
    for (int kind = 0; kind < H5_N_KINDS; kind++) {
        const h5_file_spec *f = &H5_FILES[kind];
        fprintf(out, "%s\n    \"%s\": {\n      \"schema\": \"%s\", \"version\": %d, \"file\": \"%s\",\n",
                kind ? "," : "", f->key, f->schema, f->version, f->file);
        fprintf(out, "      \"attributes\": [");
        for (int k = 0; k < KIND_ATTRS[kind].n; k++) {
            const h5_attribute *a = &KIND_ATTRS[kind].a[k];
            fprintf(out, "%s\n        {\"name\": \"%s\", \"kind\": \"%s\", \"optional\": %s, \"description\": ",
                    k ? "," : "", a->name, a->kind, a->optional ? "true" : "false");
            json_string(out, a->description);
            fprintf(out, "}");
        }
        fprintf(out, "\n      ],\n      \"datasets\": [");
        int first = 1;
        for (int t = 0; t < 3; t++)
            for (int k = 0; k < KIND_TABLES[kind][t].n; k++) {
                const h5_column *c = &KIND_TABLES[kind][t].columns[k];
                if (!(c->files >> kind & 1u)) continue;
                fprintf(out, "%s\n        ", first ? "" : ",");
                json_column(out, c);
                first = 0;
            }
        fprintf(out, "\n      ]\n    }");
    }
    fprintf(out, "\n  }\n}\n");
}
