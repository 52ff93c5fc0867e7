/* OSMesa backend: a 3.3 core profile context from OSMesaCreateContextAttribs (llvmpipe hands
 * back 4.5). OSMesa insists on a colour buffer at MakeCurrent, but the renderer draws into
 * its own framebuffer object, so a tiny buffer is enough. */
#include <GL/osmesa.h>
#include <stdlib.h>

#include "render/context.h"
#include "render/render.h"

typedef struct osmesa_impl {
  OSMesaContext context;
  unsigned char buffer[4 * 4 * 4];
} osmesa_impl;

static crater_gl_proc osmesa_get_proc(void *impl, const char *name) {
  (void)impl;
  return (crater_gl_proc)OSMesaGetProcAddress(name);
}

static int osmesa_make_current(void *impl) {
  osmesa_impl *o = impl;
  return OSMesaMakeCurrent(o->context, o->buffer, GL_UNSIGNED_BYTE, 4, 4) ? 0 : -1;
}

static void osmesa_destroy(void *impl) {
  osmesa_impl *o = impl;
  if (!o) return;
  if (o->context) OSMesaDestroyContext(o->context);
  free(o);
}

int crater_gl_osmesa_create(crater_gl_context *ctx, crater_error *err) {
  static const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                                OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                                OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                                OSMESA_CONTEXT_MAJOR_VERSION, 3,
                                OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  osmesa_impl *o = crater_calloc(1, sizeof *o);
  o->context = OSMesaCreateContextAttribs(attribs, NULL);
  if (!o->context) {
    free(o);
    return crater_fail(err, 1, "OSMesa: cannot create a 3.3 core profile context "
                               "(OSMesaCreateContextAttribs returned NULL)");
  }
  if (!OSMesaMakeCurrent(o->context, o->buffer, GL_UNSIGNED_BYTE, 4, 4)) {
    osmesa_destroy(o);
    return crater_fail(err, 1, "OSMesa: OSMesaMakeCurrent failed");
  }
  ctx->backend = CRATER_GL_OSMESA;
  ctx->name = "OSMesa";
  ctx->impl = o;
  ctx->get_proc = osmesa_get_proc;
  ctx->make_current = osmesa_make_current;
  ctx->destroy = osmesa_destroy;
  return 0;
}
