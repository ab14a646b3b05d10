/* main.c: command line, configuration, output directory, and the run. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "checkpoint_io.h"
#include "config.h"
#include "error.h"
#include "h5_par.h"
#include "parallel.h"
#include "run.h"
#include "signals.h"
#include "sim.h"
#include "snapshot_io.h"
#include "timeseries_io.h"
#include "version.h"
#include "h5_schema.h"

/* A format: its %s is the list of keys a restart may set (config_restart_keys). */
static const char USAGE_FORMAT[] =
    "usage: shearcell [CONFIG.ini] [--set section.key=value]... [--force] [--print-config]\n"
    "       shearcell --restart CHECKPOINT [CONFIG.ini] [--set run.strain=S]... \n"
    "       shearcell --help | --version | --print-schema\n"
    "\n"
    "Shears a 2D channel of polydisperse discs between rough walls at imposed pressure\n"
    "(overdamped scheme, MODEL.md) and writes OUTPUT_DIR/timeseries.h5 and run.ini.\n"
    "Without CONFIG.ini the built-in default scene runs (1000 frictional discs, oscillatory).\n"
    "\n"
    "  --set k=v       override one key (repeatable), after the file\n"
    "  --force         replace the results already in output.dir\n"
    "  --print-config  print the configuration that would be used, then exit\n"
    "  --restart CKPT  continue the run saved in CKPT (OUTPUT_DIR/checkpoint.h5), appending to its\n"
    "                  timeseries.h5; only %s may change\n"
    "                  (a CONFIG.ini given too must match the checkpoint's); see docs/checkpoint.md\n"
    "\n"
    "Snapshots (OUTPUT_DIR/snapshot_*.h5 + snapshots.xdmf for ParaView) every output.snapshot_strain;\n"
    "a checkpoint at the end, every output.checkpoint_minutes and on SIGTERM/SIGUSR1.\n"
    "\n"
    "exit codes: 0 done, 1 runtime/I-O error, 2 bad input, 3 numerical trouble (dump written),\n"
    "            75 stopped on SIGTERM/SIGUSR1 after writing a checkpoint (restart me)\n"
    "\nkeys:\n";

/* OUTPUT_DIR/run-record.txt (rank 0, appended): a 'start' line per start or restart (time, host,
 * ranks, pid, version, cwd, command line) and an 'end' line (exit code, wall seconds since the
 * start line) when the run ends through finish(); a run killed outright leaves only its start. */
static char record_path[1300];
static double record_t0;

static void record_append(const char *what, int argc, char **argv, int code)
{
    FILE *f = record_path[0] ? fopen(record_path, "a") : NULL;
    if (!f) return;
    char stamp[32];
    time_t now = time(NULL);
    struct tm tm;
    strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &tm));
    if (argv) {
        char host[256] = "?", cwd[1024] = "?";
        if (gethostname(host, sizeof host)) snprintf(host, sizeof host, "?");
        host[sizeof host - 1] = 0;
        if (!getcwd(cwd, sizeof cwd)) snprintf(cwd, sizeof cwd, "?");
        fprintf(f, "%s %s host=%s ranks=%d pid=%ld version=%s revision=%s cwd=%s cmd:", what, stamp, host,
                par_size(), (long)getpid(), SHEARCELL_VERSION, shearcell_revision(), cwd);
        for (int i = 0; i < argc; i++)
            fprintf(f, strpbrk(argv[i], " \t'\"$;&|*?<>()") || !argv[i][0] ? " '%s'" : " %s", argv[i]);
        fputc('\n', f);
    } else {
        fprintf(f, "%s %s exit=%d wall_s=%.3f\n", what, stamp, code, par_wtime() - record_t0);
    }
    fclose(f);
}

static void record_start(const char *dir, int argc, char **argv, int restart)
{
    snprintf(record_path, sizeof record_path, "%s/run-record.txt", dir);
    record_t0 = par_wtime();
    record_append(restart ? "restart" : "start", argc, argv, 0);
}

/* Every rank ends here with the same code; rank 0 has said why. */
static _Noreturn void finish(int code)
{
    record_append("end", 0, NULL, code);
    if (h5par_unrecoverable()) { /* HDF5 would crash finalizing a file whose close failed */
        fprintf(stderr, "shearcell: ending without MPI_Finalize after a failed HDF5 close (exit code %d)\n", code);
        fflush(NULL);
        _exit(code);
    }
    par_finalize();
    exit(code);
}

