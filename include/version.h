/* version.h: the code's version and the revision it was built from, which
 * every output file records (h5_schema.c's provenance writer). */
#ifndef SHEARCELL_VERSION_H
#define SHEARCELL_VERSION_H

#define SHEARCELL_VERSION "0.1.0"

/* `git describe` of the build (src/version.c is the only object that sees
 * it, so a commit does not rebuild everything). */
const char *shearcell_revision(void);

#endif
