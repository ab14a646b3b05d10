/* test_config.c: defaults, every-problem-at-once error reporting, --set
 * overrides and the INI round trip. */
#include "test_support.h"

/* Index of the first error line containing every one of the needles, or -1. */
static int find_line(const config_errors *e, const char *a, const char *b, const char *c)
{
    for (int i = 0; i < e->count; i++)
        if (strstr(e->lines[i], a) && (!b || strstr(e->lines[i], b)) && (!c || strstr(e->lines[i], c)))
            return i;
    return -1;
}

static void dump_errors(const config_errors *e)
{
    for (int i = 0; i < e->count; i++) fprintf(stderr, "  [%d] %s\n", i, e->lines[i]);
}

#define ASSERT_LINE(e, a, b, c)                                                              \
    do {                                                                                     \
        if (find_line((e), (a), (b), (c)) < 0) {                                             \
            dump_errors(e);                                                                  \
            fail_msg("no error line contains '%s' / '%s' / '%s'", (a), (b) ? (b) : "",       \
                     (c) ? (c) : "");                                                        \
        }                                                                                    \
    } while (0)

static void test_defaults_valid(void **state)
{
    (void)state;
    sc_config c;
    config_set_defaults(&c);
    config_errors e = {0};
    config_parse(&c, NULL, "defaults", NULL, 0, &e);
    config_validate(&c, 1, &e);
    config_validate(&c, 2, &e);
    if (e.count) dump_errors(&e);
    assert_int_equal(e.count, 0);
    /* the defaults MODEL.md prescribes: dt = t_0/10, five layers excluded
     * next to each wall, 60 samples per period */
    assert_true(c.dt_over_t0 == 0.1 && c.bulk_margin == 5 && c.samples_per_period == 60);
    assert_true(c.dt_over_t0 <= DT_OVER_T0_MAX);
    /* the INI of the defaults parses back without a single error */
    char *ini = config_to_ini(&c);
    sc_config c2;
    config_set_defaults(&c2);
    config_parse(&c2, ini, "defaults.ini", NULL, 0, &e);
    assert_int_equal(e.count, 0);
    free(ini);
    config_errors_free(&e);
}

/* One file with many problems: every one is reported, in one list, each line
 * naming the key, the bad value and (for values) the allowed range. */
static void test_all_errors_together(void **state)
{
    (void)state;
    const char *ini =
        "[system]\n"
        "n_discs = 10\n"           /* valid alone, too few for the channel (validate) */
        "polydispersity = 1\n"     /* [0, 1) */
        "bogus_key = 3\n"          /* unknown */
        "[contact]\n"
        "mu_p = -1\n"              /* [0, 10] */
        "[shear]\n"
        "J = 0\n"                  /* (0, 1] */
        "J = 0.5\n"                /* duplicate */
        "[integrator]\n"
        "dt_over_t0 = 0.75\n"      /* above DT_OVER_T0_MAX */
        "skin = 1e-2x\n";          /* malformed number */
    sc_config c;
    config_set_defaults(&c);
    config_errors e = {0};
    config_parse(&c, ini, "bad.ini", NULL, 0, &e);
    config_validate(&c, 64, &e); /* 32 d over 64 ranks: strips of 0.5 d < 1.5 d */

    ASSERT_LINE(&e, "system.bogus_key", "unknown", NULL);
    ASSERT_LINE(&e, "shear.J", "duplicate", "0.5");
    ASSERT_LINE(&e, "integrator.skin", "'1e-2x'", "allowed: (0, 2]");
    ASSERT_LINE(&e, "shear.J = 0 ", "out of range", "allowed: (0, 1]");
    ASSERT_LINE(&e, "contact.mu_p = -1", "out of range", "allowed: [0, 10]");
    ASSERT_LINE(&e, "system.polydispersity = 1", "out of range", "allowed: [0, 1)");
    ASSERT_LINE(&e, "integrator.dt_over_t0 = 0.75", "out of range", "allowed: (0, 0.3]");
    ASSERT_LINE(&e, "system.n_discs = 10", "too few", "allowed: n_discs >=");
    char most[64]; /* the largest rank count whose strips are a halo width wide */
    snprintf(most, sizeof most, "at most %d ranks", (int)floor(32.0 / config_halo_width(&c)));
    const char *most_text = most;
    ASSERT_LINE(&e, "system.length_x = 32", "64 ranks", most_text);
    /* nothing else, nothing twice: exactly these nine problems */
    if (e.count != 9) dump_errors(&e);
    assert_int_equal(e.count, 9);
    /* every line names its source or the key it is about */
    for (int i = 0; i < e.count; i++)
        assert_true(strstr(e.lines[i], "bad.ini") || strstr(e.lines[i], "system."));
    /* rejected values leave the field as it was */
    sc_config d0 = ts_default_config();
    TS_ASSERT_BITS(c.mu_p, d0.mu_p);
    TS_ASSERT_BITS(c.J, d0.J);
    TS_ASSERT_BITS(c.skin, d0.skin);
    TS_ASSERT_BITS(c.polydispersity, d0.polydispersity);
    TS_ASSERT_BITS(c.dt_over_t0, d0.dt_over_t0);
    assert_true(c.n_discs == 10);
    config_errors_free(&e);
    assert_int_equal(e.count, 0);
}

