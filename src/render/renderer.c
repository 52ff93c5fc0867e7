/* The GL half of rendering: draws a crater_draw_list off-screen and reads the frame back.
 *
 * Passes: (1) the hammer and the platen into a colour + depth texture pair; (2) the ghost
 * spheres of show = fragments, blended without depth writes; (3) the opaque sphere
 * impostors; (4) the faint wall outline, blended; (5) a full-screen pass into the frame FBO
 * that fills the background and applies screen-space ambient occlusion from the depth
 * texture (blended pixels over the background keep their coverage in alpha: the clear colour
 * is 0 and alpha accumulates as in `over`, so the background shows through by 1 - alpha);
 * (6) glReadPixels as GL_BGRA, which on little endian is Cairo's ARGB32, so (7) the overlay
 * is drawn straight onto the frame. The projection flips y, so GL's bottom-up rows come back
 * top-down and neither the read-back nor Cairo needs a flip.
 *
 * Every GL call goes through r->gl (see gl_api.h). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/context.h"
#include "render/render.h"
#include "render/render_internal.h"

#define CYLINDER_SEGMENTS 64
#define OUTLINE_SEGMENTS 96
#define OUTLINE_VERTICALS 16
#define BOND_SEGMENTS 12

typedef struct program {
  GLuint id;
  GLint view, proj, model, light, ghost, color, lit, clip_plane, inside_push;
  GLint color_tex, depth_tex, texel, near_plane, far_plane, proj_scale, ao_radius, ao_strength,
      sky_top, sky_bottom, flip;
} program;

struct crater_renderer {
  crater_gl_context ctx;
  crater_gl gl;
  int width, height;
  int ambient_occlusion;
  GLuint statistics_query;  /* 0: statistics off */
  char version[256], renderer_name[256];
  char shader_dir[4096];

  program sphere, mesh, post, bond;
  GLuint scene_fbo, scene_color, scene_depth;
  GLuint frame_fbo, frame_color;
  GLuint sphere_vao, sphere_vbo;
  size_t sphere_vbo_bytes;
  GLuint mesh_vao, mesh_vbo;
  GLuint hammer_vao, hammer_vbo; /* the hammer, in metres, made again when its shape changes */
  GLint hammer_count;
  double hammer_shape[3];        /* radius, height, rim of the mesh in hammer_vbo */
  GLint disc_first, disc_count, outline_first, outline_count;
  GLuint empty_vao;
  GLuint bond_vao, bond_mesh_vbo, bond_vbo; /* force chains: a unit cylinder side, and the instances */
  size_t bond_vbo_bytes;
  GLint bond_mesh_count;

  crater_draw_list list;
  crater_render_profile profile;
};

/* ---- small matrix helpers (column-major, as GL wants) ---- */
static void mat_identity(float m[16]) {
  memset(m, 0, 16 * sizeof *m);
  m[0] = m[5] = m[10] = m[15] = 1.0f;
}

static void look_at(const double eye[3], const double target[3], const double up_in[3], float m[16]) {
  double f[3], s[3], u[3], len;
  for (int k = 0; k < 3; k++) f[k] = target[k] - eye[k];
  len = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (int k = 0; k < 3; k++) f[k] /= len;
  double up[3] = {up_in[0], up_in[1], up_in[2]};
  /* looking straight down or up: any horizontal up will do */
  if (fabs(f[0] * up[0] + f[1] * up[1] + f[2] * up[2]) > 0.999) up[0] = 0.0, up[1] = 1.0, up[2] = 0.0;
  s[0] = f[1] * up[2] - f[2] * up[1];
  s[1] = f[2] * up[0] - f[0] * up[2];
  s[2] = f[0] * up[1] - f[1] * up[0];
  len = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (int k = 0; k < 3; k++) s[k] /= len;
  u[0] = s[1] * f[2] - s[2] * f[1];
  u[1] = s[2] * f[0] - s[0] * f[2];
  u[2] = s[0] * f[1] - s[1] * f[0];
  mat_identity(m);
  for (int k = 0; k < 3; k++) {
    m[4 * k + 0] = (float)s[k];
    m[4 * k + 1] = (float)u[k];
    m[4 * k + 2] = (float)-f[k];
  }
  m[12] = (float)-(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]);
  m[13] = (float)-(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]);
  m[14] = (float)(f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2]);
}

/* perspective with y flipped, so row 0 of the framebuffer is the top of the picture */
static void perspective_flipped(double fov_y_deg, double aspect, double z_near, double z_far, float m[16]) {
  double f = 1.0 / tan(0.5 * fov_y_deg * 3.14159265358979323846 / 180.0);
  memset(m, 0, 16 * sizeof *m);
  m[0] = (float)(f / aspect);
  m[5] = (float)-f;
  m[10] = (float)((z_far + z_near) / (z_near - z_far));
  m[11] = -1.0f;
  m[14] = (float)(2.0 * z_far * z_near / (z_near - z_far));
}

