/* diagnostics_run.h: the optional [diagnostics] inside the shear loop
 * (docs/diagnostics.md).  Rank 0 computes from gid-sorted gathers and
 * writes OUTPUT_DIR/diagnostics.h5 and the psi_6 columns of timeseries.h5;
 * every call is collective.  With every diagnostic off, diag_run_create
 * returns NULL and the loop calls nothing else: no cost. */
#ifndef SHEARCELL_DIAGNOSTICS_RUN_H
#define SHEARCELL_DIAGNOSTICS_RUN_H

#include <stdint.h>

#include "measure.h"
#include "sim.h"
#include "timeseries_io.h"

#define DIAGNOSTICS_FILE "diagnostics.h5"

typedef struct diag_run diag_run;

/* NULL when every diagnostic is off.  tw: rank 0's time series (NULL elsewhere). */
diag_run *diag_run_create(simulation *s, timeseries_writer *tw, const char *out_dir);
/* At the sample of step n (n % steps_per_sample == 0; s->step == n + 1, the
 * positions after that step), before its time-series row is appended.
 * Returns 0 or EXIT_RUNTIME, the same on every rank. */
int diag_run_sample(diag_run *dg, simulation *s, timeseries_writer *tw, int64_t n,
                    const sample_values *sv, double gdot);
/* Right after snapshot `index` was written at this sample. */
int diag_run_snapshot(diag_run *dg, simulation *s, int64_t index);
/* Rank 0: the last period's live values for the progress line ("" if none). */
const char *diag_run_progress(const diag_run *dg);
/* Writes the phase averages, closes the file and frees dg (NULL is fine). */
int diag_run_finish(diag_run *dg, simulation *s);

#endif
