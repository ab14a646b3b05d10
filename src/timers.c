/* timers.c: coarse wall-clock timers of the step loop. */
#include "timers.h"

#include <stdio.h>

#include "parallel.h"

const char *const TIMER_NAMES[TIMER_COUNT] = {"forces", "neighbour lists", "integration",
                                              "communication", "sampling", "output",
                                              "diagnostics"};

void timers_start(timers *t, timer_id id) { t->started[id] = par_wtime(); }
void timers_stop(timers *t, timer_id id) { t->total[id] += par_wtime() - t->started[id]; }

void timers_report(const timers *t, double loop_seconds)
{
    int P = par_size();
    for (int k = 0; k < TIMER_COUNT; k++) {
        double mn = par_min_double(t->total[k]), mx = par_max_double(t->total[k]);
        double avg = par_sum_double(t->total[k]) / P;
        if (par_rank() == 0)
            fprintf(stderr, "  time %-16s min %8.3f s  avg %8.3f s  max %8.3f s  (%5.1f%%)\n",
                    TIMER_NAMES[k], mn, avg, mx, loop_seconds > 0 ? 100.0 * avg / loop_seconds : 0.0);
    }
}

void timers_format_hms(double seconds, char *out, size_t n)
{
    if (!(seconds >= 0 && seconds <= 1e8)) { /* NaN fails both */
        snprintf(out, n, "unknown");
        return;
    }
    long s = (long)(seconds + 0.5);
    snprintf(out, n, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
}