/* ---- shaders ---- */
static int find_shader_dir(char *out, size_t n, crater_error *err) {
  const char *candidates[3];
  int count = 0;
  const char *env = getenv("CRATER_SHADER_DIR");
  if (env && *env) candidates[count++] = env;
#ifdef CRATER_SHADER_SOURCE_DIR
  candidates[count++] = CRATER_SHADER_SOURCE_DIR;
#endif
#ifdef CRATER_SHADER_INSTALL_DIR
  candidates[count++] = CRATER_SHADER_INSTALL_DIR;
#endif
  char tried[2048] = "";
  for (int i = 0; i < count; i++) {
    char probe[4200];
    snprintf(probe, sizeof probe, "%s/sphere.vert", candidates[i]);
    if (crater_file_exists(probe)) {
      snprintf(out, n, "%s", candidates[i]);
      return 0;
    }
    size_t used = strlen(tried);
    snprintf(tried + used, sizeof tried - used, "%s%s", used ? ", " : "", candidates[i]);
  }
  return crater_fail(err, 1, "render: shaders not found (looked for sphere.vert in %s; set "
                             "CRATER_SHADER_DIR)", count ? tried : "no folder");
}

static char *read_text(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 4096, len = 0;
  char *buf = crater_alloc(cap);
  size_t got;
  while ((got = fread(buf + len, 1, cap - len - 1, f)) > 0) {
    len += got;
    if (cap - len - 1 == 0) buf = crater_realloc(buf, cap *= 2);
  }
  fclose(f);
  buf[len] = '\0';
  return buf;
}

static GLuint compile_shader(crater_renderer *r, GLenum type, const char *file, crater_error *err) {
  crater_gl *gl = &r->gl;
  char path[4200];
  snprintf(path, sizeof path, "%s/%s", r->shader_dir, file);
  char *source = read_text(path);
  if (!source) {
    crater_fail(err, 1, "render: cannot read shader %s", path);
    return 0;
  }
  GLuint shader = gl->CreateShader(type);
  const char *sources[1] = {source};
  gl->ShaderSource(shader, 1, sources, NULL);
  gl->CompileShader(shader);
  free(source);
  GLint ok = 0;
  gl->GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[768] = "";
    gl->GetShaderInfoLog(shader, sizeof log, NULL, log);
    gl->DeleteShader(shader);
    crater_fail(err, 1, "render: shader %s does not compile:\n%s", path, log);
    return 0;
  }
  return shader;
}

static int build_program(crater_renderer *r, program *p, const char *vert, const char *frag,
                         crater_error *err) {
  crater_gl *gl = &r->gl;
  GLuint vs = compile_shader(r, GL_VERTEX_SHADER, vert, err);
  if (!vs) return -1;
  GLuint fs = compile_shader(r, GL_FRAGMENT_SHADER, frag, err);
  if (!fs) {
    gl->DeleteShader(vs);
    return -1;
  }
  p->id = gl->CreateProgram();
  gl->AttachShader(p->id, vs);
  gl->AttachShader(p->id, fs);
  gl->LinkProgram(p->id);
  gl->DeleteShader(vs);
  gl->DeleteShader(fs);
  GLint ok = 0;
  gl->GetProgramiv(p->id, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[768] = "";
    gl->GetProgramInfoLog(p->id, sizeof log, NULL, log);
    return crater_fail(err, 1, "render: shaders %s + %s do not link:\n%s", vert, frag, log);
  }
#define U(field, name) p->field = gl->GetUniformLocation(p->id, name)
  U(view, "u_view"); U(proj, "u_proj"); U(model, "u_model"); U(light, "u_light");
  U(ghost, "u_ghost"); U(color, "u_color"); U(lit, "u_lit"); U(clip_plane, "u_clip_plane"); U(inside_push, "u_inside_push");
  U(color_tex, "u_color"); U(depth_tex, "u_depth"); U(texel, "u_texel"); U(near_plane, "u_near");
  U(far_plane, "u_far"); U(proj_scale, "u_proj_scale"); U(ao_radius, "u_ao_radius");
  U(ao_strength, "u_ao_strength"); U(sky_top, "u_sky_top"); U(sky_bottom, "u_sky_bottom");
  U(flip, "u_flip");
#undef U
  return 0;
}

/* ---- geometry: a unit cylinder (r 1, z in [-0.5, 0.5]), a unit disc, the wall outline ---- */
typedef struct vertex { float p[3], n[3]; } vertex;
typedef CRATER_ARRAY(vertex) vertex_array;

static void push_vertex(vertex_array *a, double x, double y, double z, double nx, double ny, double nz) {
  vertex v = {{(float)x, (float)y, (float)z}, {(float)nx, (float)ny, (float)nz}};
  crater_array_push(*a, v);
}

/* A vertex array and buffer for meshes of `vertex` (position, normal), both left bound. */
static void mesh_buffers(crater_gl *gl, GLuint *vao, GLuint *vbo) {
  gl->GenVertexArrays(1, vao);
  gl->BindVertexArray(*vao);
  gl->GenBuffers(1, vbo);
  gl->BindBuffer(GL_ARRAY_BUFFER, *vbo);
  gl->EnableVertexAttribArray(0);
  gl->VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(vertex), (void *)0);
  gl->EnableVertexAttribArray(1);
  gl->VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(vertex), (void *)(3 * sizeof(float)));
}

