/* run.h: the shear run, sampling schedule, progress and output. */
#ifndef SHEARCELL_RUN_H
#define SHEARCELL_RUN_H

#include "sim.h"
#include "timeseries_io.h"

typedef struct {
    double loop_seconds;
    long long steps;
    double particle_steps_per_second;
} run_stats;

/* Shears from t = 0 to the last sample; rank 0 appends rows to tw (others
 * pass NULL).  Returns 0 or an exit code, the same on every rank. */
int run_shear(simulation *s, timeseries_writer *tw, const char *out_dir, run_stats *stats);

#endif
