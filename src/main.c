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

static const char *USAGE =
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
    "                  timeseries.h5; only run.strain, run.progress_seconds and output.* may change\n"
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

int main(int argc, char **argv)
{
    sc_alloc_init();
    par_init(&argc, &argv);
    signals_install();
    const int root = par_rank() == 0;
    const char *config_path = NULL, *restart_path = NULL;
    char **overrides = sc_malloc((size_t)argc * sizeof *overrides);
    int n_overrides = 0, force = 0, print_config = 0, bad_args = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            if (root) {
                char *keys = config_help();
                printf("%s%s", USAGE, keys);
                free(keys);
            }
            finish(EXIT_OK);
        } else if (!strcmp(a, "--version")) {
            if (root) printf("shearcell %s (revision %s)\n", SHEARCELL_VERSION, shearcell_revision());
            finish(EXIT_OK);
        } else if (!strcmp(a, "--print-schema")) {
            if (root) h5_schema_print_json(stdout);
            finish(EXIT_OK);
        } else if (!strcmp(a, "--set")) {
            if (i + 1 >= argc) {
                if (root) fprintf(stderr, "shearcell: --set needs section.key=value\n");
                bad_args = 1;
            } else overrides[n_overrides++] = argv[++i];
        } else if (!strncmp(a, "--set=", 6)) {
            overrides[n_overrides++] = argv[i] + 6;
        } else if (!strcmp(a, "--restart")) {
            if (i + 1 >= argc) {
                if (root) fprintf(stderr, "shearcell: --restart needs the checkpoint file\n");
                bad_args = 1;
            } else restart_path = argv[++i];
        } else if (!strcmp(a, "--force")) {
            force = 1;
        } else if (!strcmp(a, "--print-config")) {
            print_config = 1;
        } else if (a[0] == '-') {
            if (root) fprintf(stderr, "shearcell: unknown option '%s' (see --help)\n", a);
            bad_args = 1;
        } else if (!config_path) {
            config_path = a;
        } else {
            if (root) fprintf(stderr, "shearcell: more than one configuration file ('%s', '%s')\n", config_path, a);
            bad_args = 1;
        }
    }
    if (!bad_args && restart_path && force) {
        if (root) fprintf(stderr, "shearcell: --force and --restart exclude each other\n");
        bad_args = 1;
    }
    for (int k = 0; restart_path && k < n_overrides; k++)
        if (!config_restart_may_set(overrides[k])) {
            if (root)
                fprintf(stderr, "shearcell: --set '%s' cannot change on --restart: the checkpoint fixes the "
                                "physics, scene and schedule (allowed: run.strain, run.progress_seconds, output.*)\n",
                        overrides[k]);
            bad_args = 1;
        }
    if (bad_args) finish(EXIT_USAGE);

    /* rank 0 reads, every rank parses the same text: errors are collective */
    char *text = NULL;
    int unreadable = 0;
    if (root && config_path) {
        text = read_file(config_path);
        if (!text) {
            fprintf(stderr, "shearcell: cannot read configuration file '%s': %s (a readable regular INI file is allowed)\n",
                    config_path, errno == EINVAL ? "not a regular file" : strerror(errno));
            unreadable = 1;
        }
    }
    par_bcast_int(&unreadable);
    if (unreadable) finish(EXIT_USAGE);
    if (config_path) par_bcast_string(&text);

    checkpoint_data ckpt;
    memset(&ckpt, 0, sizeof ckpt);
    if (restart_path) {
        char msg[1024] = "";
        int64_t bad = checkpoint_read(restart_path, &ckpt, msg, sizeof msg);
        int64_t any = bad;
        par_sum_i64(&any, 1);
        if (any) {
            if (root) fprintf(stderr, "shearcell: %s\n", bad ? msg : "the checkpoint could not be read on every rank");
            finish(EXIT_USAGE);
        }
        if (root && ckpt.code_revision && strcmp(ckpt.code_revision, shearcell_revision()))
            fprintf(stderr, "shearcell: note: checkpoint '%s' was written by code revision %s, this is revision %s: "
                            "the continuation is bitwise the uninterrupted run only if both revisions give the same "
                            "bits (tests/bitwise/compare_builds.sh)\n",
                    restart_path, ckpt.code_revision, shearcell_revision());
        if (config_path) {
            int differs = config_differs(text, ckpt.config_ini, msg, sizeof msg);
            par_bcast_int(&differs);
            if (differs) {
                if (root)
                    fprintf(stderr, "shearcell: checkpoint '%s' is for another configuration than '%s': %s\n",
                            restart_path, config_path, msg);
                finish(EXIT_USAGE);
            }
        }
    }

    sc_config cfg;
    config_set_defaults(&cfg);
    config_errors errs = {0};
    if (restart_path)
        config_parse(&cfg, ckpt.config_ini, restart_path, overrides, n_overrides, &errs);
    else
        config_parse(&cfg, text, config_path ? config_path : "built-in default", overrides, n_overrides, &errs);
    if (errs.count == 0) {
        config_validate(&cfg, par_size(), &errs);
        equil_validate(&cfg, &errs);
    }
    if (errs.count) {
        if (root) {
            for (int k = 0; k < errs.count; k++) fprintf(stderr, "shearcell: configuration error: %s\n", errs.lines[k]);
            fprintf(stderr, "shearcell: %d error(s); nothing was written\n", errs.count);
        }
        finish(EXIT_USAGE);
    }
    free(text);
    free(overrides);
    char *ini = config_to_ini(&cfg);
    if (print_config) {
        if (root) fputs(ini, stdout);
        finish(EXIT_OK);
    }

    /* system.start_from: the source is read and checked before anything is written */
    checkpoint_data src;
    memset(&src, 0, sizeof src);
    const int chained = !restart_path && cfg.start_from[0];
    if (chained) {
        char msg[1400] = "";
        int64_t bad = checkpoint_read(cfg.start_from, &src, msg, sizeof msg);
        int64_t any = bad;
        par_sum_i64(&any, 1);
        if (any) {
            char why[1400];
            snprintf(why, sizeof why, "system.start_from: %s", bad ? msg : "the checkpoint could not be read on every rank");
            snprintf(msg, sizeof msg, "%s", why);
        } else bad = checkpoint_check_source(&src, cfg.start_from, &cfg, msg, sizeof msg);
        int refused = any || bad;
        if (!refused && root && same_file(cfg.start_from, cfg.dir)) {
            snprintf(msg, sizeof msg, "system.start_from = '%s' is output.dir's own checkpoint, which this run "
                     "would replace: copy it elsewhere first", cfg.start_from);
            refused = 1;
        }
        par_bcast_int(&refused);
        if (refused) {
            if (root) fprintf(stderr, "shearcell: %s\n", msg);
            finish(EXIT_USAGE);
        }
    }

    /* the output directory: never overwrite results without --force */
    char ts_path[1200], ini_path[1200], ck_path[1200], xdmf_path[1200];
    snprintf(ts_path, sizeof ts_path, "%s/timeseries.h5", cfg.dir);
    snprintf(ini_path, sizeof ini_path, "%s/run.ini", cfg.dir);
    snprintf(ck_path, sizeof ck_path, "%s/%s", cfg.dir, CHECKPOINT_NAME);
    snprintf(xdmf_path, sizeof xdmf_path, "%s/%s", cfg.dir, SNAPSHOT_XDMF_NAME);
    int status = 0;
    simulation sim;
    run_stats stats;
    timeseries_writer *tw = NULL;
    snapshot_catalog cat;
    memset(&cat, 0, sizeof cat);
    if (restart_path) {
        char msg[4096] = "";
        status = checkpoint_check_config(&ckpt, &cfg, msg, sizeof msg) ? EXIT_USAGE : 0;
        shear_schedule sched;
        shear_schedule_init(&sched, &cfg);
        equilibrator *eq = NULL; /* run.equilibrate: its state sets the schedule */
        if (!status && cfg.equilibrate) {
            eq = equil_create(&cfg, &sched);
            if (equil_restore(eq, ckpt.eq_window, ckpt.eq_n_seen, ckpt.eq_decided, ckpt.eq_equilibrated,
                              ckpt.eq_n_tests, ckpt.eq_window_start, ckpt.eq_rows, ckpt.eq_n_rows, msg, sizeof msg))
                status = EXIT_USAGE;
            else equil_schedule(eq, &sched);
        }
        const int64_t total_steps = (sched.n_samples - 1) * sched.steps_per_sample + 1;
        const double ck_strain = shear_abs_strain(&sched, (double)ckpt.step * sched.dt);
        if (!status && ckpt.step > total_steps) {
            snprintf(msg, sizeof msg, "run.strain = %g ends before the checkpoint (absolute strain %.6g, step %lld): "
                     "give a larger --set run.strain", cfg.strain, ck_strain, (long long)ckpt.step);
            status = EXIT_USAGE;
        }
        if (!status && ckpt.step == total_steps) {
            if (root)
                fprintf(stderr, "shearcell: checkpoint '%s' is already at the end of the run (absolute strain %.6g); "
                                "nothing to do (give --set run.strain=S to continue further)\n", restart_path, ck_strain);
            finish(EXIT_OK);
        }
        if (!status && root) {
            char *ts_ini = timeseries_read_config(ts_path);
            char why[1024];
            if (!ts_ini) {
                snprintf(msg, sizeof msg, "the restart appends to %s, which is missing or unreadable", ts_path);
                status = EXIT_USAGE;
            } else if (config_differs(ts_ini, ckpt.config_ini, why, sizeof why)) {
                snprintf(msg, sizeof msg, "checkpoint '%s' is for another configuration than %s: %s", restart_path,
                         ts_path, why);
                status = EXIT_USAGE;
            } else {
                int io_error = 0;
                tw = timeseries_open_append(ts_path, ckpt.n_rows, &cfg, &sched, ini, msg, sizeof msg, &io_error);
                /* a full disk is an I/O error, not a refused file */
                if (!tw) status = io_error ? EXIT_RUNTIME : EXIT_USAGE;
            }
            free(ts_ini);
        }
        if (status && root) fprintf(stderr, "shearcell: %s\n", msg);
        par_bcast_int(&status);
        if (status) finish(status);
        checkpoint_restore(&sim, &cfg, &ckpt);
        sim.eq = eq;
        if (eq) equil_schedule(eq, &sim.sched);
        cat = ckpt.cat;
        memset(&ckpt.cat, 0, sizeof ckpt.cat);
        checkpoint_data_free(&ckpt);
        if (root)
            fprintf(stderr, "shearcell %s: restarting from '%s' at step %lld (absolute strain %.6g) on %d rank(s), "
                            "to absolute strain %.6g\n", SHEARCELL_VERSION, restart_path, (long long)sim.step,
                    ck_strain, par_size(), shear_abs_strain(&sched, (double)(total_steps - 1) * sched.dt));
        if (root) record_start(cfg.dir, argc, argv, 1);
        goto shear;
    }
    if (root) {
        if ((file_exists(ts_path) || file_exists(ini_path) || file_exists(ck_path) || file_exists(xdmf_path)) && !force) {
            fprintf(stderr, "shearcell: output.dir = '%s' already holds results (timeseries.h5, run.ini, "
                            "checkpoint.h5 or snapshots.xdmf); "
                            "choose another output.dir or pass --force to replace them\n", cfg.dir);
            status = EXIT_USAGE;
        } else if (mkdir_p(cfg.dir)) {
            fprintf(stderr, "shearcell: cannot create output.dir = '%s': %s\n", cfg.dir, strerror(errno));
            status = EXIT_RUNTIME;
        }
    }
    par_bcast_int(&status);
    if (status) finish(status);
    if (root) record_start(cfg.dir, argc, argv, 0);

    double t_prep = par_wtime();
    if (root)
        fprintf(stderr, "shearcell %s: %lld discs, L_x %g, %d rank(s), %s shear, J %g%s; %s\n",
                SHEARCELL_VERSION, (long long)cfg.n_discs, cfg.length_x, par_size(),
                cfg.mode == SHEAR_STEADY ? "steady" : "oscillatory", cfg.J,
                cfg.mode == SHEAR_STEADY ? "" : " (peak)", chained ? "reading the start state" : "preparing the packing");
    if (chained) {
        checkpoint_start_from(&sim, &cfg, &src);
        if (root)
            fprintf(stderr, "shearcell: packing ready in %.1f s: the state of '%s' (its step %lld, absolute strain "
                            "%.6g, revision %s; H %.3f); dt/t0 %.4g, %lld steps per sample, %lld samples\n",
                    par_wtime() - t_prep, cfg.start_from, (long long)src.step, src.strain, src.code_revision,
                    walls_height(&sim.wl), sim.sched.dt / config_t0(&cfg), (long long)sim.sched.steps_per_sample,
                    (long long)sim.sched.n_samples);
    } else {
        status = sim_create(&sim, &cfg);
        if (status == EXIT_NUMERICAL) run_fault_dump(&sim, cfg.dir, 0, 0);
        if (status) finish(status);
        if (root)
            fprintf(stderr, "shearcell: packing ready in %.1f s (H %.3f, phi %.4g, largest overlap while preparing %.3g d); "
                            "dt/t0 %.4g, %lld steps per sample, %lld samples\n",
                    par_wtime() - t_prep, walls_height(&sim.wl), sim.prep_phi, sim.max_overlap_run,
                    sim.sched.dt / config_t0(&cfg),
                    (long long)sim.sched.steps_per_sample, (long long)sim.sched.n_samples);
    }

    if (cfg.equilibrate) {
        sim.eq = equil_create(&cfg, &sim.sched);
        equil_schedule(sim.eq, &sim.sched);
        const equilibrator *e = sim.eq;
        const shear_schedule *sc = &sim.sched;
        const double t_sample = sc->dt * (double)sc->steps_per_sample;
        if (root)
            fprintf(stderr, "shearcell: run.equilibrate: a window of %lld samples (%.4g strain); tests from strain "
                            "%.4g every %.4g strain; at the cap (run.pre_strain_max = %g) the window from strain "
                            "%.4g is measured anyway\n", (long long)e->window,
                    shear_abs_strain(sc, t_sample * (double)(e->first_start + e->window)) -
                        shear_abs_strain(sc, t_sample * (double)e->first_start),
                    shear_abs_strain(sc, t_sample * (double)(e->first_start + e->window - 1)),
                    shear_abs_strain(sc, t_sample * (double)(e->first_start + e->every)) -
                        shear_abs_strain(sc, t_sample * (double)e->first_start),
                    cfg.pre_strain_max, shear_abs_strain(sc, t_sample * (double)e->last_start));
    }
    if (root) {
        if (force) {
            remove(ts_path);
            remove(ini_path);
            remove(ck_path);
            remove(xdmf_path);
        }
        FILE *f = fopen(ini_path, "w");
        if (!f || fputs(ini, f) < 0 || fclose(f)) {
            fprintf(stderr, "shearcell: cannot write %s\n", ini_path);
            status = EXIT_RUNTIME;
        } else {
            tw = timeseries_create(ts_path, &cfg, &sim.sched, ini);
            if (!tw) status = EXIT_RUNTIME;
            else if (chained && timeseries_set_source(tw, cfg.start_from, src.code_revision, src.config_ini,
                                                      (long long)src.step, src.strain)) {
                fprintf(stderr, "shearcell: cannot write %s\n", ts_path);
                status = EXIT_RUNTIME;
            }
        }
    }
    checkpoint_data_free(&src);
    par_bcast_int(&status);
    if (status) finish(status);

