/* version.c: the build's revision (see version.h). */
#include "version.h"

#ifndef SHEARCELL_REVISION
#define SHEARCELL_REVISION "unknown"
#endif

const char *shearcell_revision(void) { return SHEARCELL_REVISION; }
