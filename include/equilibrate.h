/* equilibrate.h: run.equilibrate, pre-shear until the trailing window
 * passes the steady-state test (docs/model.md "Automatic equilibration").
 *
 * The test is shearcell-post's (post/shearcell_post/steady.py): OLS drift
 * of block means of H, phi and the bulk P at alpha = 0.01, at least
 * EQUIL_MIN_BLOCKS blocks, and |<P> - P_ext| <= max(3 err, 0.01).  No MPI:
 * every rank feeds the same globally reduced sample values, so every rank
 * takes the same decision at the same sample. */
#ifndef SHEARCELL_EQUILIBRATE_H
#define SHEARCELL_EQUILIBRATE_H

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "shear.h"

#define EQUIL_ALPHA 0.01
#define EQUIL_MIN_BLOCKS 4
#define EQUIL_P_Z 3.0
#define EQUIL_P_TOL 0.01
#define EQUIL_N_Q 3 /* H, phi, P */
/* A drift below these fractions of the mean counts as none whatever its t
 * (H, phi, P; docs/model.md "Automatic equilibration": a packing that retraces
 * itself each period has block errors of 1e-8 and fails the t-test alone). */
#define EQUIL_DRIFT_TOL_H 1e-4
#define EQUIL_DRIFT_TOL_PHI 1e-4
#define EQUIL_DRIFT_TOL_P 1e-3

/* steady.py's drift_test of one quantity. */
typedef struct {
    double mean;      /* over all samples */
    double block_err; /* std(block means, ddof 1)/sqrt(nb); NaN with one block */
    double drift, drift_err, t_ratio, t_crit; /* NaN with fewer than EQUIL_MIN_BLOCKS blocks */
    double tol;                               /* rel_tol |mean|: a smaller |drift| passes */
    int n_blocks, ok;
} equil_drift;

/* Block b is samples [edges[b], edges[b + 1]) of values/times (n samples);
 * ok when t_ratio <= t_crit or |drift| <= rel_tol |mean|. */
void equil_drift_test(const double *values, const double *times, int64_t n, const int64_t *edges, int nb,
                      double alpha, double rel_tol, equil_drift *out);
/* steady.py's pressure_test: 1 when |mean - p_ext| <= max(z err, tol p_ext);
 * *limit gets the bound (a non-finite err fails). */
int equil_pressure_ok(double mean, double err, double p_ext, double *limit);

/* One test of a window. */
typedef struct {
    equil_drift q[EQUIL_N_Q];
    double p_limit;
    int p_ok, ok;
} equil_test;

typedef struct {
    /* the plan, from the configuration and schedule */
    int oscillatory;
    int64_t window;      /* W: samples in the measured window (run.strain) */
    int64_t n_min_pre;   /* samples of run.pre_strain: compaction only before this one */
    int64_t first_start; /* window start of the first test */
    int64_t every;       /* samples between tests (>= W/4; whole periods or error blocks) */
    int64_t last_start;  /* window start of the last test (run.pre_strain_max reached) */
    int nb;
    int64_t *edges;      /* nb + 1 drift-block edges within the window */
    int64_t steps_per_sample;
    double dt;
    /* the state (in the checkpoint) */
    double *ring;        /* EQUIL_N_Q x window: sample k's values at k % window */
    int64_t n_seen;      /* samples fed so far */
    int decided, equilibrated, n_tests;
    int64_t window_start; /* the measured window, once decided */
    /* the last test, for the progress line and the messages */
    equil_test last;
    int have_last, tested_now;
    double *scratch;     /* window values and times of one test */
} equilibrator;

/* Adds to errs what makes run.equilibrate impossible: run.pre_strain_max
 * below run.pre_strain, a window of fewer than EQUIL_MIN_BLOCKS drift
 * blocks, a pressure step.  Nothing when run.equilibrate is off. */
void equil_validate(const sc_config *c, config_errors *errs);
/* The plan for configuration c with schedule sc (shear_schedule_init's), no sample seen. */
equilibrator *equil_create(const sc_config *c, const shear_schedule *sc);
void equil_free(equilibrator *e);
/* The schedule the run follows: until a decision, that of a window
 * starting at last_start (the rows from there on are flagged measuring
 * as they come); once decided, the measured window's. */
void equil_schedule(const equilibrator *e, shear_schedule *sc);
/* Sample number n_seen: H, phi, P.  Returns 1 when this sample completes
 * the measured window (decided now: the run ends with it), else 0. */
int equil_add(equilibrator *e, double H, double phi, double P);
/* 1 when this sample (the last fed) completed a tested window. */
int equil_tested_now(const equilibrator *e);
/* Start of the next test's window, or -1 once decided. */
int64_t equil_next_start(const equilibrator *e);
/* What fails in the last test ("H drifts (t = 3.1, limit 4.6); ..."), or "" when it passed. */
void equil_failures(const equilibrator *e, char *out, size_t n);
/* The last test in short: its first failure ("H drift t=3.1 (limit 4.6)") or "passed". */
void equil_summary(const equilibrator *e, char *out, size_t n);
/* The progress-line text, e.g. "  equil[3]: H drift t=3.1 (limit 4.6), next test at strain 6.2". */
void equil_progress(const equilibrator *e, const shear_schedule *sc, char *out, size_t n);

/* Checkpoint state: the last min(n_seen, window) samples of quantity q in
 * order (rows of equil_saved_rows), and the restore from them.  Restore
 * returns 0, or 1 with a message when the saved window does not fit this
 * configuration (run.strain changed before the decision). */
int64_t equil_saved_rows(const equilibrator *e);
void equil_copy_rows(const equilibrator *e, int q, double *out);
int equil_restore(equilibrator *e, int64_t window, int64_t n_seen, int decided, int equilibrated, int n_tests,
                  int64_t window_start, double *const rows[EQUIL_N_Q], int64_t n_rows, char *msg, size_t msg_len);

#endif
