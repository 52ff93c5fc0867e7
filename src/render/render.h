/* The renderer: a snapshot in, a BGRA frame out (the render.* keys, crater render).
 *
 * Rendering is two halves (as in MuJoCo). crater_draw_list_build() is the CPU half: it turns a
 * snapshot and a view into a flat list of coloured spheres, a hammer, a container, a camera,
 * a colour bar and the overlay text, with no GL types, and is tested without a context.
 * crater_render_draw_list() is the GL half: it draws that list off-screen (OSMesa or EGL
 * surfaceless) and reads the frame back; crater_render_frame() does both.
 *
 * One renderer belongs to one thread at a time. The only GL state lives in the renderer
 * (its context and its function table); there are no globals. */
#ifndef CRATER_RENDER_H
#define CRATER_RENDER_H

#include <stdint.h>

#include "media/media.h"
#include "media/snapshot.h"
#include "scene/keys.h"
#include "util/util.h"

struct crater_scene;

/* ---- the view: what to draw and from where ---- */
typedef struct crater_view {
  int color;               /* COLOR_* of scene/keys.h */
  int show;                /* SHOW_ALL, or SHOW_FRAGMENTS: intact grains faint */
  int cut;                 /* cut away the near half through the hammer axis */
  double cut_angle;        /* deg, rotation of the cut plane about the axis (0: facing the camera) */
  double azimuth;          /* deg, about +z; 0 puts the camera on -y looking along +y, and
                              90 on +x looking along -x */
  double elevation;        /* deg, camera elevation above the horizon */
  double distance;         /* m, camera distance from the target */
  int target_auto;         /* 1: target the bed's centre on the hammer axis */
  double target[3];        /* m, used when target_auto is 0 */
  double fov_y;            /* deg, vertical field of view; 0: fit the bed in the frame */
  double aspect;           /* frame width / height (crater_render_frame sets it); 0: 16:9 */
  double range_min, range_max; /* colour-map range in SI units; equal: automatic */
  int cull;                /* 1: skip spheres buried too deep to be seen (CPU culling) */
  int sort;                /* 1: opaque spheres front to back (early depth test; default) */
  int overlay;             /* 1: text and colour bar */
  int chains;              /* 1: force chains: a cylinder per loaded contact (the snapshot's
                              contacts), width and colour by normal force, the grains faint;
                              the colour bar (and range_min/max) is then the normal force */
} crater_view;

/* Defaults: generation colours, cut on, camera 30/15/6 (the render.* defaults), culling and overlay on. */
crater_view crater_view_default(void);
/* The render.* keys of a scene. */
crater_view crater_view_from_scene(const struct crater_scene *scene);

/* ---- the CPU half: a flat draw list ---- */
typedef struct crater_draw_sphere {
  float center[3];         /* m */
  float radius;            /* m */
  uint8_t rgba[4];         /* sRGB colour, alpha 255 for opaque spheres */
} crater_draw_sphere;

/* A cylinder between two points (a force chain's link), with a round cross-section. */
typedef struct crater_draw_bond {
  float start[3];          /* m */
  float radius;            /* m */
  float end[3];            /* m */
  uint8_t rgba[4];         /* sRGB colour, opaque */
} crater_draw_bond;

enum { CRATER_BAR_NONE = 0, CRATER_BAR_CONTINUOUS = 1, CRATER_BAR_CATEGORIES = 2 };
enum { CRATER_MAP_VIRIDIS = 0, CRATER_MAP_INFERNO = 1, CRATER_MAP_CIVIDIS = 2 };
#define CRATER_BAR_MAX_CATEGORIES 8

typedef struct crater_color_bar {
  int kind;                /* CRATER_BAR_* */
  int map;                 /* CRATER_MAP_* (continuous) */
  double map_low;          /* the part of the map used: [map_low, 1] (inferno starts above
                              black, so zero-valued grains keep their shading) */
  double map_high;         /* and its top, (map_low, 1]; 0 means 1 (the force chains stop short
                              of inferno's pale yellow, which fades into the light background) */
  double min, max;         /* range in SI units (continuous) */
  double label_scale;      /* labels show value * label_scale in `unit` (e.g. 1e-3 for kPa) */
  char title[64];          /* e.g. "mean stress p" */
  char unit[16];           /* e.g. "kPa" */
  int categories;          /* (categorical) */
  char category_name[CRATER_BAR_MAX_CATEGORIES][24];
  uint8_t category_rgba[CRATER_BAR_MAX_CATEGORIES][4];
  int64_t category_count[CRATER_BAR_MAX_CATEGORIES];
} crater_color_bar;