static void test_overrides(void **state)
{
    (void)state;
    sc_config c;
    config_set_defaults(&c);
    config_errors e = {0};
    char *good[] = {"shear.J=0.003", "system.n_discs=500", "shear.mode=steady",
                    "output.dir=/tmp/some dir", "contact.mu_p=0"};
    /* an override beats the file, and is not a duplicate of it */
    config_parse(&c, "[shear]\nJ = 0.02\n", "file.ini", good, 5, &e);
    if (e.count) dump_errors(&e);
    assert_int_equal(e.count, 0);
    assert_true(c.J == 0.003 && c.n_discs == 500 && c.mode == SHEAR_STEADY && c.mu_p == 0.0);
    assert_string_equal(c.dir, "/tmp/some dir");

    char *bad[] = {"shear.J",            /* no '=' */
                   "nodot=3",            /* no section */
                   "shear.nope=1",       /* unknown key */
                   "contact.mu_p=abc",   /* not a number */
                   "shear.J=2",          /* out of range */
                   "shear.mode=sideways" /* not an allowed word */};
    config_parse(&c, NULL, "none", bad, 6, &e);
    ASSERT_LINE(&e, "'shear.J'", "section.key=value", NULL);
    ASSERT_LINE(&e, "'nodot=3'", "section.key=value", NULL);
    ASSERT_LINE(&e, "shear.nope", "unknown", NULL);
    ASSERT_LINE(&e, "contact.mu_p", "'abc'", "allowed: [0, 10]");
    ASSERT_LINE(&e, "shear.J = 2", "out of range", "allowed: (0, 1]");
    ASSERT_LINE(&e, "shear.mode", "'sideways'", "steady | oscillatory");
    assert_int_equal(e.count, 6);
    assert_true(c.J == 0.003 && c.mu_p == 0.0 && c.mode == SHEAR_STEADY);
    config_errors_free(&e);
}

/* config_to_ini, parsed back, gives the same struct: every field, doubles
 * bitwise (written with %.17g).  The whole struct is also compared with
 * memcmp, so that a key added later without a round trip fails here (both
 * structs start from config_set_defaults' memset, so padding is zero). */
