/* Libraries opened at run time, not linked: the GL backends' (a machine without one still
 * renders through the other) and FFmpeg's, so that a command which draws no frame and writes
 * no movie does not load them (libOSMesa brings LLVM; FFmpeg about a hundred libraries). */
#ifndef CRATER_UTIL_LIBRARY_H
#define CRATER_UTIL_LIBRARY_H

#include "util/util.h"

/* Opens soname (never closed: Mesa's libraries register exit handlers) and resolves each of
 * names[k] into *slots[k]; errors name the user (`what`), the library and the missing symbol. */
int crater_library_open(const char *what, const char *soname, const char *const *names, void **const *slots,
                        int count, void **library, crater_error *err);

#endif
