/* Off-screen GL contexts: OSMesa (default) or EGL surfaceless. Either way the renderer draws
 * into its own framebuffer object, so neither backend needs a window-system surface, and
 * every GL entry point comes from the backend's GetProcAddress into a crater_gl table. */
#ifndef CRATER_RENDER_CONTEXT_H
#define CRATER_RENDER_CONTEXT_H

#include "util/library.h"
#include "util/util.h"

typedef void (*crater_gl_proc)(void);

typedef struct crater_gl_context {
  int backend;                     /* CRATER_GL_OSMESA or CRATER_GL_EGL */
  const char *name;                /* "OSMesa" or "EGL" */
  void *impl;
  crater_gl_proc (*get_proc)(void *impl, const char *name);
  int (*make_current)(void *impl);   /* 0 on success */
  void (*destroy)(void *impl);
} crater_gl_context;

/* Each creates a 3.3 core context and makes it current on the calling thread. */
int crater_gl_osmesa_create(crater_gl_context *ctx, crater_error *err);
int crater_gl_egl_create(crater_gl_context *ctx, crater_error *err);

#endif
