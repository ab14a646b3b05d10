/* timers.h: where the wall time goes (reported as min/avg/max over ranks). */
#ifndef SHEARCELL_TIMERS_H
#define SHEARCELL_TIMERS_H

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

#endif