typedef struct crater_draw_list {
  /* spheres[0, opaque_count) are opaque; spheres[opaque_count, count) are faint ghosts
   * (intact grains with show = fragments), drawn blended after the opaque ones */
  crater_draw_sphere *spheres;
  int64_t count, opaque_count, capacity;

  /* what happened to the snapshot's particles */
  int64_t particles;       /* in the snapshot */
  int64_t cut_away;        /* centre on the near side of the cut plane */
  int64_t ghosts;          /* intact grains drawn faint (show = fragments) */
  int64_t culled;          /* buried: not visible from anywhere outside the bed */

  /* force chains (view chains): one cylinder per contact drawn, opaque */
  crater_draw_bond *bonds;
  int64_t bond_count, bond_capacity;
  int64_t contacts_faint;  /* contacts left out as too weak to draw (below CHAIN_MIN_FRACTION of the bar's top) */

  /* camera (right-handed, z up) */
  double eye[3], target[3], up[3];
  double fov_y;            /* deg */
  double z_near, z_far;    /* m, enclosing everything drawn */

  /* cut plane: points x with dot(x - cut_point, cut_normal) > 0 are cut away */
  int cut;
  double cut_point[3], cut_normal[3];

  /* hammer: solid cylinder */
  int hammer;
  double hammer_center[3], hammer_axis[3]; /* axis: unit, body z in the world */
  double hammer_radius, hammer_height;
  double hammer_rim; /* radius of the rounded edge, the clump's pebble radius (0: sharp) */
  uint8_t hammer_rgba[4];

  /* container: platen disc at z = 0 and a faint outline of the wall */
  double container_radius, container_height;
  double container_center[2];

  crater_color_bar bar;

  /* overlay text (copied from the snapshot) */
  double time, drop_height, crater_depth, br;
  int blow, blows;
  int64_t n_fragments;
  int overlay;

  /* private: scratch reused between builds */
  void *scratch, *grid;
  size_t scratch_bytes, grid_bytes;
} crater_draw_list;

/* Fills out (reusing its sphere array) from the snapshot and view. Returns 0, or -1 with a
 * message on invalid input (negative radius, NaN position). */
int crater_draw_list_build(const crater_snapshot *snap, const crater_view *view,
                           crater_draw_list *out, crater_error *err);
void crater_draw_list_free(crater_draw_list *list);

/* Colour maps, t in [0, 1] (clamped): sRGB bytes. A bar's value v maps to
 * t = map_low + (map_high - map_low) * (v - min) / (max - min), map_high 0 standing for 1. */
void crater_colormap(int map, double t, uint8_t rgb[3]);
/* Generation palette (Okabe-Ito for fragments, a muted sand for originals). */
void crater_generation_color(int generation, uint8_t rgb[3]);

/* A synthetic, deterministic bed (jittered lattice of `count` grains of `radius` filling a
 * cylinder up to `depth`, or packed at 2.05 r spacing when depth <= 0; a crater with the
 * hammer in it; fragments of generations 1-3 under it; smooth stress, criticality, speed and
 * displacement fields). Fragments come on top of `count`. For tests, benchmarks and
 * previews; free with crater_snapshot_free. */
void crater_render_demo_snapshot(crater_snapshot *s, int64_t count, double radius,
                                 double container_diameter, double depth, uint64_t seed);

/* ---- the GL half ---- */
enum { CRATER_GL_DEFAULT = 0, CRATER_GL_OSMESA = 1, CRATER_GL_EGL = 2 };

typedef struct crater_render_options {
  int width, height;       /* px */
  int backend;             /* CRATER_GL_*; DEFAULT: $CRATER_GL ("osmesa" or "egl"), else OSMesa */
  int ambient_occlusion;   /* 1: screen-space ambient occlusion pass (default) */
  int statistics;          /* 1: count fragment-shader invocations of the sphere pass (needs
                              ARB_pipeline_statistics_query; for benchmarks) */
} crater_render_options;

crater_render_options crater_render_default_options(void); /* 1280 x 720, default backend */

typedef struct crater_renderer crater_renderer;

/* Creates the context, compiles the shaders (from $CRATER_SHADER_DIR, the build tree, or the
 * installed location) and allocates the frame buffers. NULL with a message on failure. */
crater_renderer *crater_renderer_create(const crater_render_options *opt, crater_error *err);
void crater_renderer_destroy(crater_renderer *r);
/* "OSMesa" or "EGL", and the GL_VERSION / GL_RENDERER strings of the context. */
const char *crater_renderer_backend(const crater_renderer *r);
const char *crater_renderer_gl_version(const crater_renderer *r);
const char *crater_renderer_gl_renderer(const crater_renderer *r);

/* Draws a list into out, which must be width x height (stride >= 4 * width) with its pixels
 * allocated by the caller; rows come out top-down, BGRA, alpha 255. */
int crater_render_draw_list(crater_renderer *r, const crater_draw_list *list, crater_image *out,
                            crater_error *err);
/* crater_draw_list_build + crater_render_draw_list, reusing the renderer's list. */
int crater_render_frame(crater_renderer *r, const crater_snapshot *snap, const crater_view *view,
                        crater_image *out, crater_error *err);
/* Milliseconds spent in the last frame's stages (build, draw, read back, overlay). */
typedef struct crater_render_profile {
  double build_ms, gl_ms, readback_ms, overlay_ms;
  int64_t sphere_fragments;  /* fragment-shader runs of the opaque spheres (-1: not counted) */
} crater_render_profile;
crater_render_profile crater_renderer_profile(const crater_renderer *r);

#endif
