/* MP4 movies through libavcodec/libavformat (FFmpeg 5.1).
 *
 * The choices, each measured with FFmpeg 5.1 on 1280x720 rendered frames:
 * - libx264 at preset veryfast, crf 20: ~12 ms per 1280x720 frame; slower presets gave no
 *   smaller files on these frames. Without libx264, the native mpeg4 encoder (bigger files,
 *   but every FFmpeg has it). CRATER_MOVIE_ENCODER=mpeg4 forces the fallback (for tests).
 * - yuv420p, the only format browsers play; it needs even width and height.
 * - libswscale would convert with the BT.601 matrix; we ask for BT.709 (HD video) and tag
 *   the stream with it, so players do not shift the colours.
 * - Packet timestamps are rescaled to the stream's time base and every packet gets a
 *   duration: without one, FFmpeg 5.1's MP4 lacks the last frame's duration and comes out
 *   one frame short. N frames at f fps are exactly N/f seconds.
 * - +faststart moves the index (moov) before the data so a browser can start playing while
 *   the file downloads. The muxer writes to a temporary that is renamed on close.
 * - The libraries are opened at the first movie (ffmpeg_open), not linked. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "media/media.h"
#include "util/library.h"

/* FFmpeg is opened by the first movie, not linked: its libraries and theirs (x264, x265,
 * rav1e, librsvg, GnuTLS: about a hundred) are 20 MB resident, which every command carried,
 * the engine's included. Each function is called through ff, typed from its declaration. */
#define FFMPEG_FUNCTIONS(X) \
  X(AVUTIL, av_strerror) \
  X(AVUTIL, av_log_get_level) \
  X(AVUTIL, av_log_set_level) \
  X(AVUTIL, av_opt_set) \
  X(AVUTIL, av_frame_alloc) \
  X(AVUTIL, av_frame_free) \
  X(AVUTIL, av_frame_get_buffer) \
  X(AVUTIL, av_frame_make_writable) \
  X(AVUTIL, av_dict_set) \
  X(AVUTIL, av_dict_free) \
  X(AVCODEC, avcodec_find_encoder_by_name) \
  X(AVCODEC, avcodec_find_encoder) \
  X(AVCODEC, avcodec_alloc_context3) \
  X(AVCODEC, avcodec_free_context) \
  X(AVCODEC, avcodec_open2) \
  X(AVCODEC, avcodec_parameters_from_context) \
  X(AVCODEC, avcodec_send_frame) \
  X(AVCODEC, avcodec_receive_packet) \
  X(AVCODEC, av_packet_alloc) \
  X(AVCODEC, av_packet_free) \
  X(AVCODEC, av_packet_rescale_ts) \
  X(AVFORMAT, avformat_alloc_output_context2) \
  X(AVFORMAT, avformat_new_stream) \
  X(AVFORMAT, avformat_free_context) \
  X(AVFORMAT, avformat_write_header) \
  X(AVFORMAT, av_interleaved_write_frame) \
  X(AVFORMAT, av_write_trailer) \
  X(AVFORMAT, avio_open) \
  X(AVFORMAT, avio_closep) \
  X(SWSCALE, sws_getContext) \
  X(SWSCALE, sws_freeContext) \
  X(SWSCALE, sws_scale) \
  X(SWSCALE, sws_getCoefficients) \
  X(SWSCALE, sws_setColorspaceDetails)

static struct {
#define X(library, name) __typeof__(name) *name;
  FFMPEG_FUNCTIONS(X)
#undef X
  int tried;
  char error[1024]; /* why it could not be opened, said again at every try */
} ff;


static int ffmpeg_open(crater_error *err) {
  if (!ff.tried) {
    ff.tried = 1;
    static const struct {
      const char *soname, *library;
    } libraries[] = {{"libavutil.so." AV_STRINGIFY(LIBAVUTIL_VERSION_MAJOR), "AVUTIL"},
                     {"libavcodec.so." AV_STRINGIFY(LIBAVCODEC_VERSION_MAJOR), "AVCODEC"},
                     {"libavformat.so." AV_STRINGIFY(LIBAVFORMAT_VERSION_MAJOR), "AVFORMAT"},
                     {"libswscale.so." AV_STRINGIFY(LIBSWSCALE_VERSION_MAJOR), "SWSCALE"}};
    static const struct {
      const char *library, *name;
    } functions[] = {
#define X(library, name) {#library, #name},
        FFMPEG_FUNCTIONS(X)
#undef X
    };
    void **const slots_all[] = {
#define X(library, name) (void **)&ff.name,
        FFMPEG_FUNCTIONS(X)
#undef X
    };
    enum { COUNT = sizeof functions / sizeof functions[0] };
    crater_error why = {0};
    for (size_t l = 0; l < sizeof libraries / sizeof libraries[0]; l++) {
      const char *names[COUNT];
      void **slots[COUNT];
      int count = 0;
      for (int k = 0; k < COUNT; k++)
        if (strcmp(functions[k].library, libraries[l].library) == 0)
          names[count] = functions[k].name, slots[count++] = slots_all[k];
      void *library;
      if (crater_library_open("movie", libraries[l].soname, names, slots, count, &library, &why)) {
        snprintf(ff.error, sizeof ff.error, "%s", why.msg);
        break;
      }
    }
  }
  return ff.error[0] ? crater_fail(err, 1, "%s", ff.error) : 0;
}

