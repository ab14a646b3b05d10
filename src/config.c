/* config.c: key table, INI parsing (inih), overrides and validation. */
#include "config.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

typedef enum { K_DOUBLE, K_INT, K_MODE, K_SCHEME, K_STRING, K_PATH, K_BOOL } key_type; /* K_PATH: may be empty */

typedef struct {
    const char *section, *name;
    key_type type;
    size_t offset;
    const char *default_text;
    double lo, hi;       /* allowed range for numbers */
    int lo_open, hi_open; /* 1: bound excluded */
    const char *units, *description;
    int restart_may_change; /* 1: a restart may set it (how far to run, what to write) */
} key_spec;

#define OFF(f) offsetof(sc_config, f)
#define INF HUGE_VAL
static const key_spec KEYS[] = {
    {"system", "n_discs", K_INT, OFF(n_discs), "1000", 2, 1e9, 0, 0, "1", "flowing discs N", 0},
    {"system", "length_x", K_DOUBLE, OFF(length_x), "32", 0, 1e7, 1, 0, "d", "channel length L_x (periodic in x)", 0},
    {"system", "polydispersity", K_DOUBLE, OFF(polydispersity), "0.2", 0, 1, 0, 1, "1", "diameters uniform in [1-p, 1+p]", 0},
    {"system", "seed", K_INT, OFF(seed), "1", 0, 4294967295.0, 0, 0, "1", "random seed (GSL mt19937)", 0},
    {"system", "phi_start", K_DOUBLE, OFF(phi_start), "0", 0, 0.9, 0, 0, "1", "packing fraction of the start (0: estimate from MODEL.md's phi(J))", 0},
    {"system", "start_from", K_PATH, OFF(start_from), "", 0, 0, 0, 0, "", "start from the final state in another run's checkpoint.h5 instead of a new packing (empty: new packing; docs/model.md)", 0},
    {"contact", "kn_over_P", K_DOUBLE, OFF(kn_over_P), "3e4", 1e2, 1e8, 0, 0, "1", "normal stiffness k_n / P_ext", 0},
    {"contact", "kt_over_kn", K_DOUBLE, OFF(kt_over_kn), "0.5", 0, 1, 1, 0, "1", "tangential over normal stiffness", 0},
    {"contact", "mu_p", K_DOUBLE, OFF(mu_p), "0.4", 0, 10, 0, 0, "1", "Coulomb friction between discs (0: frictionless, no tangential spring)", 0},
    {"fluid", "phi0", K_DOUBLE, OFF(phi0), "0.76", 0, 1, 0, 1, "1", "typical packing fraction in the drag law", 0},
    {"shear", "mode", K_MODE, OFF(mode), "oscillatory", 0, 0, 0, 0, "", "steady | oscillatory", 0},
    {"shear", "J", K_DOUBLE, OFF(J), "2e-2", 0, 1, 1, 0, "1", "viscous number eta_f gdot / P_ext (oscillatory: peak value)", 0},
    {"shear", "gamma0", K_DOUBLE, OFF(gamma0), "0.5", 0, 1e4, 1, 0, "1", "oscillation strain amplitude (oscillatory mode)", 0},
    {"integrator", "scheme", K_SCHEME, OFF(scheme), "overdamped", 0, 0, 0, 0, "", "overdamped | lubrication", 0},
    {"integrator", "dt_over_t0", K_DOUBLE, OFF(dt_over_t0), "0.1", 0, DT_OVER_T0_MAX, 1, 0, "1", "time step over t_0 = zeta/k_n (upper bound)", 0},
    {"integrator", "skin", K_DOUBLE, OFF(skin), "0.05", 0, 2, 1, 0, "d", "Verlet-list skin", 0},
    {"integrator", "stokes", K_DOUBLE, OFF(stokes), "0.01", 0, 0.4, 1, 0, "1", "lubrication scheme: Stokes number St = rho gdot_0 d^2/eta_f (sets the disc mass)", 0},
    {"integrator", "lub_hmin", K_DOUBLE, OFF(lub_hmin), "1e-3", 0, 0.1, 1, 0, "d", "lubrication scheme: gaps below this use the resistance at this gap", 0},
    {"integrator", "lub_hmax", K_DOUBLE, OFF(lub_hmax), "0.2", 0, 1, 1, 0, "d", "lubrication scheme: no lubrication beyond this gap (docs/lubrication.md)", 0},
    {"integrator", "lub_tol", K_DOUBLE, OFF(lub_tol), "2e-3", 0, 1, 1, 0, "gdot_0 d", "lubrication scheme: the velocity solve stops when its bound on the root mean square velocity error is below this (docs/lubrication.md)", 0},
    {"run", "pre_strain", K_DOUBLE, OFF(pre_strain), "1", 0, INF, 0, 1, "1", "absolute strain sheared before measuring (run.equilibrate: at least this much)", 0},
    {"run", "strain", K_DOUBLE, OFF(strain), "4", 0, INF, 1, 1, "1", "absolute strain measured (oscillatory: rounded up to whole periods)", 1},
    {"run", "equilibrate", K_BOOL, OFF(equilibrate), "false", 0, 0, 0, 0, "", "pre-shear until the trailing window of run.strain passes shearcell-post's steady-state test, then measure that window (docs/model.md)", 0},
    {"run", "pre_strain_max", K_DOUBLE, OFF(pre_strain_max), "100", 0, 1e6, 0, 0, "1", "run.equilibrate: absolute strain of pre-shear after which the last window is measured anyway (flagged not steady)", 0},
    {"run", "samples_per_period", K_INT, OFF(samples_per_period), "60", 4, 1e6, 0, 0, "1", "samples per oscillation period", 0},
    {"run", "sample_strain", K_DOUBLE, OFF(sample_strain), "0.01", 0, INF, 1, 1, "1", "absolute strain between samples (steady mode)", 0},
    {"run", "pre_shear_compaction", K_BOOL, OFF(pre_shear_compaction), "true", 0, 0, 0, 0, "", "during pre-shear only, the fluid's y-velocity follows the walls affinely (fast equilibration; docs/model.md)", 0},
    {"run", "progress_seconds", K_DOUBLE, OFF(progress_seconds), "10", 0, INF, 0, 1, "s", "wall seconds between progress lines (0: none)", 1},
    {"measure", "bulk_margin", K_DOUBLE, OFF(bulk_margin), "5", 0, INF, 0, 1, "d", "layers excluded next to each wall", 0},
    {"measure", "fabric_bins", K_INT, OFF(fabric_bins), "36", 1, 3600, 0, 0, "1", "contact-angle bins over [0, pi)", 0},
    {"pressure", "step_factor", K_DOUBLE, OFF(pressure_step_factor), "1", 0.1, 10, 0, 0, "P_ext", "imposed wall pressure after the step, in units of the initial P_ext (1: no step; docs/model.md)", 0},
    {"pressure", "step_strain", K_DOUBLE, OFF(pressure_step_strain), "0", 0, INF, 0, 1, "1", "absolute strain at which the pressure steps to step_factor (0: no step)", 0},
    {"safety", "max_overlap", K_DOUBLE, OFF(max_overlap), "0.1", 0, 1, 1, 1, "d", "overlap that stops the run as numerical trouble", 0},
    {"output", "dir", K_STRING, OFF(dir), "shearcell-out", 0, 0, 0, 0, "", "output directory (never overwritten without --force)", 1},
    {"output", "snapshot_strain", K_DOUBLE, OFF(snapshot_strain), "0.5", 0, INF, 0, 1, "1", "absolute strain between HDF5 snapshots + XDMF (0: no snapshots)", 1},
    {"output", "contacts", K_BOOL, OFF(contacts), "false", 0, 0, 0, 0, "", "snapshots also hold the contact network (pairs, forces, sliding)", 1},
    {"output", "checkpoint_minutes", K_DOUBLE, OFF(checkpoint_minutes), "30", 0, INF, 0, 1, "min", "wall minutes between checkpoints (0: only at the end and on SIGTERM/SIGUSR1)", 1},
    {"diagnostics", "all", K_BOOL, OFF(diag.all), "false", 0, 0, 0, 0, "", "turn every diagnostic below on (docs/diagnostics.md)", 0},
    {"diagnostics", "structure", K_BOOL, OFF(diag.structure), "false", 0, 0, 0, 0, "", "S(k), S(|k|) and g(r) of the bulk at snapshots and phase-averaged (diagnostics.h5)", 0},
    {"diagnostics", "hexatic", K_BOOL, OFF(diag.hexatic), "false", 0, 0, 0, 0, "", "psi_6 (global, local) and hexatic fraction per sample (timeseries.h5)", 0},
    {"diagnostics", "reversibility", K_BOOL, OFF(diag.reversibility), "false", 0, 0, 0, 0, "", "oscillatory: stroboscopic MSD, return fraction, D2_min per period (diagnostics.h5)", 0},
    {"diagnostics", "harmonics", K_BOOL, OFF(diag.harmonics), "false", 0, 0, 0, 0, "", "oscillatory: eta', eta'', I3/I1 of sigma and P per period, on the progress line and in diagnostics.h5", 0},
    {"diagnostics", "sk_grid", K_DOUBLE, OFF(diag.sk_grid), "0.2", 0.01, 1, 0, 0, "d", "grid spacing of the S(k) density", 0},
    {"diagnostics", "structure_phases", K_INT, OFF(diag.structure_phases), "4", 1, 1e6, 0, 0, "1", "oscillatory: phases per period of the phase-averaged S(k), g(r)", 0},
    {"diagnostics", "structure_every", K_INT, OFF(diag.structure_every), "10", 1, 1e9, 0, 0, "1", "steady: samples between evaluations of the averaged S(k), g(r)", 0},
    {"diagnostics", "gr_rmax", K_DOUBLE, OFF(diag.gr_rmax), "5", 0, 1e3, 1, 0, "d", "g(r) range", 0},
    {"diagnostics", "gr_dr", K_DOUBLE, OFF(diag.gr_dr), "0.02", 0, 1, 1, 0, "d", "g(r) bin width", 0},
    {"diagnostics", "hexatic_cutoff", K_DOUBLE, OFF(diag.hexatic_cutoff), "2", 0, 10, 1, 0, "d", "psi_6 neighbours: Gabriel neighbours closer than this", 0},
    {"diagnostics", "hexatic_threshold", K_DOUBLE, OFF(diag.hexatic_threshold), "0.7", 0, 1, 0, 0, "1", "a disc is hexatic when |psi_6,local| exceeds this", 0},
    {"diagnostics", "return_tolerance", K_DOUBLE, OFF(diag.return_tolerance), "0.05", 0, 1e3, 1, 0, "d", "stroboscopic displacement below which a disc returned", 0},
    {"diagnostics", "d2min_cutoff", K_DOUBLE, OFF(diag.d2min_cutoff), "2.5", 0, 10, 1, 0, "d", "D2_min neighbours: centre distance below this at the reference", 0},
};
#define N_KEYS ((int)(sizeof KEYS / sizeof KEYS[0]))

