/* test_timers.c: the progress line's ETA format (timers_format_hms). */
#include "test_support.h"

#include "timers.h"

static void check(double seconds, const char *want)
{
    char out[32];
    timers_format_hms(seconds, out, sizeof out);
    assert_string_equal(out, want);
}

/* H:MM:SS rounded to the second, hours unbounded */
static void test_format(void **state)
{
    (void)state;
    check(0.0, "0:00:00");
    check(3661.4, "1:01:01");
    check(59.5, "0:01:00");
    check(359999.6, "100:00:00");
    check(1e8, "27777:46:40");
}

/* an ETA that cannot be known (no rate yet, or one from too few steps) is not 0:00:00 */
static void test_unknown(void **state)
{
    (void)state;
    check(-1.0, "unknown");
    check(1.0000001e8, "unknown");
    check(NAN, "unknown");
    check(INFINITY, "unknown");
}

int main(int argc, char **argv)
{
    ts_mpi_init(&argc, &argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format),
        cmocka_unit_test(test_unknown),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    par_finalize();
    return rc ? 1 : 0;
}