static void build_geometry(crater_renderer *r) {
  crater_gl *gl = &r->gl;
  vertex_array v = {0};
  const double two_pi = 2.0 * 3.14159265358979323846;
  r->disc_first = (GLint)v.count;
  for (int i = 0; i < CYLINDER_SEGMENTS; i++) {
    double a0 = two_pi * i / CYLINDER_SEGMENTS, a1 = two_pi * (i + 1) / CYLINDER_SEGMENTS;
    push_vertex(&v, 0, 0, 0, 0, 0, 1);
    push_vertex(&v, cos(a0), sin(a0), 0, 0, 0, 1);
    push_vertex(&v, cos(a1), sin(a1), 0, 0, 0, 1);
  }
  r->disc_count = (GLint)v.count - r->disc_first;
  /* outline of a unit-radius, unit-height wall: two rings and some verticals, as GL_LINES */
  r->outline_first = (GLint)v.count;
  for (int ring = 0; ring < 2; ring++)
    for (int i = 0; i < OUTLINE_SEGMENTS; i++) {
      double a0 = two_pi * i / OUTLINE_SEGMENTS, a1 = two_pi * (i + 1) / OUTLINE_SEGMENTS;
      push_vertex(&v, cos(a0), sin(a0), ring, 0, 0, 1);
      push_vertex(&v, cos(a1), sin(a1), ring, 0, 0, 1);
    }
  for (int i = 0; i < OUTLINE_VERTICALS; i++) {
    double a = two_pi * i / OUTLINE_VERTICALS;
    push_vertex(&v, cos(a), sin(a), 0, 0, 0, 1);
    push_vertex(&v, cos(a), sin(a), 1, 0, 0, 1);
  }
  r->outline_count = (GLint)v.count - r->outline_first;

  mesh_buffers(gl, &r->mesh_vao, &r->mesh_vbo);
  gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(v.count * sizeof(vertex)), v.data, GL_STATIC_DRAW);
  crater_array_free(v);

  gl->GenVertexArrays(1, &r->sphere_vao);
  gl->BindVertexArray(r->sphere_vao);
  gl->GenBuffers(1, &r->sphere_vbo);
  gl->BindBuffer(GL_ARRAY_BUFFER, r->sphere_vbo);
  gl->EnableVertexAttribArray(0);
  gl->VertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(crater_draw_sphere), (void *)0);
  gl->VertexAttribDivisor(0, 1);
  gl->EnableVertexAttribArray(1);
  gl->VertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(crater_draw_sphere),
                          (void *)offsetof(crater_draw_sphere, rgba));
  gl->VertexAttribDivisor(1, 1);

  gl->GenVertexArrays(1, &r->empty_vao);

  /* force chains: the side of a unit cylinder (radius 1, z from 0 to 1), instanced */
  vertex_array c = {0};
  for (int i = 0; i < BOND_SEGMENTS; i++) {
    double a0 = two_pi * i / BOND_SEGMENTS, a1 = two_pi * (i + 1) / BOND_SEGMENTS;
    double c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
    push_vertex(&c, c0, s0, 0, c0, s0, 0);
    push_vertex(&c, c1, s1, 0, c1, s1, 0);
    push_vertex(&c, c1, s1, 1, c1, s1, 0);
    push_vertex(&c, c0, s0, 0, c0, s0, 0);
    push_vertex(&c, c1, s1, 1, c1, s1, 0);
    push_vertex(&c, c0, s0, 1, c0, s0, 0);
  }
  r->bond_mesh_count = (GLint)c.count;
  mesh_buffers(gl, &r->bond_vao, &r->bond_mesh_vbo);
  gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(c.count * sizeof(vertex)), c.data, GL_STATIC_DRAW);
  crater_array_free(c);
  gl->GenBuffers(1, &r->bond_vbo);
  gl->BindBuffer(GL_ARRAY_BUFFER, r->bond_vbo);
  gl->EnableVertexAttribArray(2);
  gl->VertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(crater_draw_bond), (void *)offsetof(crater_draw_bond, start));
  gl->VertexAttribDivisor(2, 1);
  gl->EnableVertexAttribArray(3);
  gl->VertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, sizeof(crater_draw_bond), (void *)offsetof(crater_draw_bond, end));
  gl->VertexAttribDivisor(3, 1);
  gl->EnableVertexAttribArray(4);
  gl->VertexAttribPointer(4, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(crater_draw_bond), (void *)offsetof(crater_draw_bond, rgba));
  gl->VertexAttribDivisor(4, 1);
  gl->BindVertexArray(0);
}

static GLuint make_texture(crater_gl *gl, GLint internal, GLenum format, GLenum type, int w, int h) {
  GLuint t;
  gl->GenTextures(1, &t);
  gl->BindTexture(GL_TEXTURE_2D, t);
  gl->TexImage2D(GL_TEXTURE_2D, 0, internal, w, h, 0, format, type, NULL);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

static int build_framebuffers(crater_renderer *r, crater_error *err) {
  crater_gl *gl = &r->gl;
  r->scene_color = make_texture(gl, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, r->width, r->height);
  r->scene_depth = make_texture(gl, GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, r->width, r->height);
  gl->GenFramebuffers(1, &r->scene_fbo);
  gl->BindFramebuffer(GL_FRAMEBUFFER, r->scene_fbo);
  gl->FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->scene_color, 0);
  gl->FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, r->scene_depth, 0);
  GLenum status = gl->CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    return crater_fail(err, 1, "render: scene framebuffer incomplete (0x%04x)", (unsigned)status);
  r->frame_color = make_texture(gl, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, r->width, r->height);
  gl->GenFramebuffers(1, &r->frame_fbo);
  gl->BindFramebuffer(GL_FRAMEBUFFER, r->frame_fbo);
  gl->FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->frame_color, 0);
  status = gl->CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    return crater_fail(err, 1, "render: frame framebuffer incomplete (0x%04x)", (unsigned)status);
  gl->BindFramebuffer(GL_FRAMEBUFFER, 0);
  return 0;
}