void config_errors_add(config_errors *errs, const char *fmt, ...)
{
    char line[1536];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    errs->lines = sc_realloc(errs->lines, (size_t)(errs->count + 1) * sizeof *errs->lines);
    errs->lines[errs->count] = sc_malloc(strlen(line) + 1);
    strcpy(errs->lines[errs->count], line);
    errs->count++;
}

void config_errors_free(config_errors *errs)
{
    for (int i = 0; i < errs->count; i++) free(errs->lines[i]);
    free(errs->lines);
    errs->lines = NULL;
    errs->count = 0;
}

static const key_spec *find_key(const char *section, const char *name)
{
    for (int k = 0; k < N_KEYS; k++)
        if (!strcmp(KEYS[k].section, section) && !strcmp(KEYS[k].name, name)) return &KEYS[k];
    return NULL;
}

static void range_text(const key_spec *k, char *out, size_t n)
{
    switch (k->type) {
    case K_MODE: snprintf(out, n, "steady | oscillatory"); return;
    case K_SCHEME: snprintf(out, n, "overdamped | lubrication"); return;
    case K_STRING: snprintf(out, n, "a non-empty path"); return;
    case K_PATH: snprintf(out, n, "a path, or empty for none"); return;
    case K_BOOL: snprintf(out, n, "true | false"); return;
    default: break;
    }
    char lo[32], hi[32];
    snprintf(lo, sizeof lo, "%g", k->lo);
    if (isinf(k->hi)) snprintf(hi, sizeof hi, "inf");
    else snprintf(hi, sizeof hi, "%g", k->hi);
    snprintf(out, n, "%s%s, %s%s%s", k->lo_open ? "(" : "[", lo, hi, k->hi_open ? ")" : "]",
             k->type == K_INT ? " (integer)" : "");
}