struct crater_movie {
  AVFormatContext *format;
  AVCodecContext *encoder;
  AVStream *stream;
  AVFrame *frame;     /* the yuv420p frame handed to the encoder */
  AVPacket *packet;
  struct SwsContext *scaler;
  int width, height;
  int64_t next_pts;   /* in encoder time base units: one per frame */
  char path[4096], tmp[4096];
};

static int av_fail(crater_error *err, const char *path, const char *what, int averr) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {0};
  ff.av_strerror(averr, text, sizeof text);
  return crater_fail(err, 1, "%s: %s: %s", path, what, text);
}

static void movie_free(crater_movie *m) {
  if (!m) return;
  if (m->format) {
    if (m->format->pb) ff.avio_closep(&m->format->pb);
    ff.avformat_free_context(m->format);
  }
  ff.avcodec_free_context(&m->encoder);
  ff.av_frame_free(&m->frame);
  ff.av_packet_free(&m->packet);
  ff.sws_freeContext(m->scaler);
  free(m);
}

/* The encoder's library banner and the muxer's "second pass" notice are noise on a
 * terminal that shows progress; keep warnings and errors unless the user chose a level. */
static void quiet_ffmpeg_logs(void) {
  if (ff.av_log_get_level() == AV_LOG_INFO) ff.av_log_set_level(AV_LOG_WARNING);
}

static const AVCodec *pick_encoder(void) {
  const char *forced = getenv("CRATER_MOVIE_ENCODER");
  if (forced && *forced) return ff.avcodec_find_encoder_by_name(forced);
  const AVCodec *codec = ff.avcodec_find_encoder_by_name("libx264");
  return codec ? codec : ff.avcodec_find_encoder(AV_CODEC_ID_MPEG4);
}

