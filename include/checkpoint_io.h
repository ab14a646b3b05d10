/* checkpoint_io.h: the complete state of a run in one HDF5 file, written
 * atomically (temporary name, fsync, rename) and read back with every
 * dataset's shape, type, finiteness and checksum verified.
 * Layout and policy: docs/checkpoint.md. */
#ifndef SHEARCELL_CHECKPOINT_IO_H
#define SHEARCELL_CHECKPOINT_IO_H

#include <hdf5.h>
#include <stddef.h>
#include <stdint.h>

#include "sim.h"
#include "snapshot_io.h"

#define CHECKPOINT_NAME "checkpoint.h5"

/* Collective: writes DIR/checkpoint.h5 for the state after s->step steps
 * (a sample boundary; n_rows samples are in the time series).  The old
 * checkpoint stays until the new one is complete.  Returns 0 or EXIT_RUNTIME. */
int checkpoint_write(simulation *s, const char *dir, int64_t n_rows, const snapshot_catalog *cat,
                     double *bytes);

typedef struct {
    hid_t file; /* open after checkpoint_read: the discs and springs stay in it */
    int version; /* schema_version of the file (1 or 2: h5_schema.c) */
    char *config_ini, *code_revision;
    int64_t step, n_rows, n_discs, n_hist;
    double strain; /* absolute strain of the saved state */
    int n_wall[2];
    double wall_y[2], wall_X[2], wall_vx[2], wall_vy[2];
    double *wall_diam[2];
    snapshot_catalog cat;
    /* run.equilibrate's state (/equilibrate, only in such runs) */
    int eq_present, eq_decided, eq_equilibrated, eq_n_tests;
    int64_t eq_window, eq_n_seen, eq_window_start, eq_n_rows;
    double *eq_rows[EQUIL_N_Q];
} checkpoint_data;

/* Reads and checks the whole file (every rank, read-only, no messages), in
 * rounds of a bounded number of rows: the discs and springs are not kept
 * (checkpoint_restore reads them again from the open file).  Returns 0, or
 * 1 with a message naming the file and the problem. */
int checkpoint_read(const char *path, checkpoint_data *cd, char *msg, size_t msg_len);
/* Checks that cd fits configuration c (counts, schedule); 0 or 1 with a message. */
int checkpoint_check_config(const checkpoint_data *cd, const sc_config *c, char *msg, size_t msg_len);
void checkpoint_data_free(checkpoint_data *cd);
/* system.start_from (path): checks that the checkpoint cd can start a new run
 * of configuration c, i.e. that the keys fixing the discs and walls
 * (system.n_discs, length_x, polydispersity) agree; 0, or 1 with a message
 * naming the key, both values and the file. */
int checkpoint_check_source(const checkpoint_data *cd, const char *path, const sc_config *c, char *msg,
                            size_t msg_len);
/* Builds this rank's state from cd as the start of a new run of c: discs,
 * velocities, springs and walls as saved, at step 0 of c's schedule. */
void checkpoint_start_from(simulation *s, const sc_config *c, const checkpoint_data *cd);
/* Builds this rank's state from cd (c: the configuration to continue with),
 * reading its discs and springs in rounds and keeping its strip's. */
void checkpoint_restore(simulation *s, const sc_config *c, const checkpoint_data *cd);

#endif
