/* h5_schema.h: THE HDF5 SCHEMA.  Every file kind shearcell writes (its
 * schema name and version) and the tables of its datasets: name, type,
 * columns, units, description, and for the tables written in rounds the
 * row record the writers redistribute.  The writers (timeseries_io.c,
 * snapshot_io.c, checkpoint_io.c, diagnostics_run.c) and the checkpoint
 * reader take names, types, units and descriptions from here, the XDMF
 * sidecar its attributes; `bin/shearcell --print-schema` prints it all as
 * JSON, which post/shearcell_post/schema.json holds for the Python reader
 * (tests/python/test_schema.py checks that the two and the files agree).
 * docs/hdf5-schema.md explains the files around these tables. */
#ifndef SHEARCELL_H5_SCHEMA_H
#define SHEARCELL_H5_SCHEMA_H

#include <hdf5.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum { H5_TIMESERIES, H5_SNAPSHOT, H5_CHECKPOINT, H5_DIAGNOSTICS, H5_N_KINDS } h5_file_kind;

typedef struct {
    const char *key;    /* in --print-schema */
    const char *schema; /* root attribute `schema` */
    int version;        /* root attribute `schema_version` */
    const char *file;   /* file name in the run directory (snapshots: a pattern) */
} h5_file_spec;
extern const h5_file_spec H5_FILES[H5_N_KINDS];

/* Root attributes every file carries: schema, schema_version, code_version,
 * code_revision and the run's configuration as INI (`config`). */
void h5_write_provenance(hid_t file, h5_file_kind kind, const char *config_ini);

/* Stored value types: little-endian in the file, native in memory.  H5_I8
 * values sit in a record as int64 and are narrowed when written. */
enum { H5_F64, H5_I64, H5_I8 };
hid_t h5_file_type(int type);
hid_t h5_mem_type(int type);

#define H5_COLS_FABRIC (-1) /* columns: the run's n_fabric_bins */

typedef struct {
    const char *name; /* path below the file's root, e.g. "discs/position" */
    int type;         /* H5_F64, H5_I64, H5_I8 */
    int cols;         /* 0: one value a row (1-D), else columns (2-D) */
    size_t offset;    /* of the first value in the row record (tables written in rounds) */
    unsigned files;   /* 1 << kind of each file kind that holds it, | H5_OPTIONAL, H5_ONCE */
    const char *units, *description;
} h5_column;

/* The name after the last '/' (the dataset's name in its group). */
const char *h5_column_leaf(const h5_column *c);

#define H5_OPTIONAL (1u << 8) /* only some runs write it (a diagnostic's time-series column) */
#define H5_ONCE (1u << 9)     /* written once per file, not a row per record (a time series' bin edges) */
#define H5_IN_SNAPSHOT (1u << H5_SNAPSHOT)
#define H5_IN_CHECKPOINT (1u << H5_CHECKPOINT)

/* A row record and its column table from one list X(name, ctype, type,
 * cols, files, units, description): the record has a member `ctype
 * name[cols or 1]`, the table one h5_column per line. */
