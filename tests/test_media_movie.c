/* Movies: encode a moving pattern and check the file with ffprobe (codec, yuv420p, BT.709
 * tags, frame count, exact duration), check that moov comes before mdat (faststart) by
 * walking the MP4's top-level boxes, decode the first frame with ffmpeg to check the colours
 * came through the BT.709 matrix, check that encoding is repeatable byte for byte, and
 * repeat with the mpeg4 fallback encoder.
 * Exits 77 (skipped) when ffprobe is not installed. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "media/media.h"

enum { W = 320, H = 240, FPS = 30 };

/* four flat colour patches, and a white square that moves one step per frame */
static const uint8_t patch_rgb[4][3] = {
    {200, 30, 30}, {30, 200, 30}, {30, 30, 200}, {128, 128, 128}};

static void draw_frame(crater_image *img, int k) {
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const uint8_t *rgb = patch_rgb[(y >= H / 2) * 2 + (x >= W / 2)];
      uint8_t *p = img->bgra + (size_t)y * img->stride + 4 * x;
      int in_square = x >= 4 * k && x < 4 * k + 24 && y >= 100 && y < 124;
      p[0] = in_square ? 255 : rgb[2];
      p[1] = in_square ? 255 : rgb[1];
      p[2] = in_square ? 255 : rgb[0];
      p[3] = 255;
    }
}

/* bottom_up: hand the frames over as glReadPixels gives them (rows bottom-up, negative
 * stride); the movie must look the same. */
static int encode(const char *path, int frames, int bottom_up) {
  crater_error err = {0};
  crater_image img, top;
  crater_image_alloc(&img, W, H);
  crater_image_alloc(&top, W, H);
  crater_movie *m = crater_movie_open(path, W, H, FPS, &err);
  CHECK(m != NULL);
  if (!m) {
    fprintf(stderr, "%s\n", err.msg);
    crater_image_free(&img);
    crater_image_free(&top);
    return -1;
  }
  int rc = 0;
  for (int k = 0; k < frames && rc == 0; k++) {
    if (bottom_up) {
      draw_frame(&top, k);
      for (int y = 0; y < H; y++)
        memcpy(img.bgra + (size_t)(H - 1 - y) * 4 * W, top.bgra + (size_t)y * 4 * W, 4 * W);
      crater_image up = {W, H, -4 * W, img.bgra + (size_t)(H - 1) * 4 * W};
      rc = crater_movie_add_frame(m, &up, &err);
    } else {
      draw_frame(&img, k);
      rc = crater_movie_add_frame(m, &img, &err);
    }
  }
  CHECK(rc == 0);
  CHECK(crater_movie_close(m, &err) == 0);
  if (err.msg[0]) fprintf(stderr, "%s\n", err.msg);
  crater_image_free(&img);
  crater_image_free(&top);

  /* renamed into place: the temporary is gone */
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
  CHECK(access(path, F_OK) == 0);
  CHECK(access(tmp, F_OK) != 0);
  return 0;
}

/* ffprobe's key=value output for the video stream and the container */
typedef struct probe {
  char codec_name[32], pix_fmt[32], color_space[32], color_primaries[32], color_transfer[32],
      color_range[32], r_frame_rate[32];
  long width, height, nb_frames, nb_read_frames;
  double stream_duration, format_duration;
} probe;

static int run_probe(const char *path, probe *p) {
  memset(p, 0, sizeof *p);
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
           "stream=codec_name,pix_fmt,color_space,color_primaries,color_transfer,color_range,"
           "width,height,nb_frames,nb_read_frames,duration,r_frame_rate:format=duration "
           "-of default=noprint_wrappers=1 '%s'",
           path);
  FILE *fp = popen(cmd, "r");
  if (!fp) return -1;
  char line[256];
  int in_format = 0;
  while (fgets(line, sizeof line, fp)) {
    line[strcspn(line, "\n")] = '\0';
    char *eq = strchr(line, '=');
    if (!eq) continue;
    *eq = '\0';
    const char *k = line, *v = eq + 1;
#define STR(name) if (!strcmp(k, #name)) snprintf(p->name, sizeof p->name, "%s", v)
    STR(codec_name); STR(pix_fmt); STR(color_space); STR(color_primaries); STR(color_transfer);
    STR(color_range); STR(r_frame_rate);
#undef STR
    if (!strcmp(k, "width")) p->width = atol(v);
    if (!strcmp(k, "height")) p->height = atol(v);
    if (!strcmp(k, "nb_frames")) p->nb_frames = atol(v);
    if (!strcmp(k, "nb_read_frames")) p->nb_read_frames = atol(v);
    /* the stream's duration comes first, the container's last */
    if (!strcmp(k, "duration")) {
      if (in_format) p->format_duration = atof(v);
      else p->stream_duration = atof(v), in_format = 1;
    }
  }
  return pclose(fp) == 0 ? 0 : -1;
}

/* Offset of the first top-level box of type `type`, or -1. */
static long top_level_box(const char *path, const char *type) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  long at = 0, found = -1;
  uint8_t h[16];
  while (fseek(fp, at, SEEK_SET) == 0 && fread(h, 1, 8, fp) == 8) {
    uint64_t size = (uint64_t)h[0] << 24 | (uint64_t)h[1] << 16 | (uint64_t)h[2] << 8 | h[3];
    if (size == 1) { /* 64-bit size follows */
      if (fread(h + 8, 1, 8, fp) != 8) break;
      size = 0;
      for (int i = 8; i < 16; i++) size = size << 8 | h[i];
    }
    if (!memcmp(h + 4, type, 4)) {
      found = at;
      break;
    }
    if (size < 8) break;
    at += (long)size;
  }
  fclose(fp);
  return found;
}

