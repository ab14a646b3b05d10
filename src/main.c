/* main.c: command line, configuration, output directory, and the run. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "config.h"
#include "error.h"
#include "parallel.h"
#include "run.h"
#include "sim.h"
#include "timeseries_io.h"

static const char *USAGE =
    "usage: shearcell [CONFIG.ini] [--set section.key=value]... [--force] [--print-config]\n"
    "       shearcell --help | --version\n"
    "\n"
    "Shears a 2D channel of polydisperse discs between rough walls at imposed pressure\n"
    "(overdamped scheme, MODEL.md) and writes OUTPUT_DIR/timeseries.h5 and run.ini.\n"
    "Without CONFIG.ini the built-in default scene runs (1000 frictional discs, oscillatory).\n"
    "\n"
    "  --set k=v       override one key (repeatable), after the file\n"
    "  --force         replace the results already in output.dir\n"
    "  --print-config  print the configuration that would be used, then exit\n"
    "\n"
    "exit codes: 0 done, 1 runtime/I-O error, 2 bad input, 3 numerical trouble (dump written)\n"
    "\nkeys:\n";

/* Every rank ends here with the same code; rank 0 has said why. */
static _Noreturn void finish(int code)
{
    par_finalize();
    exit(code);
}

static char *read_file(const char *path)
{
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

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    const int root = par_rank() == 0;
    const char *config_path = NULL;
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
        } else if (!strcmp(a, "--set")) {
            if (i + 1 >= argc) {
                if (root) fprintf(stderr, "shearcell: --set needs section.key=value\n");
                bad_args = 1;
            } else overrides[n_overrides++] = argv[++i];
        } else if (!strncmp(a, "--set=", 6)) {
            overrides[n_overrides++] = argv[i] + 6;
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
    if (bad_args) finish(EXIT_USAGE);

    /* rank 0 reads, every rank parses the same text: errors are collective */
    char *text = NULL;
    int unreadable = 0;
    if (root && config_path) {
        text = read_file(config_path);
        if (!text) {
            fprintf(stderr, "shearcell: cannot read configuration file '%s': %s\n", config_path, strerror(errno));
            unreadable = 1;
        }
    }
    par_bcast_int(&unreadable);
    if (unreadable) finish(EXIT_USAGE);
    if (config_path) par_bcast_string(&text);

    sc_config cfg;
    config_set_defaults(&cfg);
    config_errors errs = {0};
    config_parse(&cfg, text, config_path ? config_path : "built-in default", overrides, n_overrides, &errs);
    if (errs.count == 0) config_validate(&cfg, par_size(), &errs);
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

    /* the output directory: never overwrite results without --force */
    char ts_path[1200], ini_path[1200];
    snprintf(ts_path, sizeof ts_path, "%s/timeseries.h5", cfg.dir);
    snprintf(ini_path, sizeof ini_path, "%s/run.ini", cfg.dir);
    int status = 0;
    if (root) {
        if ((file_exists(ts_path) || file_exists(ini_path)) && !force) {
            fprintf(stderr, "shearcell: output.dir = '%s' already holds results (timeseries.h5 or run.ini); "
                            "choose another output.dir or pass --force to replace them\n", cfg.dir);
            status = EXIT_USAGE;
        } else if (mkdir_p(cfg.dir)) {
            fprintf(stderr, "shearcell: cannot create output.dir = '%s': %s\n", cfg.dir, strerror(errno));
            status = EXIT_RUNTIME;
        }
    }
    par_bcast_int(&status);
    if (status) finish(status);

    simulation sim;
    double t_prep = par_wtime();
    if (root)
        fprintf(stderr, "shearcell %s: %lld discs, L_x %g, %d rank(s), %s shear, J %g%s; preparing the packing\n",
                SHEARCELL_VERSION, (long long)cfg.n_discs, cfg.length_x, par_size(),
                cfg.mode == SHEAR_STEADY ? "steady" : "oscillatory", cfg.J,
                cfg.mode == SHEAR_STEADY ? "" : " (peak)");
    status = sim_create(&sim, &cfg);
    if (status) finish(status);
    if (root)
        fprintf(stderr, "shearcell: packing ready in %.1f s (H %.3f); dt/t0 %.4g, %lld steps per sample, %lld samples\n",
                par_wtime() - t_prep, walls_height(&sim.wl), sim.sched.dt / config_t0(&cfg),
                (long long)sim.sched.steps_per_sample, (long long)sim.sched.n_samples);

    timeseries_writer *tw = NULL;
    if (root) {
        if (force) {
            remove(ts_path);
            remove(ini_path);
        }
        FILE *f = fopen(ini_path, "w");
        if (!f || fputs(ini, f) < 0 || fclose(f)) {
            fprintf(stderr, "shearcell: cannot write %s\n", ini_path);
            status = EXIT_RUNTIME;
        } else {
            tw = timeseries_create(ts_path, &cfg, &sim.sched, ini);
            if (!tw) status = EXIT_RUNTIME;
        }
    }
    par_bcast_int(&status);
    if (status) finish(status);

    run_stats stats;
    status = run_shear(&sim, tw, cfg.dir, &stats);
    if (root && timeseries_close(tw) && !status) status = EXIT_RUNTIME;
    par_bcast_int(&status);
    if (root) {
        fprintf(stderr, "shearcell: %lld steps in %.2f s, %lld neighbour-list builds\n", stats.steps,
                stats.loop_seconds, (long long)sim.n_rebuilds);
    }
    timers_report(&sim.tm, stats.loop_seconds);
    if (root) {
        printf("particle-steps/s: %.6g\n", stats.particle_steps_per_second);
        if (!status) printf("wrote %s\n", ts_path);
    }
    free(ini);
    sim_free(&sim);
    finish(status);
}
