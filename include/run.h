/* run.h: the shear run, sampling schedule, progress and output. */
#ifndef SHEARCELL_RUN_H
#define SHEARCELL_RUN_H

#include "sim.h"
#include "timeseries_io.h"

#include "snapshot_io.h"

typedef struct {
    double loop_seconds;
    long long steps;
    double particle_steps_per_second;
    /* output written by the loop (rank 0's wall time of the collective writes) */
    int n_snapshots, n_checkpoints;
    double snapshot_bytes, snapshot_seconds, checkpoint_bytes, checkpoint_seconds;
    long long lub_iterations; /* scheme 2: CG iterations of the loop's velocity solves, summed */
    int lub_max_iterations;   /* and the most in one step */
} run_stats;

/* Shears from step s->step (0, or a checkpoint's step) to the last sample;
 * rank 0 appends rows to tw (others pass NULL).  Snapshots every
 * output.snapshot_strain (listed in cat), checkpoints every
 * output.checkpoint_minutes, at the end, and on SIGTERM/SIGUSR1 (then
 * returns EXIT_CHECKPOINTED).  Returns 0 or an exit code, the same on
 * every rank. */
/* Collective, after sim_step returned EXIT_NUMERICAL: writes
 * OUT_DIR/fault-snapshot.h5 (snapshot schema) and, on rank 0, the line
 * naming the step and absolute strain (shearing) or the preparation. */
void run_fault_dump(simulation *s, const char *out_dir, long long step, int shearing);
int run_shear(simulation *s, timeseries_writer *tw, const char *out_dir, snapshot_catalog *cat,
              run_stats *stats);

#endif