static int in_range(const key_spec *k, double v)
{
    if (k->lo_open ? !(v > k->lo) : !(v >= k->lo)) return 0;
    if (k->hi_open ? !(v < k->hi) : !(v <= k->hi)) return 0;
    return 1;
}

/* Sets one key from text; returns 0 and adds an error if the value is bad. */
static int set_key(sc_config *c, const key_spec *k, const char *value, const char *where,
                   config_errors *errs)
{
    char *base = (char *)c + k->offset;
    char allowed[96];
    range_text(k, allowed, sizeof allowed);
    switch (k->type) {
    case K_DOUBLE: {
        char *end;
        errno = 0;
        double v = strtod(value, &end);
        while (*end == ' ' || *end == '\t') end++;
        if (end == value || *end || errno == ERANGE || !isfinite(v)) {
            config_errors_add(errs, "%s: %s.%s = '%s' is not a number (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        if (!in_range(k, v)) {
            config_errors_add(errs, "%s: %s.%s = %s is out of range (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        *(double *)base = v;
        return 1;
    }
    case K_INT: {
        char *end;
        errno = 0;
        long long v = strtoll(value, &end, 10);
        while (*end == ' ' || *end == '\t') end++;
        if (end == value || *end || errno == ERANGE) {
            config_errors_add(errs, "%s: %s.%s = '%s' is not an integer (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        if (!in_range(k, (double)v)) {
            config_errors_add(errs, "%s: %s.%s = %s is out of range (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        *(int64_t *)base = v;
        return 1;
    }
    case K_MODE:
        if (!strcmp(value, "steady")) *(shear_mode *)base = SHEAR_STEADY;
        else if (!strcmp(value, "oscillatory")) *(shear_mode *)base = SHEAR_OSCILLATORY;
        else {
            config_errors_add(errs, "%s: %s.%s = '%s' is not allowed (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        return 1;
    case K_SCHEME:
        if (!strcmp(value, "overdamped")) *(integrator_scheme *)base = SCHEME_OVERDAMPED;
        else if (!strcmp(value, "lubrication")) *(integrator_scheme *)base = SCHEME_LUBRICATION;
        else {
            config_errors_add(errs, "%s: %s.%s = '%s' is not allowed (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        return 1;
    case K_BOOL:
        if (!strcmp(value, "true") || !strcmp(value, "1") || !strcmp(value, "yes")) *(int *)base = 1;
        else if (!strcmp(value, "false") || !strcmp(value, "0") || !strcmp(value, "no")) *(int *)base = 0;
        else {
            config_errors_add(errs, "%s: %s.%s = '%s' is not allowed (allowed: %s)", where,
                              k->section, k->name, value, allowed);
            return 0;
        }
        return 1;
    case K_STRING:
    case K_PATH:
        if ((k->type == K_STRING && !*value) || strlen(value) >= SC_PATH_MAX) {
            config_errors_add(errs, "%s: %s.%s = '%s' is not allowed (allowed: %s, under %d characters)",
                              where, k->section, k->name, value, allowed, SC_PATH_MAX);
            return 0;
        }
        strcpy(base, value);
        return 1;
    }
    return 0;
}

void config_set_defaults(sc_config *c)
{
    memset(c, 0, sizeof *c);
    config_errors errs = {0};
    for (int k = 0; k < N_KEYS; k++) set_key(c, &KEYS[k], KEYS[k].default_text, "default", &errs);
    SC_CHECK(errs.count == 0, "built-in default is invalid: %s", errs.lines[0]);
}

/* inih reads lines of at most INI_MAX_LINE bytes (longer ones come in
 * pieces); this reader feeds it the text and remembers on which line of the
 * text each piece starts, so that every message can name its line. */
typedef struct {
    const char *p;
    int line;          /* line of the text where the next piece starts */
    int *piece_line;   /* line of piece k (inih's "line number" k + 1) */
    int n_pieces, cap;
} text_reader;

static char *read_piece(char *buf, int size, void *stream)
{
    text_reader *r = stream;
    if (!*r->p || size < 2) return NULL;
    int n = 0;
    while (n < size - 1 && r->p[n] && r->p[n] != '\n') n++;
    if (n < size - 1 && r->p[n] == '\n') n++;
    memcpy(buf, r->p, (size_t)n);
    buf[n] = 0;
    r->p += n;
    if (r->n_pieces == r->cap) {
        r->cap = r->cap ? 2 * r->cap : 64;
        r->piece_line = sc_realloc(r->piece_line, (size_t)r->cap * sizeof *r->piece_line);
    }
    r->piece_line[r->n_pieces++] = r->line;
    if (buf[n - 1] == '\n') r->line++;
    return buf;
}

typedef struct {
    sc_config *c;
    config_errors *errs;
    const char *source;
    unsigned char seen[N_KEYS];
    text_reader *reader;
} parse_state;

static int ini_handler_fn(void *user, const char *section, const char *name, const char *value)
{
    parse_state *s = user;
    /* the handler runs after its line was read: the last piece's line */
    char where[1100];
    snprintf(where, sizeof where, "%s:%d", s->source, s->reader->piece_line[s->reader->n_pieces - 1]);
    const key_spec *k = find_key(section, name);
    if (!k) {
        config_errors_add(s->errs, "%s: unknown key %s.%s (see shearcell --help for the keys)",
                          where, section, name);
        return 1;
    }
    int idx = (int)(k - KEYS);
    if (s->seen[idx]) {
        config_errors_add(s->errs, "%s: duplicate key %s.%s = '%s' (each key may appear once)",
                          where, section, name, value);
        return 1;
    }
    s->seen[idx] = 1;
    set_key(s->c, k, value, where, s->errs);
    return 1;
}

void config_parse(sc_config *c, const char *ini_text, const char *source_name, char **overrides,
                  int n_overrides, config_errors *errs)
{
    if (ini_text) {
        text_reader rd = {.p = ini_text, .line = 1};
        parse_state s = {.c = c, .errs = errs, .source = source_name, .reader = &rd};
        int rc = ini_parse_stream(read_piece, &rd, ini_handler_fn, &s);
        if (rc > 0)
            config_errors_add(errs, "%s:%d: malformed line (expected [section] or key = value)",
                              source_name, rc <= rd.n_pieces ? rd.piece_line[rc - 1] : rc);
        else if (rc < 0)
            config_errors_add(errs, "%s: could not be parsed (out of memory)", source_name);
        free(rd.piece_line);
    }
    for (int i = 0; i < n_overrides; i++) {
        const char *o = overrides[i];
        const char *dot = strchr(o, '.'), *eq = strchr(o, '=');
        if (!dot || !eq || dot > eq || dot == o || eq == dot + 1) {
            config_errors_add(errs, "--set '%s': expected section.key=value", o);
            continue;
        }
        char section[64], name[64];
        size_t ls = (size_t)(dot - o), ln = (size_t)(eq - dot - 1);
        if (ls >= sizeof section || ln >= sizeof name) {
            config_errors_add(errs, "--set '%s': key too long", o);
            continue;
        }
        memcpy(section, o, ls);
        section[ls] = 0;
        memcpy(name, dot + 1, ln);
        name[ln] = 0;
        const key_spec *k = find_key(section, name);
        if (!k) {
            config_errors_add(errs, "--set: unknown key %s.%s (see shearcell --help for the keys)",
                              section, name);
            continue;
        }
        set_key(c, k, eq + 1, "--set", errs);
    }
}

double config_kn(const sc_config *c) { return c->kn_over_P; /* P_ext = 1 */ }
double config_zeta(const sc_config *c) { return 3.0 * M_PI / (1.0 - c->phi0); }
double config_t0(const sc_config *c) { return config_zeta(c) / config_kn(c); }
/* Largest a_i + a_j: two discs of the largest diameter 1 + p (walls too). */
double config_interaction_range(const sc_config *c) { return 1.0 + c->polydispersity; }
double config_halo_width(const sc_config *c)
{
    /* scheme 2: lubrication partners reach a_i + a_j + lub_hmax */
    double lub = c->scheme == SCHEME_LUBRICATION ? c->lub_hmax : 0.0;
    return config_interaction_range(c) + c->skin + lub;
}

double config_phi_start(const sc_config *c)
{
    if (c->phi_start > 0) return c->phi_start;
    /* MODEL.md's reference law phi(J) = 0.812 - 0.79 J^0.5, clipped to a
     * range where the generator's compression stays fast and overlap-free. */
    double phi = 0.812 - 0.79 * sqrt(c->J);
    if (phi > 0.80) phi = 0.80;
    if (phi < 0.60) phi = 0.60;
    return phi;
}

void config_validate(const sc_config *c, int n_ranks, config_errors *errs)
{
    if (c->scheme == SCHEME_LUBRICATION && !(c->lub_hmin < c->lub_hmax))
        config_errors_add(errs, "integrator.lub_hmin = %g must be below integrator.lub_hmax = %g",
                          c->lub_hmin, c->lub_hmax);
    double strip = c->length_x / n_ranks, halo = config_halo_width(c);
    if (strip < halo)
        config_errors_add(errs,
                          "system.length_x = %g over %d ranks gives strips %.3g d wide, narrower than "
                          "the interaction range plus skin (%.3g d): use at most %d ranks",
                          c->length_x, n_ranks, strip, halo, (int)floor(c->length_x / halo));
    if (c->length_x < 2.0 * halo + 1e-12)
        config_errors_add(errs, "system.length_x = %g is too short (allowed: >= %.3g, twice the "
                                "interaction range plus skin)", c->length_x, 2.0 * halo);
    if (c->pressure_step_factor != 1.0 && !(c->pressure_step_strain > 0))
        config_errors_add(errs, "pressure.step_factor = %g needs pressure.step_strain > 0, the absolute "
                                "strain at which P_ext changes (allowed: step_factor = 1 with step_strain = 0 "
                                "for no step)", c->pressure_step_factor);
    /* The bulk region must exist: estimate H from the start packing. */
    double p = c->polydispersity;
    double mean_area = M_PI / 4.0 * (1.0 + p * p / 3.0);
    double height = (double)c->n_discs * mean_area / (c->length_x * config_phi_start(c));
    double need = 2.0 * c->bulk_margin + 2.0;
    if (height < need)
        config_errors_add(errs, "system.n_discs = %lld is too few for system.length_x = %g: the "
                                "channel would be %.3g d high, and the bulk region needs more than "
                                "%.3g d (allowed: n_discs >= %lld)",
                          (long long)c->n_discs, c->length_x, height, need,
                          (long long)ceil(need * c->length_x * config_phi_start(c) / mean_area));
}

/* Key k's value in c as the INI text writes it (doubles to 17 digits: exact). */
static void key_value_text(const key_spec *k, const sc_config *c, char *value, size_t n)
{
    const char *base = (const char *)c + k->offset;
    switch (k->type) {
    case K_DOUBLE: snprintf(value, n, "%.17g", *(const double *)base); break;
    case K_INT: snprintf(value, n, "%lld", (long long)*(const int64_t *)base); break;
    case K_MODE: snprintf(value, n, "%s", *(const shear_mode *)base == SHEAR_STEADY ? "steady" : "oscillatory"); break;
    case K_SCHEME: snprintf(value, n, "%s", *(const integrator_scheme *)base == SCHEME_OVERDAMPED ? "overdamped" : "lubrication"); break;
    case K_STRING:
    case K_PATH: snprintf(value, n, "%s", base); break;
    case K_BOOL: snprintf(value, n, "%s", *(const int *)base ? "true" : "false"); break;
    }
}

int config_first_difference(const sc_config *a, const sc_config *b, char *out, size_t n)
{
    for (int i = 0; i < N_KEYS; i++) {
        const key_spec *k = &KEYS[i];
        if (k->restart_may_change) continue;
        char va[1100], vb[1100];
        key_value_text(k, a, va, sizeof va);
        key_value_text(k, b, vb, sizeof vb);
        if (strcmp(va, vb)) {
            snprintf(out, n, "%s.%s = %s vs %s = %s", k->section, k->name, va, k->name, vb);
            return 1;
        }
    }
    return 0;
}

int config_restart_may_set(const char *assignment)
{
    for (int i = 0; i < N_KEYS; i++) {
        const key_spec *k = &KEYS[i];
        size_t ls = strlen(k->section), ln = strlen(k->name);
        if (!strncmp(assignment, k->section, ls) && assignment[ls] == '.' &&
            !strncmp(assignment + ls + 1, k->name, ln) && assignment[ls + 1 + ln] == '=')
            return k->restart_may_change;
    }
    return 0;
}

/* Whether every key of k's section may be set by a restart: then "section.*" names them all. */
static int section_restart_may_change(const key_spec *k)
{
    for (int i = 0; i < N_KEYS; i++)
        if (!strcmp(KEYS[i].section, k->section) && !KEYS[i].restart_may_change) return 0;
    return 1;
}

void config_restart_keys(char *out, size_t n)
{
    size_t len = 0;
    const char *listed_section = "";
    out[0] = 0;
    for (int i = 0; i < N_KEYS; i++) {
        const key_spec *k = &KEYS[i];
        if (!k->restart_may_change || !strcmp(k->section, listed_section)) continue;
        const int whole = section_restart_may_change(k);
        if (whole) listed_section = k->section;
        int w = snprintf(out + len, n - len, "%s%s.%s", len ? ", " : "", k->section, whole ? "*" : k->name);
        if (w < 0 || (size_t)w >= n - len) break; /* out is full (and terminated) */
        len += (size_t)w;
    }
}

char *config_to_ini(const sc_config *c)
{
    size_t cap = 8192, len = 0;
    char *out = sc_malloc(cap);
    const char *last_section = "";
    out[0] = 0;
    for (int i = 0; i < N_KEYS; i++) {
        const key_spec *k = &KEYS[i];
        char value[1100];
        key_value_text(k, c, value, sizeof value);
        char line[1300];
        int n = 0;
        if (strcmp(last_section, k->section)) {
            n = snprintf(line, sizeof line, "%s[%s]\n", len ? "\n" : "", k->section);
            last_section = k->section;
        }
        n += snprintf(line + n, sizeof line - (size_t)n, "%s = %s\n", k->name, value);
        if (len + (size_t)n + 1 > cap) {
            cap *= 2;
            out = sc_realloc(out, cap);
        }
        memcpy(out + len, line, (size_t)n + 1);
        len += (size_t)n;
    }
    return out;
}

char *config_help(void)
{
    size_t cap = 16384, len = 0;
    char *out = sc_malloc(cap);
    out[0] = 0;
    for (int i = 0; i < N_KEYS; i++) {
        const key_spec *k = &KEYS[i];
        char allowed[96], line[512];
        range_text(k, allowed, sizeof allowed);
        int n = snprintf(line, sizeof line, "  %s.%-20s default %-14s %s; allowed %s%s%s\n", k->section,
                         k->name, *k->default_text ? k->default_text : "(empty)", k->description, allowed,
                         *k->units ? "; units " : "", k->units);
        if (len + (size_t)n + 1 > cap) {
            cap *= 2;
            out = sc_realloc(out, cap);
        }
        memcpy(out + len, line, (size_t)n + 1);
        len += (size_t)n;
    }
    return out;
}
