/* OSMesa backend: a 3.3 core profile context from OSMesaCreateContextAttribs (llvmpipe hands
 * back 4.5). OSMesa insists on a colour buffer at MakeCurrent, but the renderer draws into
 * its own framebuffer object, so a tiny buffer is enough.
 *
 * libOSMesa is opened at run time, the first time a frame is drawn, as libEGL is: it brings
 * LLVM, about 50 MiB of resident memory at load, which every command that draws nothing
 * (bench, check, a run with --no-render, a study's runs) would otherwise carry. */
#include <GL/osmesa.h>
#include <stdlib.h>

#include "render/context.h"
#include "render/render.h"

typedef struct osmesa_impl {
  OSMesaContext context;
  unsigned char buffer[4 * 4 * 4];
} osmesa_impl;

/* the library's four entry points; loaded once and never unloaded (LLVM registers exit
 * handlers, as Mesa's EGL does) */
static struct {
  int loaded;
  OSMesaContext (*CreateContextAttribs)(const int *, OSMesaContext);
  GLboolean (*MakeCurrent)(OSMesaContext, void *, GLenum, GLsizei, GLsizei);
  void (*DestroyContext)(OSMesaContext);
  OSMESAproc (*GetProcAddress)(const char *);
} osmesa;

static int osmesa_load(crater_error *err) {
  if (osmesa.loaded) return 0;
  static const char *const names[] = {"OSMesaCreateContextAttribs", "OSMesaMakeCurrent", "OSMesaDestroyContext",
                                      "OSMesaGetProcAddress"};
  void **const slots[] = {(void **)&osmesa.CreateContextAttribs, (void **)&osmesa.MakeCurrent,
                          (void **)&osmesa.DestroyContext, (void **)&osmesa.GetProcAddress};
  void *library;
  if (crater_library_open("OSMesa", "libOSMesa.so.8", names, slots, 4, &library, err)) return 1;
  osmesa.loaded = 1;
  return 0;
}

static crater_gl_proc osmesa_get_proc(void *impl, const char *name) {
  (void)impl;
  return (crater_gl_proc)osmesa.GetProcAddress(name);
}

static int osmesa_make_current(void *impl) {
  osmesa_impl *o = impl;
  return osmesa.MakeCurrent(o->context, o->buffer, GL_UNSIGNED_BYTE, 4, 4) ? 0 : -1;
}

static void osmesa_destroy(void *impl) {
  osmesa_impl *o = impl;
  if (!o) return;
  if (o->context) osmesa.DestroyContext(o->context);
  free(o);
}

int crater_gl_osmesa_create(crater_gl_context *ctx, crater_error *err) {
  static const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                                OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                                OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                                OSMESA_CONTEXT_MAJOR_VERSION, 3,
                                OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  if (osmesa_load(err)) return 1;
  osmesa_impl *o = crater_calloc(1, sizeof *o);
  o->context = osmesa.CreateContextAttribs(attribs, NULL);
  if (!o->context) {
    free(o);
    return crater_fail(err, 1, "OSMesa: cannot create a 3.3 core profile context "
                               "(OSMesaCreateContextAttribs returned NULL)");
  }
  if (!osmesa.MakeCurrent(o->context, o->buffer, GL_UNSIGNED_BYTE, 4, 4)) {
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
