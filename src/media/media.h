/* Media files: PNG frames, MP4 movies, image comparison and VTK snapshots.
 * Pixel buffers are 8-bit BGRA (bytes B,G,R,A in memory, which is Cairo's ARGB32 on little
 * endian and what glReadPixels(GL_BGRA) gives), rows top-down with `stride` bytes per row
 * unless a function says otherwise. */
#ifndef CRATER_MEDIA_H
#define CRATER_MEDIA_H

#include <stddef.h>
#include <stdint.h>

#include "media/snapshot.h"
#include "util/util.h"

/* ---- images ---- */
typedef struct crater_image {
  int width, height;
  int stride;      /* bytes per row, >= 4 * width */
  uint8_t *bgra;   /* (height x stride) */
} crater_image;
/* A bottom-up buffer (glReadPixels) can be passed without a copy as a negative stride with
 * bgra pointing at the start of the LAST row in memory (the top of the picture): the PNG,
 * movie and imgdiff functions walk rows with crater_image_row and accept it. */
static inline uint8_t *crater_image_row(const crater_image *img, int y) {
  return img->bgra + (ptrdiff_t)y * img->stride;
}

int crater_image_alloc(crater_image *img, int width, int height);
void crater_image_free(crater_image *img);

/* Writes an RGB (alpha dropped) or RGBA PNG atomically; fast settings (zlib level 1, SUB
 * filter) unless `small` asks for the default compression. */
int crater_png_write(const char *path, const crater_image *img, int keep_alpha, int small,
                     crater_error *err);
/* Reads any 8-bit PNG (gray, RGB, RGBA, palette) into a new BGRA image. */
int crater_png_read(const char *path, crater_image *img, crater_error *err);

/* ---- visual regression (crater imgdiff) ---- */
typedef struct crater_imgdiff_result {
  int64_t pixels, differing;  /* pixels compared; pixels whose max channel difference > threshold */
  double fraction;            /* differing / pixels */
  int max_difference;         /* largest channel difference seen (0..255) */
  int64_t largest_region;     /* pixels in the largest 8-connected region of differing pixels */
} crater_imgdiff_result;
/* Compares two images of the same size; a pixel differs when any channel differs by more than
 * `threshold`. largest_region tells a lost or moved object (a blob of differing pixels) from
 * the same number of isolated pixels that rasterisation rounding scatters over a frame. When diff is not NULL it receives an image showing where (a faded gray copy
 * of a with the differing pixels in red), allocated here: free it with crater_image_free
 * (on error diff->bgra is NULL). Different sizes fail with code 1. */
int crater_imgdiff(const crater_image *a, const crater_image *b, int threshold,
                   crater_imgdiff_result *result, crater_image *diff, crater_error *err);

/* ---- movies: H.264 (libx264) in MP4, yuv420p, BT.709, faststart ---- */
typedef struct crater_movie crater_movie;
/* width and height must be even. Written to a temporary and renamed on close. The encoder is
 * libx264 when FFmpeg has it, else mpeg4; the environment variable CRATER_MOVIE_ENCODER
 * (an FFmpeg encoder name, e.g. mpeg4) forces one. */
crater_movie *crater_movie_open(const char *path, int width, int height, int fps,
                                crater_error *err);
/* Adds one BGRA frame (rows top-down). */
int crater_movie_add_frame(crater_movie *m, const crater_image *frame, crater_error *err);
/* Flushes the encoder, writes the trailer, renames into place; frees m even on error. */
int crater_movie_close(crater_movie *m, crater_error *err);

/* ---- VTK snapshots: XML PolyData (.vtp), appended raw binary, zlib-compressed, with a .pvd
 * index, readable by ParaView and OVITO ---- */
int crater_vtp_write(const char *path, const crater_snapshot *s, crater_error *err);
/* The same file for OVITO, whose VTP particle importer rejects appended and compressed
 * arrays: CRATER_VTP_OVITO writes every array inline (format="binary", base64, no
 * compression; ~1.4x the bytes of raw data, against ~0.8x for the default). ParaView and
 * crater_vtp_read read both layouts. */
