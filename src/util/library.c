#define _POSIX_C_SOURCE 200809L
#include "util/library.h"

#include <dlfcn.h>

int crater_library_open(const char *what, const char *soname, const char *const *names, void **const *slots,
                        int count, void **library, crater_error *err) {
  *library = dlopen(soname, RTLD_NOW | RTLD_LOCAL);
  if (!*library) {
    const char *why = dlerror();
    return crater_fail(err, 1, "%s: cannot load %s (%s)", what, soname, why ? why : "unknown");
  }
  for (int k = 0; k < count; k++) /* dlsym returns void*; POSIX guarantees it converts to a function pointer */
    if (!(*slots[k] = dlsym(*library, names[k])))
      return crater_fail(err, 1, "%s: %s missing from %s", what, names[k], soname);
  return 0;
}