/* A configuration is a regular file: a directory would read as empty (the default scene) and
 * a FIFO or device could block or never end; errno explains the refusal. */
static char *read_file(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0) return NULL;
    if (!S_ISREG(st.st_mode)) {
        errno = S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    char *s = sc_malloc(cap);
    size_t got;
    while ((got = fread(s + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (cap - n - 1 == 0) s = sc_realloc(s, cap *= 2);
    }
    fclose(f);
    s[n] = 0;
    return s;
}

static int mkdir_p(const char *path)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s", path);
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(tmp, 0777) && errno != EEXIST) return -1;
        *p = '/';
    }
    if (mkdir(tmp, 0777) && errno != EEXIST) return -1;
    return 0;
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* 1 when path names the checkpoint that a run into dir would write. */
static int same_file(const char *path, const char *dir)
{
    char ck[1300];
    snprintf(ck, sizeof ck, "%s/%s", dir, CHECKPOINT_NAME);
    struct stat a, b;
    return stat(path, &a) == 0 && stat(ck, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

/* First key (other than those a restart may change) whose value differs
 * between two configurations given as INI text; 0 when they agree. */
static int config_differs(const char *ini_a, const char *ini_b, char *out, size_t n)
{
    sc_config a, b;
    config_errors errs = {0};
    config_set_defaults(&a);
    config_set_defaults(&b);
    config_parse(&a, ini_a, "a", NULL, 0, &errs);
    config_parse(&b, ini_b, "b", NULL, 0, &errs);
    if (errs.count) {
        snprintf(out, n, "%s", errs.lines[0]);
        config_errors_free(&errs);
        return 1;
    }
    return config_first_difference(&a, &b, out, n);
}

/* Every rank ends here together, with the largest status, when any rank has one. */
static void finish_if_any(int local_status)
{
    const int status = par_agree_status(local_status);
    if (status) finish(status);
}

/* The command line, as parsed on every rank (the same argv everywhere). */
typedef struct {
    const char *config_path, *restart_path;
    char **overrides; /* "section.key=value", in order */
    int n_overrides, force, print_config;
} cli_args;

static void print_help(void)
{
    char restart_keys[512];
    config_restart_keys(restart_keys, sizeof restart_keys);
    char *keys = config_help();
    printf(USAGE_FORMAT, restart_keys);
    fputs(keys, stdout);
    free(keys);
}

/* The argument at argv[*i] (an option may take the next one); 1 when it is bad, said on rank 0.
 * --help, --version and --print-schema end the run here. */
static int parse_argument(int argc, char **argv, int *i, cli_args *a)
{
    const int root = par_rank() == 0;
    const char *arg = argv[*i];
    if (!strcmp(arg, "--help") || !strcmp(arg, "-h")) {
        if (root) print_help();
        finish(EXIT_OK);
    } else if (!strcmp(arg, "--version")) {
        if (root) printf("shearcell %s (revision %s)\n", SHEARCELL_VERSION, shearcell_revision());
        finish(EXIT_OK);
    } else if (!strcmp(arg, "--print-schema")) { /* the HDF5 schema as JSON (h5_schema.h) */
        if (root) h5_schema_print_json(stdout);
        finish(EXIT_OK);
    } else if (!strcmp(arg, "--set")) {
        if (*i + 1 >= argc) {
            if (root) fprintf(stderr, "shearcell: --set needs section.key=value\n");
            return 1;
        }
        a->overrides[a->n_overrides++] = argv[++*i];
    } else if (!strcmp(arg, "--restart")) {
        if (*i + 1 >= argc) {
            if (root) fprintf(stderr, "shearcell: --restart needs the checkpoint file\n");
            return 1;
        }
        a->restart_path = argv[++*i];
    } else if (!strncmp(arg, "--set=", 6)) {
        a->overrides[a->n_overrides++] = argv[*i] + 6;
    } else if (!strcmp(arg, "--force")) {
        a->force = 1;
    } else if (!strcmp(arg, "--print-config")) {
        a->print_config = 1;
    } else if (arg[0] == '-') {
        if (root) fprintf(stderr, "shearcell: unknown option '%s' (see --help)\n", arg);
        return 1;
    } else if (!a->config_path) {
        a->config_path = arg;
    } else {
        if (root) fprintf(stderr, "shearcell: more than one configuration file ('%s', '%s')\n", a->config_path, arg);
        return 1;
    }
    return 0;
}

/* The options that exclude each other: --restart with --force, or with a --set key that the
 * checkpoint fixes (the allowed keys come from config.c's key table). */
static int check_restart_options(const cli_args *a)
{
    if (!a->restart_path) return 0;
    const int root = par_rank() == 0;
    if (a->force) {
        if (root) fprintf(stderr, "shearcell: --force and --restart exclude each other\n");
        return 1;
    }
    char allowed[512];
    config_restart_keys(allowed, sizeof allowed);
    int bad = 0;
    for (int k = 0; k < a->n_overrides; k++)
        if (!config_restart_may_set(a->overrides[k])) {
            if (root)
                fprintf(stderr, "shearcell: --set '%s' cannot change on --restart: the checkpoint fixes the "
                                "physics, scene and schedule (allowed: %s)\n", a->overrides[k], allowed);
            bad = 1;
        }
    return bad;
}

/* Every rank parses the same argv, so a bad command line ends all of them alike. */
static void parse_cli(int argc, char **argv, cli_args *a)
{
    memset(a, 0, sizeof *a);
    a->overrides = sc_malloc((size_t)argc * sizeof *a->overrides);
    int bad = 0;
    for (int i = 1; i < argc; i++) bad |= parse_argument(argc, argv, &i, a);
    if (!bad) bad = check_restart_options(a);
    if (bad) finish(EXIT_USAGE);
}

/* Rank 0 reads CONFIG.ini and every rank parses the same text, so errors are collective;
 * NULL without a file. */
static char *read_config_text(const char *path)
{
    char *text = NULL;
    int status = 0;
    if (par_rank() == 0 && path) {
        text = read_file(path);
        if (!text) {
            fprintf(stderr, "shearcell: cannot read configuration file '%s': %s (a readable regular INI file is allowed)\n",
                    path, errno == EINVAL ? "not a regular file" : strerror(errno));
            status = EXIT_USAGE;
        }
    }
    finish_if_any(status);
    if (path) par_bcast_string(&text);
    return text;
}

/* --restart: every rank reads the checkpoint; a CONFIG.ini given too must be its configuration. */
static void read_restart_checkpoint(const cli_args *a, const char *text, checkpoint_data *ck)
{
    const int root = par_rank() == 0;
    char msg[1024] = "";
    const int bad = checkpoint_read(a->restart_path, ck, msg, sizeof msg) != 0;
    if (par_agree_status(bad)) {
        if (root) fprintf(stderr, "shearcell: %s\n", bad ? msg : "the checkpoint could not be read on every rank");
        finish(EXIT_USAGE);
    }
    if (root && ck->code_revision && strcmp(ck->code_revision, shearcell_revision()))
        fprintf(stderr, "shearcell: note: checkpoint '%s' was written by code revision %s, this is revision %s: "
                        "the continuation is bitwise the uninterrupted run only if both revisions give the same "
                        "bits (tests/bitwise/compare_builds.sh)\n",
                a->restart_path, ck->code_revision, shearcell_revision());
    if (!a->config_path) return;
    const int differs = config_differs(text, ck->config_ini, msg, sizeof msg);
    if (differs && root)
        fprintf(stderr, "shearcell: checkpoint '%s' is for another configuration than '%s': %s\n", a->restart_path,
                a->config_path, msg);
    finish_if_any(differs ? EXIT_USAGE : 0);
}

/* The configuration: the checkpoint's on --restart, else CONFIG.ini's (or the built-in
 * default), then the --set keys; every problem is listed and nothing is written. */
static void build_config(const cli_args *a, const char *text, const checkpoint_data *ck, sc_config *cfg)
{
    config_set_defaults(cfg);
    config_errors errs = {0};
    if (a->restart_path)
        config_parse(cfg, ck->config_ini, a->restart_path, a->overrides, a->n_overrides, &errs);
    else
        config_parse(cfg, text, a->config_path ? a->config_path : "built-in default", a->overrides,
                     a->n_overrides, &errs);
    if (errs.count == 0) {
        config_validate(cfg, par_size(), &errs);
        equil_validate(cfg, &errs);
    }
    if (!errs.count) return;
    if (par_rank() == 0) {
        for (int k = 0; k < errs.count; k++) fprintf(stderr, "shearcell: configuration error: %s\n", errs.lines[k]);
        fprintf(stderr, "shearcell: %d error(s); nothing was written\n", errs.count);
    }
    finish(EXIT_USAGE);
}

/* system.start_from: the source is read and checked before anything is written. */
static void read_start_source(const sc_config *cfg, checkpoint_data *src)
{
    char msg[1400] = "";
    const int bad = checkpoint_read(cfg->start_from, src, msg, sizeof msg) != 0;
    int refused = par_agree_status(bad);
    if (refused) {
        char why[1400];
        snprintf(why, sizeof why, "system.start_from: %s", bad ? msg : "the checkpoint could not be read on every rank");
        snprintf(msg, sizeof msg, "%s", why);
    } else refused = checkpoint_check_source(src, cfg->start_from, cfg, msg, sizeof msg) != 0;
    if (!refused && par_rank() == 0 && same_file(cfg->start_from, cfg->dir)) {
        snprintf(msg, sizeof msg, "system.start_from = '%s' is output.dir's own checkpoint, which this run "
                 "would replace: copy it elsewhere first", cfg->start_from);
        refused = 1;
    }
    if (refused && par_rank() == 0) fprintf(stderr, "shearcell: %s\n", msg);
    finish_if_any(refused ? EXIT_USAGE : 0);
}

/* The files of output.dir that a run writes. */
typedef struct {
    char ts[1200], ini[1200], ck[1200], xdmf[1200];
} run_paths;

/* What the shear loop needs once the run is set up, freshly or from a checkpoint. */
typedef struct {
    sc_config cfg;
    char *ini;           /* cfg as INI text */
    run_paths paths;
    simulation sim;
    timeseries_writer *tw; /* rank 0; NULL elsewhere */
    snapshot_catalog cat;
} run_setup;

static void set_paths(run_paths *p, const char *dir)
{
    snprintf(p->ts, sizeof p->ts, "%s/timeseries.h5", dir);
    snprintf(p->ini, sizeof p->ini, "%s/run.ini", dir);
    snprintf(p->ck, sizeof p->ck, "%s/%s", dir, CHECKPOINT_NAME);
    snprintf(p->xdmf, sizeof p->xdmf, "%s/%s", dir, SNAPSHOT_XDMF_NAME);
}

/* --restart: the schedule under the configuration, with run.equilibrate's saved state (it sets
 * the schedule); 0, or EXIT_USAGE with msg. */
static int restart_schedule(const checkpoint_data *ck, const sc_config *cfg, shear_schedule *sched,
                            equilibrator **eq, char *msg, size_t n)
{
    int status = checkpoint_check_config(ck, cfg, msg, n) ? EXIT_USAGE : 0;
    shear_schedule_init(sched, cfg);
    *eq = NULL;
    if (!status && cfg->equilibrate) {
        *eq = equil_create(cfg, sched);
        if (equil_restore(*eq, ck->eq_window, ck->eq_n_seen, ck->eq_decided, ck->eq_equilibrated, ck->eq_n_tests,
                          ck->eq_window_start, ck->eq_rows, ck->eq_n_rows, msg, n))
            status = EXIT_USAGE;
        else equil_schedule(*eq, sched);
    }
    return status;
}

/* Rank 0, --restart: the time series to append to must be the checkpoint's run; the status. */
static int restart_open_timeseries(const char *restart_path, const checkpoint_data *ck, run_setup *r,
                                   const shear_schedule *sched, char *msg, size_t n)
{
    const char *ts_path = r->paths.ts;
    char *ts_ini = timeseries_read_config(ts_path);
    char why[1024];
    int status = 0;
    if (!ts_ini) {
        snprintf(msg, n, "the restart appends to %s, which is missing or unreadable", ts_path);
        status = EXIT_USAGE;
    } else if (config_differs(ts_ini, ck->config_ini, why, sizeof why)) {
        snprintf(msg, n, "checkpoint '%s' is for another configuration than %s: %s", restart_path, ts_path, why);
        status = EXIT_USAGE;
    } else {
        int io_error = 0;
        r->tw = timeseries_open_append(ts_path, ck->n_rows, &r->cfg, sched, r->ini, msg, n, &io_error);
        /* a full disk is an I/O error, not a refused file */
        if (!r->tw) status = io_error ? EXIT_RUNTIME : EXIT_USAGE;
    }
    free(ts_ini);
    return status;
}

/* The restart policy: the checkpoint must fit the schedule and end before the run does (at
 * its end there is nothing to do), and the time series must be its run's; then the state. */
static void restart_run(const char *restart_path, checkpoint_data *ck, run_setup *r, int argc, char **argv)
{
    const int root = par_rank() == 0;
    char msg[4096] = "";
    shear_schedule sched;
    equilibrator *eq;
    int status = restart_schedule(ck, &r->cfg, &sched, &eq, msg, sizeof msg);
    const int64_t total_steps = (sched.n_samples - 1) * sched.steps_per_sample + 1;
    const double ck_strain = shear_abs_strain(&sched, (double)ck->step * sched.dt);
    if (!status && ck->step > total_steps) {
        snprintf(msg, sizeof msg, "run.strain = %g ends before the checkpoint (absolute strain %.6g, step %lld): "
                 "give a larger --set run.strain", r->cfg.strain, ck_strain, (long long)ck->step);
        status = EXIT_USAGE;
    }
    if (!status && ck->step == total_steps) { /* every rank knows: no collective needed */
        if (root)
            fprintf(stderr, "shearcell: checkpoint '%s' is already at the end of the run (absolute strain %.6g); "
                            "nothing to do (give --set run.strain=S to continue further)\n", restart_path, ck_strain);
        finish(EXIT_OK);
    }
    if (!status && root) status = restart_open_timeseries(restart_path, ck, r, &sched, msg, sizeof msg);
    if (status && root) fprintf(stderr, "shearcell: %s\n", msg);
    finish_if_any(status);
    checkpoint_restore(&r->sim, &r->cfg, ck);
    r->sim.eq = eq;
    if (eq) equil_schedule(eq, &r->sim.sched);
    r->cat = ck->cat; /* the snapshots written before the checkpoint stay listed */
    memset(&ck->cat, 0, sizeof ck->cat);
    checkpoint_data_free(ck);
    if (root)
        fprintf(stderr, "shearcell %s: restarting from '%s' at step %lld (absolute strain %.6g) on %d rank(s), "
                        "to absolute strain %.6g\n", SHEARCELL_VERSION, restart_path, (long long)r->sim.step,
                ck_strain, par_size(), shear_abs_strain(&sched, (double)(total_steps - 1) * sched.dt));
    if (root) record_start(r->cfg.dir, argc, argv, 1);
}

/* Rank 0, fresh start: never overwrite results without --force; the status. */
static int claim_output_dir(const sc_config *cfg, const run_paths *p, int force)
{
    if ((file_exists(p->ts) || file_exists(p->ini) || file_exists(p->ck) || file_exists(p->xdmf)) && !force) {
        fprintf(stderr, "shearcell: output.dir = '%s' already holds results (timeseries.h5, run.ini, "
                        "checkpoint.h5 or snapshots.xdmf); "
                        "choose another output.dir or pass --force to replace them\n", cfg->dir);
        return EXIT_USAGE;
    }
    if (mkdir_p(cfg->dir)) {
        fprintf(stderr, "shearcell: cannot create output.dir = '%s': %s\n", cfg->dir, strerror(errno));
        return EXIT_RUNTIME;
    }
    return 0;
}

/* A new packing (sim_create), or the state in system.start_from's checkpoint. */
static void prepare_packing(const sc_config *cfg, const checkpoint_data *src, simulation *sim)
{
    const int root = par_rank() == 0, chained = cfg->start_from[0] != 0;
    const double t_prep = par_wtime();
    if (root)
        fprintf(stderr, "shearcell %s: %lld discs, L_x %g, %d rank(s), %s shear, J %g%s; %s\n",
                SHEARCELL_VERSION, (long long)cfg->n_discs, cfg->length_x, par_size(),
                cfg->mode == SHEAR_STEADY ? "steady" : "oscillatory", cfg->J,
                cfg->mode == SHEAR_STEADY ? "" : " (peak)", chained ? "reading the start state" : "preparing the packing");
    if (chained) {
        checkpoint_start_from(sim, cfg, src);
        if (root)
            fprintf(stderr, "shearcell: packing ready in %.1f s: the state of '%s' (its step %lld, absolute strain "
                            "%.6g, revision %s; H %.3f); dt/t0 %.4g, %lld steps per sample, %lld samples\n",
                    par_wtime() - t_prep, cfg->start_from, (long long)src->step, src->strain, src->code_revision,
                    walls_height(&sim->wl), sim->sched.dt / config_t0(cfg), (long long)sim->sched.steps_per_sample,
                    (long long)sim->sched.n_samples);
        return;
    }
    const int status = sim_create(sim, cfg); /* the same on every rank */
    if (status == EXIT_NUMERICAL) run_fault_dump(sim, cfg->dir, 0, 0);
    if (status) finish(status);
    if (root)
        fprintf(stderr, "shearcell: packing ready in %.1f s (H %.3f, phi %.4g, largest overlap while preparing %.3g d); "
                        "dt/t0 %.4g, %lld steps per sample, %lld samples\n",
                par_wtime() - t_prep, walls_height(&sim->wl), sim->prep_phi, sim->max_overlap_run,
                sim->sched.dt / config_t0(cfg), (long long)sim->sched.steps_per_sample,
                (long long)sim->sched.n_samples);
}

/* run.equilibrate on a fresh start: its schedule, and where its window and tests fall. */
static void start_equilibrate(const sc_config *cfg, simulation *sim)
{
    sim->eq = equil_create(cfg, &sim->sched);
    equil_schedule(sim->eq, &sim->sched);
    const equilibrator *e = sim->eq;
    const shear_schedule *sc = &sim->sched;
    const double t_sample = sc->dt * (double)sc->steps_per_sample;
    if (par_rank() == 0)
        fprintf(stderr, "shearcell: run.equilibrate: a window of %lld samples (%.4g strain); tests from strain "
                        "%.4g every %.4g strain; at the cap (run.pre_strain_max = %g) the window from strain "
                        "%.4g is measured anyway\n", (long long)e->window,
                shear_abs_strain(sc, t_sample * (double)(e->first_start + e->window)) -
                    shear_abs_strain(sc, t_sample * (double)e->first_start),
                shear_abs_strain(sc, t_sample * (double)(e->first_start + e->window - 1)),
                shear_abs_strain(sc, t_sample * (double)(e->first_start + e->every)) -
                    shear_abs_strain(sc, t_sample * (double)e->first_start),
                cfg->pre_strain_max, shear_abs_strain(sc, t_sample * (double)e->last_start));
}

/* Rank 0, fresh start: run.ini and a new time series (naming system.start_from's source);
 * with --force the old results go first.  The status. */
static int write_run_files(int force, const checkpoint_data *src, run_setup *r)
{
    const run_paths *p = &r->paths;
    if (force) {
        remove(p->ts);
        remove(p->ini);
        remove(p->ck);
        remove(p->xdmf);
    }
    FILE *f = fopen(p->ini, "w");
    if (!f || fputs(r->ini, f) < 0 || fclose(f)) {
        fprintf(stderr, "shearcell: cannot write %s\n", p->ini);
        return EXIT_RUNTIME;
    }
    r->tw = timeseries_create(p->ts, &r->cfg, &r->sim.sched, r->ini);
    if (!r->tw) return EXIT_RUNTIME;
    if (r->cfg.start_from[0] && timeseries_set_source(r->tw, r->cfg.start_from, src->code_revision, src->config_ini,
                                                      (long long)src->step, src->strain)) {
        fprintf(stderr, "shearcell: cannot write %s\n", p->ts);
        return EXIT_RUNTIME;
    }
    return 0;
}

/* A fresh start: claim output.dir, prepare the packing, write run.ini and the time series. */
static void fresh_start(int force, checkpoint_data *src, run_setup *r, int argc, char **argv)
{
    const int root = par_rank() == 0;
    finish_if_any(root ? claim_output_dir(&r->cfg, &r->paths, force) : 0);
    if (root) record_start(r->cfg.dir, argc, argv, 0);
    prepare_packing(&r->cfg, src, &r->sim);
    if (r->cfg.equilibrate) start_equilibrate(&r->cfg, &r->sim);
    const int status = root ? write_run_files(force, src, r) : 0;
    checkpoint_data_free(src);
    finish_if_any(status);
}

static void report_output(const char *what, int n, double bytes, double seconds, double loop_seconds)
{
    if (!n) return;
    fprintf(stderr, "shearcell: %s: %d written, %.3f MB in %.3f s (%.1f MB/s), %.2f%% of the loop\n", what, n,
            bytes / 1e6, seconds, seconds > 0 ? bytes / 1e6 / seconds : 0,
            loop_seconds > 0 ? 100 * seconds / loop_seconds : 0);
}

/* The run's summary on stderr: steps, overlaps, output, timers, memory (collective). */
static void report_run(const run_setup *r, const run_stats *st)
{
    const int root = par_rank() == 0;
    const simulation *sim = &r->sim;
    if (root) {
        fprintf(stderr, "shearcell: %lld steps in %.2f s, %lld neighbour-list builds\n", st->steps,
                st->loop_seconds, (long long)sim->n_rebuilds);
        fprintf(stderr, "shearcell: largest overlap during shear: %.6g d (last step %.6g d; safety.max_overlap %g)\n",
                sim->max_overlap_run, sim->max_overlap, r->cfg.max_overlap);
        if (r->cfg.scheme == SCHEME_LUBRICATION && st->steps > 0)
            fprintf(stderr, "shearcell: lubrication solver: %.2f CG iterations per step (mean), %d at most\n",
                    (double)st->lub_iterations / (double)st->steps, st->lub_max_iterations);
        report_output("snapshots", st->n_snapshots, st->snapshot_bytes, st->snapshot_seconds, st->loop_seconds);
        report_output("checkpoints", st->n_checkpoints, st->checkpoint_bytes, st->checkpoint_seconds,
                      st->loop_seconds);
    }
    timers_report(&sim->tm, st->loop_seconds);
    /* memory that scales with N, and what the processes really held */
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    const double engine = par_sum_double(sim_memory_bytes(sim));
    const double rss = par_sum_double((double)ru.ru_maxrss * 1024.0);
    if (root)
        fprintf(stderr, "shearcell: memory: engine arrays %.0f bytes/disc at their peak; peak resident set %.1f MB "
                        "over %d rank(s) (%.0f bytes/disc)\n", engine / (double)r->cfg.n_discs,
                rss / 1048576.0, par_size(), rss / (double)r->cfg.n_discs);
}

/* The shear loop, the summary and the exit: every rank ends here with the same code. */
static _Noreturn void run_and_finish(run_setup *r)
{
    const int root = par_rank() == 0;
    run_stats stats;
    int status = run_shear(&r->sim, r->tw, r->cfg.dir, &r->cat, &stats);
    if (root && timeseries_close(r->tw) && !status) status = EXIT_RUNTIME;
    status = par_agree_status(status);
    report_run(r, &stats);
    if (root) {
        printf("particle-steps/s: %.6g\n", stats.particle_steps_per_second);
        if (!status) printf("wrote %s\n", r->paths.ts);
    }
    free(r->ini);
    snapshot_catalog_free(&r->cat);
    sim_free(&r->sim);
    finish(status);
}

int main(int argc, char **argv)
{
    sc_alloc_init();
    par_init(&argc, &argv);
    signals_install();
    cli_args a;
    parse_cli(argc, argv, &a);
    char *text = read_config_text(a.config_path);
    checkpoint_data ckpt;
    memset(&ckpt, 0, sizeof ckpt);
    if (a.restart_path) read_restart_checkpoint(&a, text, &ckpt);
    run_setup r;
    memset(&r, 0, sizeof r);
    build_config(&a, text, &ckpt, &r.cfg);
    free(text);
    free(a.overrides);
    r.ini = config_to_ini(&r.cfg);
    if (a.print_config) {
        if (par_rank() == 0) fputs(r.ini, stdout);
        finish(EXIT_OK);
    }
    checkpoint_data src;
    memset(&src, 0, sizeof src);
    if (!a.restart_path && r.cfg.start_from[0]) read_start_source(&r.cfg, &src);
    set_paths(&r.paths, r.cfg.dir);
    if (a.restart_path) restart_run(a.restart_path, &ckpt, &r, argc, argv);
    else fresh_start(a.force, &src, &r, argc, argv);
    run_and_finish(&r);
}
