/* timeseries_io.h: the sampled observables in timeseries.h5 (rank 0 only).
 * Layout and units: docs/hdf5-schema.md. */
#ifndef SHEARCELL_TIMESERIES_IO_H
#define SHEARCELL_TIMESERIES_IO_H

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "h5_schema.h"
#include "shear.h"

#define TIMESERIES_BLOCK 64 /* rows buffered between writes */

/* One sample: a member per scalar column (TIMESERIES_SCALARS, h5_schema.h),
 * the measuring flag and the fabric rows (n_fabric_bins each). */
#define TIMESERIES_MEMBER(name, units, what) double name;
typedef struct {
    TIMESERIES_SCALARS(TIMESERIES_MEMBER)
    int measuring;
    const double *fabric_count, *fabric_fn, *fabric_ft;
} timeseries_row;
#undef TIMESERIES_MEMBER

typedef struct timeseries_writer timeseries_writer;

/* Creates the file (fails if it exists); returns NULL with a message on error. */
timeseries_writer *timeseries_create(const char *path, const sc_config *c, const shear_schedule *s,
                                     const char *config_ini);
/* Restart: opens an existing time series (schema checked), keeps its first
 * n_keep rows, drops any later ones (written after the checkpoint) and
 * updates the config and measure_end_time attributes.  NULL with msg set;
 * *io_error is 1 when the cause is the disk (under 1 MiB free: refused
 * before anything is changed; or a write failed), 0 for a refused file. */
timeseries_writer *timeseries_open_append(const char *path, int64_t n_keep, const sc_config *c,
                                          const shear_schedule *s, const char *config_ini,
                                          char *msg, size_t msg_len, int *io_error);
/* system.start_from: records the run the state came from as root attributes
 * (start_from, start_from_revision, start_from_config, start_from_step,
 * start_from_strain).  0 or -1. */
int timeseries_set_source(timeseries_writer *w, const char *path, const char *revision, const char *config_ini,
                          long long step, double strain);
/* run.equilibrate's decision: flushes, sets `measuring` = 1 on rows
 * [first, end) (the earlier rows stay 0), pre_shear_end_time and
 * measure_end_time to the window's first and last sample times, and the
 * attributes equilibrated (0/1), equilibration_strain (absolute strain
 * before the window), equilibration_tests and equilibration_reason (what
 * failed at the cap; "" when steady).  0 or -1. */
int timeseries_mark_window(timeseries_writer *w, int64_t first, int64_t end, double t_first, double t_last,
                           int equilibrated, double strain, int n_tests, const char *reason);
/* The `config` attribute of an existing time series (malloc'd), or NULL. */
char *timeseries_read_config(const char *path);
/* Optional float64 columns (diagnostics, docs/hdf5-schema.md), registered
 * after create/open_append and before the next append: a reopened file
 * keeps an existing column's rows up to the checkpoint, a new column gets
 * NaN for the rows already written.  Returns the column index or -1. */
int timeseries_add_column(timeseries_writer *w, const char *name); /* a column of the schema */
/* Value of an added column for the next appended row (NaN when not set). */
void timeseries_set_column(timeseries_writer *w, int col, double v);
int timeseries_append(timeseries_writer *w, const timeseries_row *row);
int timeseries_flush(timeseries_writer *w);
int timeseries_close(timeseries_writer *w);

#endif
