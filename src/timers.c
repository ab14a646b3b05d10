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