crater_render_options crater_render_default_options(void) {
  crater_render_options o;
  memset(&o, 0, sizeof o);
  o.width = 1280;
  o.height = 720;
  o.backend = CRATER_GL_DEFAULT;
  o.ambient_occlusion = 1;
  return o;
}

int crater_gl_load(const crater_gl_context *ctx, crater_gl *gl, crater_error *err) {
#define CRATER_GL_RESOLVE(type_, entry_)                                                \
  gl->entry_ = (type_)ctx->get_proc(ctx->impl, "gl" #entry_);                           \
  if (!gl->entry_) return crater_fail(err, 1, "%s: GL entry point gl%s not found", ctx->name, #entry_);
  CRATER_GL_FUNCTIONS(CRATER_GL_RESOLVE)
#undef CRATER_GL_RESOLVE
  return 0;
}

crater_renderer *crater_renderer_create(const crater_render_options *opt_in, crater_error *err) {
  crater_render_options opt = opt_in ? *opt_in : crater_render_default_options();
  if (opt.width < 1 || opt.height < 1 || opt.width > 16384 || opt.height > 16384) {
    crater_fail(err, 2, "render: frame size %dx%d out of range (1..16384)", opt.width, opt.height);
    return NULL;
  }
  int backend = opt.backend;
  if (backend == CRATER_GL_DEFAULT) {
    const char *env = getenv("CRATER_GL");
    if (!env || !*env || strcmp(env, "osmesa") == 0) backend = CRATER_GL_OSMESA;
    else if (strcmp(env, "egl") == 0) backend = CRATER_GL_EGL;
    else {
      crater_fail(err, 2, "render: CRATER_GL=%s: expected osmesa or egl", env);
      return NULL;
    }
  }
  if (backend != CRATER_GL_OSMESA && backend != CRATER_GL_EGL) {
    crater_fail(err, 2, "render: unknown GL backend %d", backend);
    return NULL;
  }
  crater_renderer *r = crater_calloc(1, sizeof *r);
  r->width = opt.width;
  r->height = opt.height;
  r->ambient_occlusion = opt.ambient_occlusion;
  int rc = backend == CRATER_GL_EGL ? crater_gl_egl_create(&r->ctx, err)
                                    : crater_gl_osmesa_create(&r->ctx, err);
  if (rc != 0) {
    free(r);
    return NULL;
  }
  if (crater_gl_load(&r->ctx, &r->gl, err) != 0) goto fail;
  const GLubyte *version = r->gl.GetString(GL_VERSION);
  const GLubyte *name = r->gl.GetString(GL_RENDERER);
  if (!version) {
    crater_fail(err, 1, "%s: glGetString(GL_VERSION) returned NULL: the context is not usable "
                        "(is libGL or libOpenGL linked beside OSMesa?)", r->ctx.name);
    goto fail;
  }
  snprintf(r->version, sizeof r->version, "%s", (const char *)version);
  snprintf(r->renderer_name, sizeof r->renderer_name, "%s", name ? (const char *)name : "?");
  if (find_shader_dir(r->shader_dir, sizeof r->shader_dir, err) != 0) goto fail;
  if (build_program(r, &r->sphere, "sphere.vert", "sphere.frag", err) != 0) goto fail;
  if (build_program(r, &r->mesh, "mesh.vert", "mesh.frag", err) != 0) goto fail;
  if (build_program(r, &r->post, "post.vert", "post.frag", err) != 0) goto fail;
  if (build_program(r, &r->bond, "bond.vert", "bond.frag", err) != 0) goto fail;
  build_geometry(r);
  if (build_framebuffers(r, err) != 0) goto fail;
  if (opt.statistics) {
    r->gl.GenQueries(1, &r->statistics_query);
    /* probe: contexts without ARB_pipeline_statistics_query reject the target */
    r->gl.BeginQuery(GL_FRAGMENT_SHADER_INVOCATIONS, r->statistics_query);
    r->gl.EndQuery(GL_FRAGMENT_SHADER_INVOCATIONS);
    if (r->gl.GetError() != GL_NO_ERROR) {
      r->gl.DeleteQueries(1, &r->statistics_query);
      r->statistics_query = 0;
    }
  }
  GLenum e = r->gl.GetError();
  if (e != GL_NO_ERROR) {
    crater_fail(err, 1, "%s: GL error 0x%04x while setting up the renderer", r->ctx.name, (unsigned)e);
    goto fail;
  }
  return r;
fail:
  crater_renderer_destroy(r);
  return NULL;
}

void crater_renderer_destroy(crater_renderer *r) {
  if (!r) return;
  crater_gl *gl = &r->gl;
  if (r->ctx.make_current && r->ctx.make_current(r->ctx.impl) != 0) gl->DeleteProgram = NULL;
  if (gl->DeleteProgram) {
    if (r->sphere.id) gl->DeleteProgram(r->sphere.id);
    if (r->mesh.id) gl->DeleteProgram(r->mesh.id);
    if (r->post.id) gl->DeleteProgram(r->post.id);
    if (r->bond.id) gl->DeleteProgram(r->bond.id);
    GLuint bond_buffers[2] = {r->bond_mesh_vbo, r->bond_vbo};
    gl->DeleteBuffers(2, bond_buffers);
    gl->DeleteVertexArrays(1, &r->bond_vao);
    GLuint fbos[2] = {r->scene_fbo, r->frame_fbo};
    gl->DeleteFramebuffers(2, fbos);
    GLuint tex[3] = {r->scene_color, r->scene_depth, r->frame_color};
    gl->DeleteTextures(3, tex);
    GLuint buffers[3] = {r->sphere_vbo, r->mesh_vbo, r->hammer_vbo};
    gl->DeleteBuffers(3, buffers);
    GLuint vaos[4] = {r->sphere_vao, r->mesh_vao, r->empty_vao, r->hammer_vao};
    gl->DeleteVertexArrays(4, vaos);
    if (r->statistics_query) gl->DeleteQueries(1, &r->statistics_query);
  }
  if (r->ctx.destroy) r->ctx.destroy(r->ctx.impl);
  crater_draw_list_free(&r->list);
  free(r);
}

const char *crater_renderer_backend(const crater_renderer *r) { return r->ctx.name; }
const char *crater_renderer_gl_version(const crater_renderer *r) { return r->version; }
const char *crater_renderer_gl_renderer(const crater_renderer *r) { return r->renderer_name; }
crater_render_profile crater_renderer_profile(const crater_renderer *r) { return r->profile; }

/* The hammer as the pebble clump's envelope: a cylinder of radius R and height h whose edges
 * are rounded with the pebble radius (the clump's pebbles cannot fill a sharp edge, and a
 * fragment resting there is outside the hammer), revolved from its profile, in metres about
 * its centre. */
static void build_hammer(crater_renderer *r, double R, double h, double rim) {
  crater_gl *gl = &r->gl;
  /* the profile, from the bottom centre round the rim arcs (each a quarter circle of radius
   * rim, ARC segments) to the top centre; the arcs' ends carry the faces' normals */
  enum { ARC = 8, PROFILE = 2 * ARC + 4 };
  double pr[PROFILE], pz[PROFILE], nr[PROFILE], nz[PROFILE];
  int n = 0;
  pr[n] = 0.0, pz[n] = -0.5 * h, nr[n] = 0.0, nz[n] = -1.0, n++;
  for (int k = 0; k <= 2 * ARC + 1; k++) {
    int top = k > ARC;
    double t = 0.5 * CRATER_PI * ((double)(k - (top ? 1 : 0)) / ARC - 1.0);
    double zc = top ? 0.5 * h - rim : -0.5 * h + rim;
    pr[n] = R - rim + rim * cos(t), pz[n] = zc + rim * sin(t), nr[n] = cos(t), nz[n] = sin(t), n++;
  }
  pr[n] = 0.0, pz[n] = 0.5 * h, nr[n] = 0.0, nz[n] = 1.0, n++;
  vertex_array v = {0};
  for (int i = 0; i < CYLINDER_SEGMENTS; i++) {
    double a0 = 2.0 * CRATER_PI * i / CYLINDER_SEGMENTS, a1 = 2.0 * CRATER_PI * (i + 1) / CYLINDER_SEGMENTS;
    double c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
    for (int k = 0; k + 1 < n; k++) {
      double n0r = nr[k], n0z = nz[k], n1r = nr[k + 1], n1z = nz[k + 1];
      push_vertex(&v, pr[k] * c0, pr[k] * s0, pz[k], n0r * c0, n0r * s0, n0z);
      push_vertex(&v, pr[k] * c1, pr[k] * s1, pz[k], n0r * c1, n0r * s1, n0z);
      push_vertex(&v, pr[k + 1] * c1, pr[k + 1] * s1, pz[k + 1], n1r * c1, n1r * s1, n1z);
      push_vertex(&v, pr[k] * c0, pr[k] * s0, pz[k], n0r * c0, n0r * s0, n0z);
      push_vertex(&v, pr[k + 1] * c1, pr[k + 1] * s1, pz[k + 1], n1r * c1, n1r * s1, n1z);
      push_vertex(&v, pr[k + 1] * c0, pr[k + 1] * s0, pz[k + 1], n1r * c0, n1r * s0, n1z);
    }
  }
  if (!r->hammer_vao) mesh_buffers(gl, &r->hammer_vao, &r->hammer_vbo);
  gl->BindVertexArray(r->hammer_vao);
  gl->BindBuffer(GL_ARRAY_BUFFER, r->hammer_vbo);
  gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(v.count * sizeof(vertex)), v.data, GL_STATIC_DRAW);
  r->hammer_count = (GLint)v.count;
  r->hammer_shape[0] = R, r->hammer_shape[1] = h, r->hammer_shape[2] = rim;
  crater_array_free(v);
}

/* model matrix of the hammer: centre and axis (the mesh is in metres) */
static void cylinder_model(const crater_draw_list *l, float m[16]) {
  double z[3] = {l->hammer_axis[0], l->hammer_axis[1], l->hammer_axis[2]};
  double len = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
  if (!(len > 0.0)) z[0] = 0.0, z[1] = 0.0, z[2] = 1.0, len = 1.0;
  for (int k = 0; k < 3; k++) z[k] /= len;
  double a[3] = {1.0, 0.0, 0.0};
  if (fabs(z[0]) > 0.9) a[0] = 0.0, a[1] = 1.0;
  double x[3] = {a[1] * z[2] - a[2] * z[1], a[2] * z[0] - a[0] * z[2], a[0] * z[1] - a[1] * z[0]};
  len = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  for (int k = 0; k < 3; k++) x[k] /= len;
  double y[3] = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
  mat_identity(m);
  for (int k = 0; k < 3; k++) {
    m[0 + k] = (float)x[k];
    m[4 + k] = (float)y[k];
    m[8 + k] = (float)z[k];
    m[12 + k] = (float)l->hammer_center[k];
  }
}

static void light_direction(float out[3]) {
  /* upper left, in front: a key light a little off the view axis */
  double l[3] = {-0.45, 0.65, 0.62};
  double n = sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
  for (int k = 0; k < 3; k++) out[k] = (float)(l[k] / n);
}

static void draw_spheres(crater_renderer *r, const crater_draw_list *l, const float view[16],
                         const float proj[16], const float light[3], int64_t first, int64_t count, int ghost) {
  crater_gl *gl = &r->gl;
  if (count <= 0) return;
  gl->UseProgram(r->sphere.id);
  gl->UniformMatrix4fv(r->sphere.view, 1, GL_FALSE, view);
  gl->UniformMatrix4fv(r->sphere.proj, 1, GL_FALSE, proj);
  gl->Uniform3f(r->sphere.light, light[0], light[1], light[2]);
  gl->Uniform1i(r->sphere.ghost, ghost);
  gl->BindVertexArray(r->sphere_vao);
  gl->BindBuffer(GL_ARRAY_BUFFER, r->sphere_vbo);
  gl->VertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(crater_draw_sphere),
                          (void *)(first * (int64_t)sizeof(crater_draw_sphere)));
  gl->VertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(crater_draw_sphere),
                          (void *)(first * (int64_t)sizeof(crater_draw_sphere) + offsetof(crater_draw_sphere, rgba)));
  (void)l;
  gl->DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, (GLsizei)count);
}