static void test_ini_round_trip(void **state)
{
    (void)state;
    sc_config c;
    config_set_defaults(&c);
    c.n_discs = 1234;
    c.length_x = 0.1 + 31.2;      /* not a short decimal */
    c.polydispersity = 1.0 / 3.0;
    c.seed = 4000000000LL;
    c.phi_start = 0.7777777777777777;
    c.kn_over_P = 12345.678901234567;
    c.kt_over_kn = 0.1 + 0.2;
    c.mu_p = 0.0;
    c.phi0 = 0.8;
    c.mode = SHEAR_STEADY;
    c.J = 3.3e-3;
    c.gamma0 = 0.7;
    c.dt_over_t0 = 0.05;
    c.skin = 0.25;
    c.pre_strain = 1.5;
    c.strain = 12;
    c.samples_per_period = 48;
    c.sample_strain = 0.02;
    c.progress_seconds = 0;
    c.bulk_margin = 4.5;
    c.fabric_bins = 18;
    c.max_overlap = 0.05;
    strcpy(c.dir, "runs/a b");
    char *ini = config_to_ini(&c);
    sc_config c2;
    config_set_defaults(&c2);
    config_errors e = {0};
    config_parse(&c2, ini, "roundtrip.ini", NULL, 0, &e);
    if (e.count) dump_errors(&e);
    assert_int_equal(e.count, 0);
    assert_true(c2.n_discs == c.n_discs);
    TS_ASSERT_BITS(c2.length_x, c.length_x);
    TS_ASSERT_BITS(c2.polydispersity, c.polydispersity);
    assert_true(c2.seed == c.seed);
    TS_ASSERT_BITS(c2.phi_start, c.phi_start);
    TS_ASSERT_BITS(c2.kn_over_P, c.kn_over_P);
    TS_ASSERT_BITS(c2.kt_over_kn, c.kt_over_kn);
    TS_ASSERT_BITS(c2.mu_p, c.mu_p);
    TS_ASSERT_BITS(c2.phi0, c.phi0);
    assert_int_equal(c2.mode, c.mode);
    TS_ASSERT_BITS(c2.J, c.J);
    TS_ASSERT_BITS(c2.gamma0, c.gamma0);
    assert_int_equal(c2.scheme, c.scheme);
    TS_ASSERT_BITS(c2.dt_over_t0, c.dt_over_t0);
    TS_ASSERT_BITS(c2.skin, c.skin);
    TS_ASSERT_BITS(c2.pre_strain, c.pre_strain);
    TS_ASSERT_BITS(c2.strain, c.strain);
    assert_true(c2.samples_per_period == c.samples_per_period);
    TS_ASSERT_BITS(c2.sample_strain, c.sample_strain);
    TS_ASSERT_BITS(c2.progress_seconds, c.progress_seconds);
    TS_ASSERT_BITS(c2.bulk_margin, c.bulk_margin);
    assert_true(c2.fabric_bins == c.fabric_bins);
    TS_ASSERT_BITS(c2.max_overlap, c.max_overlap);
    assert_string_equal(c2.dir, c.dir);
    assert_int_equal(memcmp(&c, &c2, sizeof c), 0);
    /* and the text is a fixed point */
    char *ini2 = config_to_ini(&c2);
    assert_string_equal(ini, ini2);
    free(ini);
    free(ini2);
    config_errors_free(&e);
}

/* The key table's restart column and the comparison that walks the table:
 * what a restart may set, and the first other key that differs, by name. */
static void test_restart_keys_and_differences(void **state)
{
    (void)state;
    assert_true(config_restart_may_set("run.strain=20"));
    assert_true(config_restart_may_set("run.progress_seconds=0"));
    assert_true(config_restart_may_set("output.dir=elsewhere"));
    assert_false(config_restart_may_set("contact.mu_p=0"));
    assert_false(config_restart_may_set("run.pre_strain=3"));
    assert_false(config_restart_may_set("run.strainx=3")); /* a prefix is not the key */
    assert_false(config_restart_may_set("no.such=1"));
    sc_config a, b;
    config_set_defaults(&a);
    config_set_defaults(&b);
    char why[256] = "";
    assert_int_equal(config_first_difference(&a, &b, why, sizeof why), 0);
    b.strain = a.strain + 5; /* a restart may change it */
    snprintf(b.dir, sizeof b.dir, "%s", "elsewhere");
    assert_int_equal(config_first_difference(&a, &b, why, sizeof why), 0);
    b.mu_p = 0.25;
    assert_int_equal(config_first_difference(&a, &b, why, sizeof why), 1);
    assert_string_equal(why, "contact.mu_p = 0.40000000000000002 vs mu_p = 0.25");
    /* the list a refusal prints comes from the same column */
    char keys[256];
    config_restart_keys(keys, sizeof keys);
    assert_string_equal(keys, "run.strain, run.progress_seconds, output.*");
    char small[12];
    config_restart_keys(small, sizeof small); /* cut short, still terminated */
    assert_true(strlen(small) < sizeof small);
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_valid),
        cmocka_unit_test(test_all_errors_together),
        cmocka_unit_test(test_overrides),
        cmocka_unit_test(test_ini_round_trip),
        cmocka_unit_test(test_restart_keys_and_differences),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
