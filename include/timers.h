/* timers.h: where the wall time goes (reported as min/avg/max over ranks). */
#ifndef SHEARCELL_TIMERS_H
#define SHEARCELL_TIMERS_H

#include <stddef.h>

typedef enum {
    TIMER_FORCE, TIMER_NEIGHBOR, TIMER_INTEGRATE, TIMER_COMM, TIMER_SAMPLE, TIMER_OUTPUT,
    TIMER_DIAGNOSTICS, /* optional [diagnostics] (gathers included), docs/diagnostics.md */
    TIMER_COUNT
} timer_id;

typedef struct {
    double total[TIMER_COUNT];
    double started[TIMER_COUNT];
} timers;

extern const char *const TIMER_NAMES[TIMER_COUNT];
void timers_start(timers *t, timer_id id);
void timers_stop(timers *t, timer_id id);
/* Rank 0 prints one line per timer: min/avg/max seconds and share of loop_seconds. */
void timers_report(const timers *t, double loop_seconds);
/* seconds as H:MM:SS into out (n bytes), or "unknown" when not finite, negative or over 1e8 s
 * (3 years: a rate estimated from too few steps), so that a progress line never shows an ETA it
 * cannot know as 0:00:00. */
void timers_format_hms(double seconds, char *out, size_t n);

#endif
