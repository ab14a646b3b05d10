/* signals.h: SIGTERM / SIGUSR1 (what SLURM sends before a time limit) ask
 * the run to checkpoint and stop.  The handler only sets a flag; the run
 * OR-reduces it over ranks at sample boundaries. */
#ifndef SHEARCELL_SIGNALS_H
#define SHEARCELL_SIGNALS_H

void signals_install(void);
/* The signal number received (0: none yet). */
int signals_pending(void);

#endif
