/* The GL libraries are opened at run time (context.h): a machine without one still renders
 * through the other, and a command that draws nothing does not load them. */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>

#include "render/context.h"

int crater_gl_library_open(const char *backend, const char *soname, const char *const *names, void **const *slots,
                           int count, void **library, crater_error *err) {
  *library = dlopen(soname, RTLD_NOW | RTLD_LOCAL);
  if (!*library) {
    const char *why = dlerror();
    return crater_fail(err, 1, "%s: cannot load %s (%s)", backend, soname, why ? why : "unknown");
  }
  for (int k = 0; k < count; k++) /* dlsym returns void*; POSIX guarantees it converts to a function pointer */
    if (!(*slots[k] = dlsym(*library, names[k])))
      return crater_fail(err, 1, "%s: %s missing from %s", backend, names[k], soname);
  return 0;
}
