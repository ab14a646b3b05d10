/* snapshot_io.h: parallel HDF5 snapshots of the discs (and optionally the
 * contact network) plus the XDMF sidecar that ParaView opens as a time
 * series.  Layout, units and version: docs/hdf5-schema.md. */
#ifndef SHEARCELL_SNAPSHOT_IO_H
#define SHEARCELL_SNAPSHOT_IO_H

#include <stdint.h>

#include "sim.h"

#define SNAPSHOT_XDMF_NAME "snapshots.xdmf"

/* The snapshots written so far (for the XDMF collection; kept in the checkpoint). */
typedef struct {
    int n, cap;
    int64_t *index;
    double *time;
    int64_t n_total;   /* rows of /discs (flowing and wall discs) */
    int64_t *n_contacts; /* rows of /contacts (-1: none written) */
} snapshot_catalog;

void snapshot_catalog_free(snapshot_catalog *c);
void snapshot_catalog_add(snapshot_catalog *c, int64_t index, double time, int64_t n_contacts);

/* Collective: writes DIR/snapshot_INDEX.h5 (atomically) with the state after
 * s->step steps; adds it to the catalog and rewrites DIR/snapshots.xdmf
 * (rank 0).  *bytes gets the payload size.  Returns 0 or EXIT_RUNTIME on
 * every rank. */
int snapshot_write(simulation *s, const char *dir, int64_t index, snapshot_catalog *cat,
                   double *bytes);
/* Collective fault dump: DIR/fault-snapshot.h5, same schema as a snapshot
 * (index -1, root attribute `fault` = note), not listed in the catalog or
 * the XDMF.  Works on a broken state (NaN positions); returns 0 or
 * EXIT_RUNTIME on every rank. */
#define SNAPSHOT_FAULT_NAME "fault-snapshot.h5"
int snapshot_write_fault(simulation *s, const char *dir, const char *note);
/* Rank 0: rewrites the XDMF collection for the catalog (atomic rename). */
int snapshot_write_xdmf(const char *dir, const snapshot_catalog *cat);

#endif