#define H5_ROW_MEMBER(name, ctype, type, cols, files, units, what) ctype name[(cols) > 0 ? (cols) : 1];
#define H5_ROW_COLUMN(group, row, name, ctype, type, cols, files, units, what) \
    {group "/" #name, type, cols, offsetof(row, name), files, units, what},

/* /discs of snapshots and checkpoints: one row a disc, sorted by id.  Rows
 * are written in rounds of ids (h5_par.h) from these records. */
#define DISC_DATASETS(X)                                                                                    \
    X(gid, int64_t, H5_I64, 0, H5_IN_SNAPSHOT | H5_IN_CHECKPOINT, "1",                                      \
      "global id: flowing discs 0..N-1, then bottom wall, then top wall (row = id)")                        \
    X(position, double, H5_F64, 2, H5_IN_SNAPSHOT | H5_IN_CHECKPOINT, "d",                                  \
      "centre (x, y); x wrapped into [0, L_x) in snapshots, unwrapped in checkpoints (as in memory)")      \
    X(velocity, double, H5_F64, 2, H5_IN_SNAPSHOT | H5_IN_CHECKPOINT, "d P_ext/eta_f",                      \
      "velocity (vx, vy) during the last step")                                                             \
    X(angular_velocity, double, H5_F64, 0, H5_IN_SNAPSHOT | H5_IN_CHECKPOINT, "P_ext/eta_f",                \
      "angular velocity during the last step, counter-clockwise positive (0 for wall discs)")              \
    X(diameter, double, H5_F64, 0, H5_IN_SNAPSHOT | H5_IN_CHECKPOINT, "d", "disc diameter 2 a_i")          \
    X(wall, int64_t, H5_I8, 0, H5_IN_SNAPSHOT, "1", "0: flowing disc, 1: bottom wall disc, 2: top wall disc")
typedef struct {
    DISC_DATASETS(H5_ROW_MEMBER)
} disc_row;

/* /contacts of snapshots (contacts = true): one row a contact. */
#define CONTACT_DATASETS(X)                                                                                 \
    X(pairs, int64_t, H5_I64, 2, H5_IN_SNAPSHOT, "1",                                                       \
      "global ids (i, j) of discs in contact, i < j, rows sorted by (i, j)")                                \
    X(normal_force, double, H5_F64, 0, H5_IN_SNAPSHOT, "P_ext d", "normal force magnitude k_n delta (repulsive)") \
    X(tangential_force, double, H5_F64, 0, H5_IN_SNAPSHOT, "P_ext d",                                       \
      "signed tangential force -k_t xi on i along t = (-n_y, n_x), n from i to j")                         \
    X(sliding, int64_t, H5_I8, 0, H5_IN_SNAPSHOT, "1",                                                      \
      "1 where the spring is at the Coulomb limit k_t |xi| = mu_p k_n delta")
typedef struct {
    CONTACT_DATASETS(H5_ROW_MEMBER)
} contact_row;

/* /history of checkpoints: the tangential springs, one row a spring. */
#define SPRING_DATASETS(X)                                                                                  \
    X(owner, int64_t, H5_I64, 0, H5_IN_CHECKPOINT, "1", "global id of the flowing disc holding the spring (sorted)") \
    X(partner, int64_t, H5_I64, 0, H5_IN_CHECKPOINT, "1", "global id of the partner (sorted within an owner)")     \
    X(xi, double, H5_F64, 0, H5_IN_CHECKPOINT, "d", "tangential spring xi of the contact, seen from the owner")
typedef struct {
    SPRING_DATASETS(H5_ROW_MEMBER)
} spring_row;

extern const h5_column DISC_COLUMNS[], CONTACT_COLUMNS[], SPRING_COLUMNS[];
extern const int N_DISC_COLUMNS, N_CONTACT_COLUMNS, N_SPRING_COLUMNS;

/* Bytes one row of a table takes in a file of that kind (the writers' payload reports). */
size_t h5_row_bytes(const h5_column *columns, int n_columns, h5_file_kind kind);

/* timeseries.h5: the scalar columns, one row a sample, in this order
 * (X(name, units, description)); timeseries_row (timeseries_io.h) has one
 * member each. */
#define TIMESERIES_SCALARS(X)                                                                     \
    X(time, "eta_f/P_ext", "time since shear start (pre-shear included)")                         \
    X(gamma, "1", "imposed strain gamma(t)")                                                      \
    X(gdot, "P_ext/eta_f", "imposed shear rate gdot(t)")                                          \
    X(strain_abs, "1", "absolute strain, integral of |gdot| dt since shear start")                \
    X(sigma_xx, "P_ext", "bulk contact stress xx, tensile positive")                              \
    X(sigma_xy, "P_ext", "bulk contact stress xy (force x, branch y), tensile positive")          \
    X(sigma_yx, "P_ext", "bulk contact stress yx (force y, branch x), tensile positive")          \
    X(sigma_yy, "P_ext", "bulk contact stress yy, tensile positive")                              \
    X(P, "P_ext", "bulk pressure -sigma_yy")                                                      \
    X(phi, "1", "bulk packing fraction")                                                          \
    X(Z, "1", "contacts per disc with centre in the bulk")                                        \
    X(Z_s, "1", "sliding contacts per disc with centre in the bulk")                              \
    X(n_bulk, "1", "disc centres in the bulk region")                                             \
    X(H, "d", "wall separation y_top - y_bot")                                                    \
    X(wall_bot_fx, "P_ext d", "x force of the flowing discs on the bottom wall")                  \
    X(wall_bot_fy, "P_ext d", "y force of the flowing discs on the bottom wall")                  \
    X(wall_top_fx, "P_ext d", "x force of the flowing discs on the top wall")                     \
    X(wall_top_fy, "P_ext d", "y force of the flowing discs on the top wall")
#define TIMESERIES_COUNT_SCALAR(name, units, what) +1
enum { N_TIMESERIES_SCALARS = 0 TIMESERIES_SCALARS(TIMESERIES_COUNT_SCALAR) };
#undef TIMESERIES_COUNT_SCALAR

/* diagnostics.h5 /periods: one row a period, columns in this order. */
enum {
    PD_PERIOD, PD_SAMPLE, PD_TIME, PD_MEASURING, PD_ETA1, PD_ETA2, PD_SIG_I3I1, PD_P_MEAN, PD_P_I3I1,
    PD_MSD, PD_RETURN, PD_TRACKED, PD_D2MEAN, PD_D2MAX, PD_SIG_C1, PD_SIG_C3, PD_P_C1, PD_P_C3, PD_COUNT
};
extern const h5_column PERIOD_COLUMNS[PD_COUNT];

/* Every dataset of a file kind that is not in the tables above, by name
 * (the time series' measuring, fabric and diagnostic columns, the
 * checkpoint's walls, snapshot catalogue and equilibration state, the
 * diagnostics' periods).  NULL if name is unknown: a writer aborts then. */
const h5_column *h5_schema_column(h5_file_kind kind, const char *name);

/* Root attributes of a file kind: name, kind ("str", "int", "float"), and
 * whether every file has it (optional: only some runs write it). */
typedef struct {
    const char *name, *kind;
    int optional;
    const char *description;
} h5_attribute;

/* The whole schema as JSON (--print-schema). */
void h5_schema_print_json(FILE *out);

#endif