/* Uploads a frame's instances into vbo (left bound), growing it by doubling from 64 KiB. */
static void stream_upload(crater_gl *gl, GLuint vbo, size_t *capacity, const void *data, size_t bytes) {
  gl->BindBuffer(GL_ARRAY_BUFFER, vbo);
  if (bytes > *capacity) {
    size_t cap = *capacity ? *capacity : 65536;
    while (cap < bytes) cap *= 2;
    gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)cap, NULL, GL_STREAM_DRAW);
    *capacity = cap;
  }
  if (bytes) gl->BufferSubData(GL_ARRAY_BUFFER, 0, (GLsizeiptr)bytes, data);
}

int crater_render_draw_list(crater_renderer *r, const crater_draw_list *l, crater_image *out,
                            crater_error *err) {
  crater_gl *gl = &r->gl;
  if (!out || !out->bgra || out->width != r->width || out->height != r->height ||
      out->stride < 4 * r->width || out->stride % 4 != 0)
    return crater_fail(err, 2, "render: output image must be %dx%d, top-down (stride a positive "
                               "multiple of 4), with its pixels allocated (got %dx%d)",
                       r->width, r->height, out ? out->width : 0,
                       out ? out->height : 0);
  /* several renderers (even of both backends) may live in one thread */
  if (r->ctx.make_current(r->ctx.impl) != 0)
    return crater_fail(err, 1, "%s: cannot make the context current", r->ctx.name);
  double t0 = crater_wall_seconds();
  float view[16], proj[16], light[3];
  look_at(l->eye, l->target, l->up, view);
  perspective_flipped(l->fov_y, (double)r->width / r->height, l->z_near, l->z_far, proj);
  light_direction(light);

  /* instances: one upload per frame */
  stream_upload(gl, r->sphere_vbo, &r->sphere_vbo_bytes, l->spheres, (size_t)l->count * sizeof(crater_draw_sphere));

  /* pass 1: opaque meshes (hammer, platen) */
  gl->BindFramebuffer(GL_FRAMEBUFFER, r->scene_fbo);
  gl->Viewport(0, 0, r->width, r->height);
  gl->ClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  gl->ClearDepth(1.0);
  gl->Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl->Enable(GL_DEPTH_TEST);
  gl->DepthFunc(GL_LESS);
  gl->DepthMask(GL_TRUE);
  gl->Disable(GL_BLEND);

  float model[16];
  gl->UseProgram(r->mesh.id);
  gl->UniformMatrix4fv(r->mesh.view, 1, GL_FALSE, view);
  gl->UniformMatrix4fv(r->mesh.proj, 1, GL_FALSE, proj);
  gl->Uniform3f(r->mesh.light, light[0], light[1], light[2]);
  gl->BindVertexArray(r->mesh_vao);
  /* the cut cuts the hammer (its inside drawn flat, as a section), the platen and the wall
   * outline */
  float clip[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  if (l->cut) {
    clip[0] = (float)-l->cut_normal[0];
    clip[1] = (float)-l->cut_normal[1];
    clip[2] = (float)-l->cut_normal[2];
    clip[3] = (float)(l->cut_normal[0] * l->cut_point[0] + l->cut_normal[1] * l->cut_point[1] +
                      l->cut_normal[2] * l->cut_point[2]);
  }
  if (l->hammer) {
    if (r->hammer_shape[0] != l->hammer_radius || r->hammer_shape[1] != l->hammer_height ||
        r->hammer_shape[2] != l->hammer_rim || !r->hammer_vao)
      build_hammer(r, l->hammer_radius, l->hammer_height, l->hammer_rim);
    gl->BindVertexArray(r->hammer_vao);
    cylinder_model(l, model);
    gl->UniformMatrix4fv(r->mesh.model, 1, GL_FALSE, model);
    if (l->cut) gl->Enable(GL_CLIP_DISTANCE0);
    gl->Uniform4f(r->mesh.clip_plane, clip[0], clip[1], clip[2], clip[3]);
    gl->Uniform4f(r->mesh.color, l->hammer_rgba[0] / 255.0f, l->hammer_rgba[1] / 255.0f,
                  l->hammer_rgba[2] / 255.0f, 1.0f);
    gl->Uniform1i(r->mesh.lit, 2);
    /* the clump's surface has dips between its pebbles, up to about a third of their radius
     * deep, and contacts overlap: grains resting there would show through the cut's inside */
    gl->Uniform1f(r->mesh.inside_push, (float)(0.5 * l->hammer_rim));
    gl->DrawArrays(GL_TRIANGLES, 0, r->hammer_count);
    gl->Disable(GL_CLIP_DISTANCE0);
    gl->BindVertexArray(r->mesh_vao);
  }
  if (l->container_radius > 0.0) {
    gl->Enable(GL_CLIP_DISTANCE0);
    gl->Uniform4f(r->mesh.clip_plane, clip[0], clip[1], clip[2], clip[3]);
    double pr = l->container_radius * 1.03;
    mat_identity(model);
    model[0] = model[5] = (float)pr;
    model[12] = (float)l->container_center[0];
    model[13] = (float)l->container_center[1];
    model[14] = -0.002f * (float)l->container_radius;
    gl->UniformMatrix4fv(r->mesh.model, 1, GL_FALSE, model);
    gl->Uniform4f(r->mesh.color, 0.84f, 0.84f, 0.82f, 1.0f);
    gl->Uniform1i(r->mesh.lit, 0); /* flat: a lit disc seen at a grazing angle goes dark */
    gl->DrawArrays(GL_TRIANGLES, r->disc_first, r->disc_count);
    gl->Disable(GL_CLIP_DISTANCE0);
  }

  /* pass 2: ghosts (show = fragments), blended without depth writes; all of one colour and
   * alpha, so their order matters little. Drawn before the opaque spheres, so fragments show
   * through the faint intact grains in front of them, as in an X-ray. */
  if (l->count > l->opaque_count) {
    gl->Enable(GL_BLEND);
    gl->BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl->DepthMask(GL_FALSE);
    draw_spheres(r, l, view, proj, light, l->opaque_count, l->count - l->opaque_count, 1);
    gl->DepthMask(GL_TRUE);
    gl->Disable(GL_BLEND);
  }

  /* pass 2b: force chains, opaque (after the ghosts, so they show through the faint grains) */
  if (l->bond_count > 0) {
    stream_upload(gl, r->bond_vbo, &r->bond_vbo_bytes, l->bonds, (size_t)l->bond_count * sizeof(crater_draw_bond));
    gl->UseProgram(r->bond.id);
    gl->UniformMatrix4fv(r->bond.view, 1, GL_FALSE, view);
    gl->UniformMatrix4fv(r->bond.proj, 1, GL_FALSE, proj);
    gl->Uniform3f(r->bond.light, light[0], light[1], light[2]);
    gl->BindVertexArray(r->bond_vao);
    gl->DrawArraysInstanced(GL_TRIANGLES, 0, r->bond_mesh_count, (GLsizei)l->bond_count);
  }

  /* pass 3: opaque spheres, front to back */
  if (r->statistics_query) gl->BeginQuery(GL_FRAGMENT_SHADER_INVOCATIONS, r->statistics_query);
  draw_spheres(r, l, view, proj, light, 0, l->opaque_count, 0);
  if (r->statistics_query) gl->EndQuery(GL_FRAGMENT_SHADER_INVOCATIONS);

  /* pass 4: faint wall outline, depth-tested against everything */
  if (l->container_radius > 0.0) {
    gl->UseProgram(r->mesh.id);
    gl->BindVertexArray(r->mesh_vao);
    gl->Enable(GL_CLIP_DISTANCE0);
    gl->Uniform4f(r->mesh.clip_plane, clip[0], clip[1], clip[2], clip[3]);
    gl->Enable(GL_BLEND);
    gl->BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl->DepthMask(GL_FALSE);
    mat_identity(model);
    model[0] = model[5] = (float)l->container_radius;
    model[10] = (float)(l->container_height > 0.0 ? l->container_height : l->container_radius);
    model[12] = (float)l->container_center[0];
    model[13] = (float)l->container_center[1];
    gl->UniformMatrix4fv(r->mesh.model, 1, GL_FALSE, model);
    gl->Uniform4f(r->mesh.color, 0.25f, 0.27f, 0.30f, 0.45f);
    gl->Uniform1i(r->mesh.lit, 0);
    gl->DrawArrays(GL_LINES, r->outline_first, r->outline_count);
    gl->Disable(GL_CLIP_DISTANCE0);
    gl->DepthMask(GL_TRUE);
    gl->Disable(GL_BLEND);
  }

  /* pass 5: background and ambient occlusion into the frame buffer */
  gl->BindFramebuffer(GL_FRAMEBUFFER, r->frame_fbo);
  gl->Disable(GL_DEPTH_TEST);
  gl->UseProgram(r->post.id);
  gl->ActiveTexture(GL_TEXTURE0);
  gl->BindTexture(GL_TEXTURE_2D, r->scene_color);
  gl->ActiveTexture(GL_TEXTURE1);
  gl->BindTexture(GL_TEXTURE_2D, r->scene_depth);
  gl->Uniform1i(r->post.color_tex, 0);
  gl->Uniform1i(r->post.depth_tex, 1);
  gl->Uniform2f(r->post.texel, 1.0f / r->width, 1.0f / r->height);
  gl->Uniform1f(r->post.near_plane, (float)l->z_near);
  gl->Uniform1f(r->post.far_plane, (float)l->z_far);
  gl->Uniform1f(r->post.proj_scale, (float)(0.5 * r->height / tan(0.5 * l->fov_y * 3.14159265358979323846 / 180.0)));
  /* occlusion radius: about a grain radius */
  double ao_radius = 0.04;
  if (l->opaque_count > 0) {
    double sum = 0.0;
    int64_t step = l->opaque_count / 256 + 1, n = 0;
    for (int64_t i = 0; i < l->opaque_count; i += step, n++) sum += l->spheres[i].radius;
    ao_radius = 1.2 * sum / (double)n;
  }
  gl->Uniform1f(r->post.ao_radius, (float)ao_radius);
  gl->Uniform1f(r->post.ao_strength, r->ambient_occlusion ? 0.55f : 0.0f);
  gl->Uniform3f(r->post.sky_top, 0.86f, 0.89f, 0.93f);
  gl->Uniform3f(r->post.sky_bottom, 0.99f, 0.99f, 0.99f);
  gl->Uniform1i(r->post.flip, 1);
  gl->BindVertexArray(r->empty_vao);
  gl->DrawArrays(GL_TRIANGLES, 0, 3);
  gl->ActiveTexture(GL_TEXTURE0);
  gl->Finish(); /* so the profile splits drawing from reading back */
  double t1 = crater_wall_seconds();

  /* pass 6: read back (rows come out top-down thanks to the flipped projection) */
  gl->PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl->PixelStorei(GL_PACK_ROW_LENGTH, out->stride / 4);
  gl->ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl->ReadPixels(0, 0, r->width, r->height, GL_BGRA, GL_UNSIGNED_BYTE, out->bgra);
  gl->PixelStorei(GL_PACK_ROW_LENGTH, 0);
  gl->BindFramebuffer(GL_FRAMEBUFFER, 0);
  GLenum e = gl->GetError();
  double t2 = crater_wall_seconds();
  if (e != GL_NO_ERROR) return crater_fail(err, 1, "%s: GL error 0x%04x while drawing", r->ctx.name, (unsigned)e);

  /* pass 7: overlay */
  if (l->overlay && crater_render_overlay(l, out, err) != 0) return -1;
  double t3 = crater_wall_seconds();
  r->profile.sphere_fragments = -1;
  if (r->statistics_query) {
    GLuint64 n = 0;
    gl->GetQueryObjectui64v(r->statistics_query, GL_QUERY_RESULT, &n);
    r->profile.sphere_fragments = (int64_t)n;
  }
  r->profile.gl_ms = 1e3 * (t1 - t0);
  r->profile.readback_ms = 1e3 * (t2 - t1);
  r->profile.overlay_ms = 1e3 * (t3 - t2);
  return 0;
}

int crater_render_frame(crater_renderer *r, const crater_snapshot *snap, const crater_view *view,
                        crater_image *out, crater_error *err) {
  double t0 = crater_wall_seconds();
  crater_view v = *view;
  if (!(v.aspect > 0.0)) v.aspect = (double)r->width / r->height;
  if (crater_draw_list_build(snap, &v, &r->list, err) != 0) return -1;
  double build_ms = 1e3 * (crater_wall_seconds() - t0);
  int rc = crater_render_draw_list(r, &r->list, out, err);
  r->profile.build_ms = build_ms;
  return rc;
}