/* Decodes frame 0 with the ffmpeg CLI and checks the middle of each colour patch. */
static void check_colours(const char *path, int tolerance) {
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "ffmpeg -v error -i '%s' -frames:v 1 -f rawvideo -pix_fmt rgb24 -", path);
  FILE *fp = popen(cmd, "r");
  static uint8_t rgb[W * H * 3];
  size_t got = fp ? fread(rgb, 1, sizeof rgb, fp) : 0;
  if (fp) pclose(fp);
  CHECK(got == sizeof rgb);
  if (got != sizeof rgb) return;
  for (int q = 0; q < 4; q++) {
    int x = (q & 1) ? 3 * W / 4 : W / 4, y = (q & 2) ? 3 * H / 4 : H / 4;
    const uint8_t *p = rgb + 3 * ((size_t)y * W + x);
    for (int c = 0; c < 3; c++) {
      CHECK_NEAR(p[c], patch_rgb[q][c], tolerance);
    }
  }
}

static void check_movie(const char *path, const char *codec, int frames) {
  probe p;
  CHECK(run_probe(path, &p) == 0);
  CHECK(!strcmp(p.codec_name, codec));
  CHECK(!strcmp(p.pix_fmt, "yuv420p"));
  CHECK(!strcmp(p.color_space, "bt709"));
  CHECK(!strcmp(p.color_primaries, "bt709"));
  CHECK(!strcmp(p.color_transfer, "bt709"));
  CHECK(!strcmp(p.color_range, "tv"));
  CHECK(!strcmp(p.r_frame_rate, "30/1"));
  CHECK(p.width == W && p.height == H);
  CHECK(p.nb_frames == frames);
  CHECK(p.nb_read_frames == frames);
  CHECK_NEAR(p.stream_duration, (double)frames / FPS, 1e-6);
  /* the movie header (mvhd) counts in whole milliseconds, rounded up */
  CHECK_NEAR(p.format_duration, (double)frames / FPS, 1e-3);
  if (strcmp(p.codec_name, codec) || p.nb_frames != frames)
    fprintf(stderr, "  %s: codec %s, %ld frames, %g s\n", path, p.codec_name, p.nb_frames,
            p.stream_duration);

  long moov = top_level_box(path, "moov"), mdat = top_level_box(path, "mdat");
  CHECK(moov > 0 && mdat > 0);
  CHECK(moov < mdat); /* faststart */
}

static int same_bytes(const char *a, const char *b) {
  FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
  int same = fa && fb, ca = 0, cb = 0;
  while (same && (ca != EOF || cb != EOF)) {
    ca = fgetc(fa), cb = fgetc(fb);
    same = ca == cb;
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return same;
}

static void errors(void) {
  crater_error err = {0};
  CHECK(crater_movie_open("movie_odd.mp4", 321, 240, 30, &err) == NULL);
  CHECK(err.code == 2);
  CHECK_STR_CONTAINS(err.msg, "even");
  CHECK(crater_movie_open("movie_nofps.mp4", 320, 240, 0, &err) == NULL);
  CHECK(crater_movie_open("no_such_dir/m.mp4", 320, 240, 30, &err) == NULL);
  CHECK(err.code == 1);

  /* a frame of the wrong size is refused; closing still succeeds with what was added */
  crater_movie *m = crater_movie_open("movie_wrong_frame.mp4", 64, 48, 30, &err);
  CHECK(m != NULL);
  crater_image small;
  crater_image_alloc(&small, 32, 32);
  CHECK(crater_movie_add_frame(m, &small, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "32x32");
  crater_image_free(&small);
  CHECK(crater_movie_close(m, &err) == 0);
}

int main(void) {
  if (system("ffprobe -version > /dev/null 2>&1") != 0) {
    printf("test_media_movie: ffprobe not found, skipped\n");
    return 77;
  }
  int have_x264 = system("ffmpeg -hide_banner -encoders 2>/dev/null | grep -q libx264") == 0;

  /* 45 frames at 30 fps: exactly 1.5 s, the last frame included */
  remove("movie.mp4");
  if (encode("movie.mp4", 45, 0) == 0) {
    check_movie("movie.mp4", have_x264 ? "h264" : "mpeg4", 45);
    check_colours("movie.mp4", 6);
  }
  /* the same frames give the same file (nothing in it depends on the clock) */
  if (encode("movie_again.mp4", 45, 0) == 0) CHECK(same_bytes("movie.mp4", "movie_again.mp4"));
  if (encode("movie_one.mp4", 1, 0) == 0)
    check_movie("movie_one.mp4", have_x264 ? "h264" : "mpeg4", 1);

  if (encode("movie_bottom_up.mp4", 3, 1) == 0) {
    check_movie("movie_bottom_up.mp4", have_x264 ? "h264" : "mpeg4", 3);
    check_colours("movie_bottom_up.mp4", 6); /* the patches are not mirror-symmetric */
  }

  /* the fallback for an FFmpeg without libx264 */
  setenv("CRATER_MOVIE_ENCODER", "mpeg4", 1);
  if (encode("movie_mpeg4.mp4", 45, 0) == 0) {
    check_movie("movie_mpeg4.mp4", "mpeg4", 45);
    check_colours("movie_mpeg4.mp4", 8);
  }
  setenv("CRATER_MOVIE_ENCODER", "no_such_encoder", 1);
  crater_error err = {0};
  CHECK(crater_movie_open("movie_none.mp4", W, H, FPS, &err) == NULL);
  CHECK_STR_CONTAINS(err.msg, "no no_such_encoder encoder");
  CHECK(access("movie_none.mp4", F_OK) != 0);
  unsetenv("CRATER_MOVIE_ENCODER");

  errors();
  return check_exit("test_media_movie");
}
