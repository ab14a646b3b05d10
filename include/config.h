/* config.h: the run configuration, its keys, defaults and validation.
 *
 * One table (config.c) lists every key: section, name, type, default,
 * allowed range and description.  Parsing collects every problem (unknown
 * key, duplicate, malformed number, out of range) and reports them at once. */
#ifndef SHEARCELL_CONFIG_H
#define SHEARCELL_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#include "diagnostics_config.h"

#define SC_PATH_MAX 1024 /* path keys: bytes including the terminating 0 */

typedef enum { SHEAR_STEADY = 0, SHEAR_OSCILLATORY = 1 } shear_mode;
typedef enum { SCHEME_OVERDAMPED = 0, SCHEME_LUBRICATION = 1 } integrator_scheme;

typedef struct {
    /* [system] */
    int64_t n_discs;
    double length_x;
    double polydispersity;
    int64_t seed;
    double phi_start; /* 0 = estimate from the reference law at shear.J */
    char start_from[SC_PATH_MAX]; /* another run's checkpoint to start from ("" = new packing) */
    /* [contact] */
    double kn_over_P;
    double kt_over_kn;
    double mu_p;
    /* [fluid] */
    double phi0;
    /* [shear] */
    shear_mode mode;
    double J;
    double gamma0;
    /* [integrator] */
    integrator_scheme scheme;
    double dt_over_t0;
    double skin;
    double stokes;    /* scheme 2: St = rho gdot_0 d^2 / eta_f */
    double lub_hmin;  /* scheme 2: lubrication regularised below this gap */
    double lub_hmax;  /* scheme 2: lubrication cut off beyond this gap */
    double lub_tol;   /* scheme 2: the velocity solve's error bound, over gdot_0 d */
    /* [run] */
    double pre_strain;
    double strain;
    int equilibrate;       /* pre-shear until the trailing window is steady (equilibrate.h) */
    double pre_strain_max; /* run.equilibrate: cap of the pre-shear */
    int64_t samples_per_period;
    double sample_strain;
    int pre_shear_compaction; /* fluid y-velocity follows the walls during pre-shear */
    double progress_seconds;
    /* [measure] */
    double bulk_margin;
    int64_t fabric_bins;
    /* [pressure] a step of the imposed pressure (docs/model.md) */
    double pressure_step_factor; /* P_ext after the step over P_ext before (1: no step) */
    double pressure_step_strain; /* absolute strain of the step (0: none) */
    /* [safety] */
    double max_overlap;
    /* [output] */
    char dir[SC_PATH_MAX];
    double snapshot_strain;   /* absolute strain between snapshots (0: none) */
    int contacts;             /* snapshots also hold the contact network */
    double checkpoint_minutes;/* wall minutes between checkpoints (0: only at the end and on signals) */
    /* [diagnostics] (docs/diagnostics.md) */
    sc_diag_config diag;
} sc_config;

/* Error list filled by parsing and validation; each entry is one line. */
typedef struct {
    char **lines;
    int count;
} config_errors;

void config_set_defaults(sc_config *c);
/* Parses INI text (may be NULL for "defaults only") then applies overrides
 * ("section.key=value").  Every problem is appended to errs. */
void config_parse(sc_config *c, const char *ini_text, const char *source_name,
                  char **overrides, int n_overrides, config_errors *errs);
/* Cross-checks that need several keys or the rank count. */
void config_validate(const sc_config *c, int n_ranks, config_errors *errs);
/* The configuration as INI text, every key, defaults filled in (malloc'd). */
char *config_to_ini(const sc_config *c);
/* The first key a restart may not change whose values differ between a and b, as
 * "section.key = A vs key = B" into out; returns 1, or 0 when they agree. */
int config_first_difference(const sc_config *a, const sc_config *b, char *out, size_t n);
/* Whether a restart may set "section.key=value" (the key table's column: how far to
 * run and what to write); 0 for any other or unknown key. */
int config_restart_may_set(const char *assignment);
/* The keys a restart may set, from the key table, as "run.strain, ..., output.*" (a section
 * whose every key may be set is written section.*) into out. */
void config_restart_keys(char *out, size_t n);
/* Help text listing every key with its default and range (malloc'd). */
char *config_help(void);
void config_errors_add(config_errors *errs, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
void config_errors_free(config_errors *errs);

/* Derived physical constants (units d = P_ext = eta_f = 1). */
double config_kn(const sc_config *c);
double config_zeta(const sc_config *c);          /* 3 pi eta_f / (1 - phi0) */
double config_t0(const sc_config *c);            /* zeta / k_n */
double config_interaction_range(const sc_config *c); /* max a_i + a_j */
double config_halo_width(const sc_config *c);    /* range + skin */
double config_phi_start(const sc_config *c);

#define DT_OVER_T0_MAX 0.3

#endif