typedef enum crater_vtp_layout {
  CRATER_VTP_COMPRESSED = 0, /* appended raw binary, zlib blocks (what crater_vtp_write does) */
  CRATER_VTP_OVITO = 1
} crater_vtp_layout;
int crater_vtp_write_layout(const char *path, const crater_snapshot *s, crater_vtp_layout layout,
                            crater_error *err);
/* The per-particle measures (velocity, stress, criticality, displacement; and speed) are
 * stored as Float32: crater_snapshot_float is the value a file holds for v (nearest float,
 * saturating at +-FLT_MAX), crater_snapshot_round rounds a snapshot's measures so, and the
 * run draws its frames from rounded snapshots, as `crater render` will see them. */
float crater_snapshot_float(double v);
void crater_snapshot_round(crater_snapshot *s);
/* Reads back what crater_vtp_write wrote (every field of crater_snapshot, including the
 * step's metadata, which is stored as FieldData): bit for bit for a rounded snapshot. Allocates s's arrays (free
 * with crater_snapshot_free); s is left untouched on error. */
int crater_vtp_read(const char *path, crater_snapshot *s, crater_error *err);
/* A snapshot in pieces: each rank writes its grains (and their contacts) with
 * crater_vtp_write (crater_vtp_write_contacts) as a piece, and this writes the .pvtp that
 * lists them (VTK's parallel PolyData: the arrays' names and types, then one Piece Source per
 * piece, a file name beside the .pvtp, in rank order). crater_vtp_read and
 * crater_vtp_read_contacts take a .pvtp too: the pieces read one after the other. */
typedef enum crater_vtp_kind { CRATER_VTP_GRAINS, CRATER_VTP_CONTACTS } crater_vtp_kind;
int crater_pvtp_write(const char *path, crater_vtp_kind kind, int pieces, const char *const *sources, crater_error *err);
/* Writes the .pvd index (atomically) listing files[i] at times[i] (file names relative to
 * the .pvd's folder). */
int crater_pvd_write(const char *path, int n, const char *const *files, const double *times,
                     crater_error *err);
/* The same with a part number for each DataSet: the DataSets of one time with parts 0, 1, 2
 * are read by ParaView as the blocks of one multiblock data set (grains, hammer, container). */
int crater_pvd_write_parts(const char *path, int n, const char *const *files, const double *times, const int *parts,
                           crater_error *err);
/* The hammer and the container beside the grains, as closed (hammer) and open-topped
 * (container: wall and platen) cylinder surfaces of 48 segments in VTK XML PolyData (inline
 * ascii: a few kB): the hammer where snapshot s has it (world coordinates, its TimeValue s's
 * time), the container as it stands for the whole run. */
int crater_vtp_write_hammer(const char *path, const crater_snapshot *s, crater_error *err);
int crater_vtp_write_container(const char *path, const crater_snapshot *s, crater_error *err);
/* The contact network beside the grains (docs/outputs.md): snapshot s's contacts as VTK XML
 * PolyData Lines, one cell per contact between the centres of its two grains, with CellData
 * id_a, id_b, force (on a from b), normal_force and overlap; ParaView draws it with a Tube
 * filter. crater_vtp_read_contacts reads one back into s (whose grains, read first, give the
 * contacts' particle indices by id), replacing s's contacts; s's contacts are untouched on error. */
int crater_vtp_write_contacts(const char *path, const crater_snapshot *s, crater_error *err);
int crater_vtp_read_contacts(const char *path, crater_snapshot *s, crater_error *err);
/* The snapshots a run's .pvd lists, in order: for each DataSet whose file is snapshot_N.vtp
 * (or snapshot_N.pvtp),
 * N (the output step) in steps[k] and its time in times[k]. Other DataSets (the hammer, the
 * container) and a DataSet cut short at the end of the text are left out. Returns the count;
 * *steps and *times are malloc'd (free them; NULL when the count is 0). */
int64_t crater_pvd_parse_snapshots(const char *text, int64_t **steps, double **times);

#endif
