/* crater_render_bench: ms/frame of the renderer on a synthetic bed, after warm-up.
 *
 *   crater_render_bench [--width 1280] [--height 720] [--frames 10] [--warmup 2]
 *                       [--count 73318] [--radius 0.04] [--diameter 3.5] [--depth 1.9]
 *                       [--color generation|stress|criticality|speed|displacement]
 *                       [--show all|fragments] [--cut on|off] [--cull on|off] [--sort on|off]
 *                       [--ao on|off]
 *                       [--backend osmesa|egl] [--ppm FILE] [--png FILE] [--vtp SNAPSHOT]
 *                       [--distance M] [--azimuth DEG] [--elevation DEG] [--cut-angle DEG]
 *
 * --vtp renders a saved snapshot (a .vtp of a run's snapshots folder) instead of the synthetic
 * bed.
 *
 * Prints one line per setting and the median of the timed frames, split into the CPU draw
 * list, GL drawing, read-back and overlay. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "render/render.h"

/* CPU time of the whole process (every llvmpipe thread): a measure of work that a busy
 * machine disturbs less than wall time */
static double cpu_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static int on_off(const char *v) { return strcmp(v, "on") == 0 || strcmp(v, "1") == 0; }

static int write_ppm(const char *path, const crater_image *img) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  fprintf(f, "P6\n%d %d\n255\n", img->width, img->height);
  for (int y = 0; y < img->height; y++)
    for (int x = 0; x < img->width; x++) {
      const uint8_t *p = img->bgra + (size_t)y * img->stride + 4 * (size_t)x;
      unsigned char rgb[3] = {p[2], p[1], p[0]};
      fwrite(rgb, 1, 3, f);
    }
  return fclose(f);
}