crater_movie *crater_movie_open(const char *path, int width, int height, int fps,
                                crater_error *err) {
  if (width <= 0 || height <= 0 || (width | height) & 1) {
    crater_fail(err, 2, "%s: movie size %dx%d must be positive and even (yuv420p)", path, width,
                height);
    return NULL;
  }
  if (fps <= 0 || fps > 1000) {
    crater_fail(err, 2, "%s: movie frame rate %d out of range", path, fps);
    return NULL;
  }
  if (ffmpeg_open(err)) return NULL;
  quiet_ffmpeg_logs();
  crater_movie *m = crater_calloc(1, sizeof *m);
  m->width = width;
  m->height = height;
  snprintf(m->path, sizeof m->path, "%s", path);
  crater_temp_path(m->tmp, sizeof m->tmp, path);

  const AVCodec *codec = pick_encoder();
  if (!codec) {
    const char *forced = getenv("CRATER_MOVIE_ENCODER");
    crater_fail(err, 1, "%s: no %s encoder in this FFmpeg", path,
                forced && *forced ? forced : "H.264 (libx264) or mpeg4");
    goto fail;
  }
  int rc = ff.avformat_alloc_output_context2(&m->format, NULL, "mp4", m->tmp);
  if (rc < 0 || !m->format) {
    av_fail(err, path, "cannot set up the MP4 muxer", rc);
    goto fail;
  }
  m->stream = ff.avformat_new_stream(m->format, NULL);
  m->encoder = ff.avcodec_alloc_context3(codec);
  m->frame = ff.av_frame_alloc();
  m->packet = ff.av_packet_alloc();
  if (!m->stream || !m->encoder || !m->frame || !m->packet) {
    crater_fail(err, 1, "%s: out of memory in FFmpeg", path);
    goto fail;
  }

  AVCodecContext *enc = m->encoder;
  enc->width = width;
  enc->height = height;
  enc->time_base = (AVRational){1, fps};
  enc->framerate = (AVRational){fps, 1};
  enc->sample_aspect_ratio = (AVRational){1, 1};
  enc->pix_fmt = AV_PIX_FMT_YUV420P;
  enc->gop_size = 2 * fps; /* a keyframe every 2 s keeps seeking in the viewer quick */
  /* one thread: the encoder is ~20x faster than the renderer anyway, the cores belong to the
   * engine, and a single-threaded x264 gives the same bytes on every run */
  enc->thread_count = 1;
  enc->colorspace = AVCOL_SPC_BT709;
  enc->color_primaries = AVCOL_PRI_BT709;
  enc->color_trc = AVCOL_TRC_BT709;
  enc->color_range = AVCOL_RANGE_MPEG;
  if (codec->id == AV_CODEC_ID_H264) {
    ff.av_opt_set(enc->priv_data, "preset", "veryfast", 0);
    ff.av_opt_set(enc->priv_data, "crf", "20", 0);
  } else {
    enc->flags |= AV_CODEC_FLAG_QSCALE; /* constant quality, like crf */
    enc->global_quality = FF_QP2LAMBDA * 3;
    enc->max_b_frames = 0;
  }
  if (m->format->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  if ((rc = ff.avcodec_open2(enc, codec, NULL)) < 0) {
    av_fail(err, path, "cannot open the video encoder", rc);
    goto fail;
  }
  if ((rc = ff.avcodec_parameters_from_context(m->stream->codecpar, enc)) < 0) {
    av_fail(err, path, "cannot copy the encoder parameters", rc);
    goto fail;
  }
  m->stream->time_base = enc->time_base;
  m->stream->avg_frame_rate = enc->framerate;

  m->frame->format = AV_PIX_FMT_YUV420P;
  m->frame->width = width;
  m->frame->height = height;
  m->frame->color_range = AVCOL_RANGE_MPEG;
  m->frame->colorspace = AVCOL_SPC_BT709;
  m->frame->color_primaries = AVCOL_PRI_BT709;
  m->frame->color_trc = AVCOL_TRC_BT709;
  if ((rc = ff.av_frame_get_buffer(m->frame, 0)) < 0) {
    av_fail(err, path, "cannot allocate a frame", rc);
    goto fail;
  }
  m->scaler = ff.sws_getContext(width, height, AV_PIX_FMT_BGRA, width, height, AV_PIX_FMT_YUV420P,
                             SWS_BILINEAR, NULL, NULL, NULL);
  if (!m->scaler) {
    crater_fail(err, 1, "%s: cannot set up the BGRA to yuv420p conversion", path);
    goto fail;
  }
  /* source: full-range RGB; destination: BT.709 matrix, limited (16-235) range */
  const int *bt709 = ff.sws_getCoefficients(SWS_CS_ITU709);
  ff.sws_setColorspaceDetails(m->scaler, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);

  if ((rc = ff.avio_open(&m->format->pb, m->tmp, AVIO_FLAG_WRITE)) < 0) {
    av_fail(err, m->tmp, "cannot write", rc);
    goto fail;
  }
  AVDictionary *options = NULL;
  ff.av_dict_set(&options, "movflags", "+faststart", 0);
  rc = ff.avformat_write_header(m->format, &options);
  ff.av_dict_free(&options);
  if (rc < 0) {
    av_fail(err, path, "cannot write the MP4 header", rc);
    goto fail;
  }
  return m;

fail:
  if (m->format && m->format->pb) unlink(m->tmp);
  movie_free(m);
  return NULL;
}

/* Hands one frame (or NULL to flush) to the encoder and muxes whatever comes out. */
static int encode(crater_movie *m, AVFrame *frame, crater_error *err) {
  int rc = ff.avcodec_send_frame(m->encoder, frame);
  if (rc < 0) return av_fail(err, m->path, "encoding failed", rc);
  for (;;) {
    rc = ff.avcodec_receive_packet(m->encoder, m->packet);
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return 0;
    if (rc < 0) return av_fail(err, m->path, "encoding failed", rc);
    if (m->packet->duration <= 0) m->packet->duration = 1; /* one frame, encoder time base */
    ff.av_packet_rescale_ts(m->packet, m->encoder->time_base, m->stream->time_base);
    m->packet->stream_index = m->stream->index;
    rc = ff.av_interleaved_write_frame(m->format, m->packet); /* takes the packet's data */
    if (rc < 0) return av_fail(err, m->path, "cannot write a packet", rc);
  }
}

int crater_movie_add_frame(crater_movie *m, const crater_image *frame, crater_error *err) {
  if (!m) return crater_fail(err, 2, "movie not open");
  if (!frame || !frame->bgra || frame->width != m->width || frame->height != m->height ||
      abs(frame->stride) < 4 * frame->width)
    return crater_fail(err, 2, "%s: frame is %dx%d, movie is %dx%d", m->path,
                       frame ? frame->width : 0, frame ? frame->height : 0, m->width, m->height);
  /* the encoder may still hold a reference to the previous frame's buffers */
  int rc = ff.av_frame_make_writable(m->frame);
  if (rc < 0) return av_fail(err, m->path, "cannot reuse the frame", rc);
  const uint8_t *src[1] = {frame->bgra}; /* a negative stride (bottom-up rows) works as is */
  const int stride[1] = {frame->stride};
  ff.sws_scale(m->scaler, src, stride, 0, frame->height, m->frame->data, m->frame->linesize);
  m->frame->pts = m->next_pts++;
  return encode(m, m->frame, err);
}

int crater_movie_close(crater_movie *m, crater_error *err) {
  if (!m) return crater_fail(err, 2, "movie not open");
  int rc = encode(m, NULL, err);
  if (rc == 0) {
    int avrc = ff.av_write_trailer(m->format);
    if (avrc < 0) rc = av_fail(err, m->path, "cannot finish the MP4", avrc);
  }
  if (m->format->pb) {
    int avrc = ff.avio_closep(&m->format->pb);
    if (avrc < 0 && rc == 0) rc = av_fail(err, m->path, "cannot close", avrc);
  }
  if (rc == 0 && rename(m->tmp, m->path) != 0)
    rc = crater_fail(err, 1, "%s: cannot replace: %s", m->path, strerror(errno));
  if (rc != 0) unlink(m->tmp);
  movie_free(m);
  return rc;
}
