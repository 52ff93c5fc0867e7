/* EGL surfaceless backend (EGL_MESA_platform_surfaceless): no window system and no default
 * framebuffer, which is fine because the renderer draws into its own framebuffer object.
 * libEGL is opened at run time with dlopen, so a machine without it still renders through
 * OSMesa, and asking for EGL there is a clear error rather than a failed start-up. GL calls
 * go through eglGetProcAddress (EGL 1.5 returns core entry points too). */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>

#include "render/context.h"
#include "render/render.h"

#ifdef CRATER_HAVE_EGL
#define EGL_EGL_PROTOTYPES 0
#include <EGL/egl.h>
#include <EGL/eglext.h>

typedef struct egl_impl {
  void *library;
  EGLDisplay display;
  EGLContext context;
  PFNEGLGETPROCADDRESSPROC GetProcAddress;
  PFNEGLMAKECURRENTPROC MakeCurrent;
  PFNEGLDESTROYCONTEXTPROC DestroyContext;
  PFNEGLTERMINATEPROC Terminate;
} egl_impl;

static crater_gl_proc egl_get_proc(void *impl, const char *name) {
  egl_impl *e = impl;
  return (crater_gl_proc)e->GetProcAddress(name);
}

static int egl_make_current(void *impl) {
  egl_impl *e = impl;
  return e->MakeCurrent(e->display, EGL_NO_SURFACE, EGL_NO_SURFACE, e->context) ? 0 : -1;
}

static void egl_destroy(void *impl) {
  egl_impl *e = impl;
  if (!e) return;
  if (e->display != EGL_NO_DISPLAY) {
    if (e->MakeCurrent) e->MakeCurrent(e->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (e->context != EGL_NO_CONTEXT && e->DestroyContext) e->DestroyContext(e->display, e->context);
    if (e->Terminate) e->Terminate(e->display);
  }
  /* the library stays loaded: Mesa's EGL registers exit handlers that must not be unmapped */
  free(e);
}

int crater_gl_egl_create(crater_gl_context *ctx, crater_error *err) {
  egl_impl *e = crater_calloc(1, sizeof *e);
  e->display = EGL_NO_DISPLAY;
  e->context = EGL_NO_CONTEXT;
  PFNEGLGETERRORPROC GetError;
  PFNEGLINITIALIZEPROC Initialize;
  PFNEGLBINDAPIPROC BindAPI;
  PFNEGLCHOOSECONFIGPROC ChooseConfig;
  PFNEGLCREATECONTEXTPROC CreateContext;
  PFNEGLQUERYSTRINGPROC QueryString;
  static const char *const names[] = {"eglGetProcAddress", "eglMakeCurrent", "eglDestroyContext", "eglTerminate",
                                      "eglGetError",       "eglInitialize",  "eglBindAPI",        "eglChooseConfig",
                                      "eglCreateContext",  "eglQueryString"};
  void **const slots[] = {(void **)&e->GetProcAddress, (void **)&e->MakeCurrent, (void **)&e->DestroyContext,
                          (void **)&e->Terminate,      (void **)&GetError,       (void **)&Initialize,
                          (void **)&BindAPI,           (void **)&ChooseConfig,   (void **)&CreateContext,
                          (void **)&QueryString};
  if (crater_library_open("EGL", "libEGL.so.1", names, slots, (int)(sizeof names / sizeof names[0]), &e->library,
                             err)) {
    egl_destroy(e);
    return 1;
  }

  const char *client_ext = QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplay =
      (PFNEGLGETPLATFORMDISPLAYEXTPROC)e->GetProcAddress("eglGetPlatformDisplayEXT");
  if (!client_ext || !GetPlatformDisplay) {
    egl_destroy(e);
    return crater_fail(err, 1, "EGL: no client extensions or eglGetPlatformDisplayEXT "
                               "(EGL_EXT_platform_base is needed for a surfaceless display)");
  }
  e->display = GetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
  EGLint major = 0, minor = 0;
  if (e->display == EGL_NO_DISPLAY || !Initialize(e->display, &major, &minor)) {
    EGLint code = GetError();
    e->display = EGL_NO_DISPLAY;
    egl_destroy(e);
    return crater_fail(err, 1, "EGL: cannot initialise a surfaceless display (EGL error 0x%04x)",
                       (unsigned)code);
  }
  if (!BindAPI(EGL_OPENGL_API)) {
    egl_destroy(e);
    return crater_fail(err, 1, "EGL: desktop OpenGL is not available (eglBindAPI failed)");
  }
  static const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                          EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = NULL;
  EGLint configs = 0;
  if (!ChooseConfig(e->display, config_attribs, &config, 1, &configs) || configs < 1) {
    /* surfaceless contexts need no surface type; try again without asking for one */
    static const EGLint any_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    if (!ChooseConfig(e->display, any_attribs, &config, 1, &configs) || configs < 1) config = NULL;
  }
  static const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3,
                                           EGL_CONTEXT_MINOR_VERSION, 3,
                                           EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                           EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  e->context = CreateContext(e->display, config, EGL_NO_CONTEXT, context_attribs);
  if (e->context == EGL_NO_CONTEXT) {
    EGLint code = GetError();
    egl_destroy(e);
    return crater_fail(err, 1, "EGL: cannot create a 3.3 core context (EGL error 0x%04x)",
                       (unsigned)code);
  }
  if (!e->MakeCurrent(e->display, EGL_NO_SURFACE, EGL_NO_SURFACE, e->context)) {
    EGLint code = GetError();
    egl_destroy(e);
    return crater_fail(err, 1, "EGL: eglMakeCurrent without a surface failed (EGL error 0x%04x)",
                       (unsigned)code);
  }
  ctx->backend = CRATER_GL_EGL;
  ctx->name = "EGL";
  ctx->impl = e;
  ctx->get_proc = egl_get_proc;
  ctx->make_current = egl_make_current;
  ctx->destroy = egl_destroy;
  return 0;
}

#else

int crater_gl_egl_create(crater_gl_context *ctx, crater_error *err) {
  (void)ctx;
  return crater_fail(err, 1, "EGL: this crater was built without EGL headers "
                             "(pkg-config egl not found); use the OSMesa backend");
}

#endif