int main(int argc, char **argv) {
  crater_render_options opt = crater_render_default_options();
  opt.statistics = 1;
  crater_view view = crater_view_default();
  int frames = 10, warmup = 2;
  long long count = 73318;
  double radius = 0.04, diameter = 3.5, depth = 1.9;
  const char *ppm = NULL, *png = NULL, *vtp = NULL;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!v) {
      fprintf(stderr, "render_bench: %s needs a value\n", a);
      return 2;
    }
    i++;
    if (!strcmp(a, "--width")) opt.width = atoi(v);
    else if (!strcmp(a, "--height")) opt.height = atoi(v);
    else if (!strcmp(a, "--frames")) frames = atoi(v);
    else if (!strcmp(a, "--warmup")) warmup = atoi(v);
    else if (!strcmp(a, "--count")) count = atoll(v);
    else if (!strcmp(a, "--radius")) radius = atof(v);
    else if (!strcmp(a, "--diameter")) diameter = atof(v);
    else if (!strcmp(a, "--depth")) depth = atof(v);
    else if (!strcmp(a, "--cut")) view.cut = on_off(v);
    else if (!strcmp(a, "--cull")) view.cull = on_off(v);
    else if (!strcmp(a, "--sort")) view.sort = on_off(v);
    else if (!strcmp(a, "--ao")) opt.ambient_occlusion = on_off(v);
    else if (!strcmp(a, "--ppm")) ppm = v;
    else if (!strcmp(a, "--png")) png = v;
    else if (!strcmp(a, "--vtp")) vtp = v;
    else if (!strcmp(a, "--distance")) view.distance = atof(v);
    else if (!strcmp(a, "--azimuth")) view.azimuth = atof(v);
    else if (!strcmp(a, "--elevation")) view.elevation = atof(v);
    else if (!strcmp(a, "--cut-angle")) view.cut_angle = atof(v);
    else if (!strcmp(a, "--backend")) opt.backend = !strcmp(v, "egl") ? CRATER_GL_EGL : CRATER_GL_OSMESA;
    else if (!strcmp(a, "--show")) view.show = !strcmp(v, "fragments") ? SHOW_FRAGMENTS : SHOW_ALL;
    else if (!strcmp(a, "--color")) {
      const char *names[] = {"generation", "stress", "criticality", "speed", "displacement"};
      view.color = -1;
      for (int k = 0; k < 5; k++)
        if (!strcmp(v, names[k])) view.color = k;
      if (view.color < 0) {
        fprintf(stderr, "render_bench: unknown colour %s\n", v);
        return 2;
      }
    } else {
      fprintf(stderr, "render_bench: unknown option %s\n", a);
      return 2;
    }
  }
  if (frames < 1) frames = 1;

  crater_snapshot snap;
  memset(&snap, 0, sizeof snap);
  crater_error err = {0};
  if (vtp) {
    if (crater_vtp_read(vtp, &snap, &err) != 0) {
      fprintf(stderr, "render_bench: %s\n", err.msg);
      return 1;
    }
  } else {
    crater_render_demo_snapshot(&snap, count, radius, diameter, depth, 1);
  }
  crater_renderer *r = crater_renderer_create(&opt, &err);
  if (!r) {
    fprintf(stderr, "render_bench: %s\n", err.msg);
    return 1;
  }
  crater_image img = {opt.width, opt.height, 4 * opt.width, NULL};
  img.bgra = crater_calloc((size_t)img.stride * img.height, 1);
  double *total = crater_calloc((size_t)frames, sizeof *total);
  double *build = crater_calloc((size_t)frames, sizeof *build);
  double *gl = crater_calloc((size_t)frames, sizeof *gl);
  double *readback = crater_calloc((size_t)frames, sizeof *readback);
  double *overlay = crater_calloc((size_t)frames, sizeof *overlay);
  double *cpu = crater_calloc((size_t)frames, sizeof *cpu);
  for (int f = 0; f < warmup + frames; f++) {
    double t0 = crater_wall_seconds(), c0 = cpu_seconds();
    if (crater_render_frame(r, &snap, &view, &img, &err) != 0) {
      fprintf(stderr, "render_bench: %s\n", err.msg);
      return 1;
    }
    double ms = 1e3 * (crater_wall_seconds() - t0), cpu_ms = 1e3 * (cpu_seconds() - c0);
    if (f >= warmup) {
      crater_render_profile p = crater_renderer_profile(r);
      int k = f - warmup;
      cpu[k] = cpu_ms, total[k] = ms, build[k] = p.build_ms, gl[k] = p.gl_ms, readback[k] = p.readback_ms, overlay[k] = p.overlay_ms;
    }
  }
  qsort(total, (size_t)frames, sizeof *total, cmp_double);
  qsort(build, (size_t)frames, sizeof *build, cmp_double);
  qsort(gl, (size_t)frames, sizeof *gl, cmp_double);
  qsort(readback, (size_t)frames, sizeof *readback, cmp_double);
  qsort(overlay, (size_t)frames, sizeof *overlay, cmp_double);
  qsort(cpu, (size_t)frames, sizeof *cpu, cmp_double);
  crater_error e2 = {0};
  crater_draw_list list = {0};
  crater_draw_list_build(&snap, &view, &list, &e2);
  printf("backend %s (%s, %s), %dx%d, %lld particles, depth %.2f m, cut %s, cull %s, sort %s, ao %s\n",
         crater_renderer_backend(r), crater_renderer_gl_version(r), crater_renderer_gl_renderer(r),
         opt.width, opt.height, (long long)snap.count, depth, view.cut ? "on" : "off",
         view.cull ? "on" : "off", view.sort ? "on" : "off", opt.ambient_occlusion ? "on" : "off");
  printf("drawn %lld spheres (cut away %lld, culled %lld, ghosts %lld); sphere fragment-shader runs %lld\n",
         (long long)list.count, (long long)list.cut_away, (long long)list.culled, (long long)list.ghosts,
         (long long)crater_renderer_profile(r).sphere_fragments);
  int m = frames / 2;
  printf("median of %d frames after %d warm-up: %.1f ms/frame (draw list %.1f, GL %.1f, read back %.1f, overlay %.1f); min %.1f, max %.1f; CPU %.1f ms/frame (all threads)\n",
         frames, warmup, total[m], build[m], gl[m], readback[m], overlay[m], total[0], total[frames - 1], cpu[m]);
  if (ppm && write_ppm(ppm, &img) != 0) fprintf(stderr, "render_bench: cannot write %s\n", ppm);
  if (png && crater_png_write(png, &img, 0, 0, &err) != 0) fprintf(stderr, "render_bench: %s\n", err.msg);
  crater_draw_list_free(&list);
  free(cpu), free(total), free(build), free(gl), free(readback), free(overlay);
  free(img.bgra);
  crater_renderer_destroy(r);
  crater_snapshot_free(&snap);
  return 0;
}