shear:
    status = run_shear(&sim, tw, cfg.dir, &cat, &stats);
    if (root && timeseries_close(tw) && !status) status = EXIT_RUNTIME;
    par_bcast_int(&status);
    if (root) {
        fprintf(stderr, "shearcell: %lld steps in %.2f s, %lld neighbour-list builds\n", stats.steps,
                stats.loop_seconds, (long long)sim.n_rebuilds);
        fprintf(stderr, "shearcell: largest overlap during shear: %.6g d (last step %.6g d; safety.max_overlap %g)\n",
                sim.max_overlap_run, sim.max_overlap, cfg.max_overlap);
        if (stats.n_snapshots)
            fprintf(stderr, "shearcell: snapshots: %d written, %.3f MB in %.3f s (%.1f MB/s), %.2f%% of the loop\n",
                    stats.n_snapshots, stats.snapshot_bytes / 1e6, stats.snapshot_seconds,
                    stats.snapshot_seconds > 0 ? stats.snapshot_bytes / 1e6 / stats.snapshot_seconds : 0,
                    stats.loop_seconds > 0 ? 100 * stats.snapshot_seconds / stats.loop_seconds : 0);
        if (stats.n_checkpoints)
            fprintf(stderr, "shearcell: checkpoints: %d written, %.3f MB in %.3f s (%.1f MB/s), %.2f%% of the loop\n",
                    stats.n_checkpoints, stats.checkpoint_bytes / 1e6, stats.checkpoint_seconds,
                    stats.checkpoint_seconds > 0 ? stats.checkpoint_bytes / 1e6 / stats.checkpoint_seconds : 0,
                    stats.loop_seconds > 0 ? 100 * stats.checkpoint_seconds / stats.loop_seconds : 0);
    }
    timers_report(&sim.tm, stats.loop_seconds);
    {
        /* memory that scales with N, and what the processes really held */
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        double engine = par_sum_double(sim_memory_bytes(&sim));
        double rss = par_sum_double((double)ru.ru_maxrss * 1024.0);
        if (root)
            fprintf(stderr, "shearcell: memory: engine arrays %.0f bytes/disc at their peak; peak resident set %.1f MB "
                            "over %d rank(s) (%.0f bytes/disc)\n", engine / (double)cfg.n_discs,
                    rss / 1048576.0, par_size(), rss / (double)cfg.n_discs);
    }
    if (root) {
        printf("particle-steps/s: %.6g\n", stats.particle_steps_per_second);
        if (!status) printf("wrote %s\n", ts_path);
    }
    free(ini);
    snapshot_catalog_free(&cat);
    sim_free(&sim);
    finish(status);
}
