/* Reading scene YAML with libfyaml: a scene file (crater_scene_load) and the value of a
 * --set override (crater_scene_set).
 *
 * The bytes are screened before libfyaml sees them (screen_text): a scene is UTF-8 text
 * with no NUL or control bytes and no directive but %YAML 1.x and %TAG. libfyaml 0.7.12
 * does not reject these faithfully: it reads a UTF-16 file or one with a NUL byte as an
 * empty scene, and it spins for ever on an unsupported directive holding an invalid UTF-8
 * byte ("%\xff"). Its loop that skips an unsupported directive stops only at the end of
 * the input (code -1) or a line break, but an invalid byte decodes as another negative
 * code whose width is 0, so the reader never moves on. Screening removes every invalid
 * byte, so no input reaches that loop with one; a watchdog bounds the time a parse may
 * take in case another such loop exists.
 *
 * libfyaml's own diagnostics are collected, never printed, so the first error comes back
 * as one "FILE:LINE: ..." message like every other scene error. Duplicate keys are let
 * through the parser and caught here, so the message can name the key and both lines.
 * libfyaml counts lines from 0; messages count from 1. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <libfyaml.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "scene/scene_private.h"

#define PATH_MAX_KEY 256

/* A scene file is a few kilobytes; anything past this is not a scene. */
#define SCENE_FILE_MAX (1 << 20)
/* Seconds a parse may take before the process gives up (a parse of the largest file takes
 * milliseconds). */
#define PARSE_SECONDS_MAX 10

/* ---- screening the bytes ---- */

/* Length of the valid UTF-8 sequence at s (at most n bytes), or 0 when it is invalid:
 * truncated, overlong, a surrogate or past U+10FFFF. */
static size_t utf8_sequence(const unsigned char *s, size_t n) {
  unsigned c = s[0];
  size_t len;
  unsigned cp;
  if (c < 0x80) return 1;
  if (c >= 0xc2 && c <= 0xdf) len = 2, cp = c & 0x1f;
  else if (c >= 0xe0 && c <= 0xef) len = 3, cp = c & 0x0f;
  else if (c >= 0xf0 && c <= 0xf4) len = 4, cp = c & 0x07;
  else return 0;
  if (n < len) return 0;
  for (size_t i = 1; i < len; i++) {
    if ((s[i] & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (s[i] & 0x3f);
  }
  if ((len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) || cp > 0x10ffff) return 0;
  if (cp >= 0xd800 && cp <= 0xdfff) return 0;
  return len;
}

/* 1 when the directive line (from its '%', without the line break) is %YAML 1.x or %TAG. */
static int directive_supported(const char *line, size_t len) {
  size_t i;
  if (len >= 5 && !memcmp(line, "%TAG", 4) && (line[4] == ' ' || line[4] == '\t')) return 1;
  if (len < 6 || memcmp(line, "%YAML", 5) || (line[5] != ' ' && line[5] != '\t')) return 0;
  for (i = 5; i < len && (line[i] == ' ' || line[i] == '\t'); i++) continue;
  if (len - i < 3 || line[i] != '1' || line[i + 1] != '.') return 0;
  i += 2;
  size_t digits = 0;
  while (i < len && line[i] >= '0' && line[i] <= '9') i++, digits++;
  if (digits == 0) return 0;
  while (i < len && (line[i] == ' ' || line[i] == '\t')) i++;
  return i == len || line[i] == '#';
}

/* Checks that text is something libfyaml reads faithfully; where names the source in
 * messages ("FILE" for a file, with ":LINE" added; "--set K=V" for an override). */
static int screen_text(const char *text, size_t len, const char *where, int is_file,
                       crater_error *err) {
  const unsigned char *u = (const unsigned char *)text;
  /* byte order marks of UTF-32 first: FF FE 00 00 starts like UTF-16 LE */
  static const struct { const char *bom; size_t len; const char *name; } boms[] = {
      {"\x00\x00\xfe\xff", 4, "UTF-32 (big-endian)"},
      {"\xff\xfe\x00\x00", 4, "UTF-32 (little-endian)"},
      {"\xfe\xff", 2, "UTF-16 (big-endian)"},
      {"\xff\xfe", 2, "UTF-16 (little-endian)"},
  };
  for (size_t b = 0; b < sizeof boms / sizeof boms[0]; b++)
    if (len >= boms[b].len && !memcmp(text, boms[b].bom, boms[b].len))
      return crater_fail(err, 2, "%s%s: the text is %s; save it as UTF-8", where,
                         is_file ? ":1" : "", boms[b].name);
  int line = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < len;) {
    unsigned c = u[i];
    char at[64];
    if (is_file) snprintf(at, sizeof at, ":%d", line);
    else at[0] = 0;
    int column = (int)(i - line_start) + 1;
    if (c == 0)
      return crater_fail(err, 2, "%s%s: NUL byte at column %d (a scene is UTF-8 text; "
                         "UTF-16 and UTF-32 are not read)", where, at, column);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f)
      return crater_fail(err, 2, "%s%s: control character 0x%02X at column %d", where, at, c,
                         column);
    size_t n = utf8_sequence(u + i, len - i);
    if (n == 0)
      return crater_fail(err, 2, "%s%s: invalid UTF-8 (byte 0x%02X) at column %d; a scene "
                         "is UTF-8 text", where, at, c, column);
    /* a directive is checked once its whole line has been screened */
    if (line_start < len && text[line_start] == '%' &&
        (c == '\n' || i + n == len)) {
      size_t end = c == '\n' ? i : len;
      while (end > line_start && text[end - 1] == '\r') end--;
      if (!directive_supported(text + line_start, end - line_start)) {
        char shown[96];
        scene_quote_for_message(text + line_start, end - line_start, shown, sizeof shown);
        return crater_fail(err, 2, "%s%s: unsupported YAML directive %s (only %%YAML 1.x and "
                           "%%TAG are read)", where, at, shown);
      }
    }
    if (c == '\n') line++, line_start = i + 1;
    i += n;
  }
  return 0;
}

/* ---- a time bound on parsing ---- */

/* libfyaml cannot be interrupted, so a parse that does not finish ends the process with a
 * message and status 2: a hang is worse than an exit. */
typedef struct watchdog {
  pthread_t thread;
  pthread_mutex_t lock;
  pthread_cond_t done_cond;
  int done, started;
  char what[CRATER_TEXT_MAX + 64];
} watchdog;

static void *watchdog_main(void *arg) {
  watchdog *w = arg;
  struct timespec deadline;
  clock_gettime(CLOCK_REALTIME, &deadline);
  deadline.tv_sec += PARSE_SECONDS_MAX;
  pthread_mutex_lock(&w->lock);
  int rc = 0;
  while (!w->done && rc != ETIMEDOUT) rc = pthread_cond_timedwait(&w->done_cond, &w->lock, &deadline);
  int expired = !w->done;
  pthread_mutex_unlock(&w->lock);
  if (expired) {
    fprintf(stderr, "crater: %s: the YAML parser did not finish in %d s; giving up\n", w->what,
            PARSE_SECONDS_MAX);
    _exit(2);
  }
  return NULL;
}

static void watchdog_start(watchdog *w, const char *what) {
  memset(w, 0, sizeof *w);
  snprintf(w->what, sizeof w->what, "%s", what);
#ifndef CRATER_FUZZING /* under a fuzzer, a hang is what is looked for */
  pthread_mutex_init(&w->lock, NULL);
  pthread_cond_init(&w->done_cond, NULL);
  w->started = pthread_create(&w->thread, NULL, watchdog_main, w) == 0;
  if (!w->started) {
    pthread_cond_destroy(&w->done_cond);
    pthread_mutex_destroy(&w->lock);
  }
#endif
}

static void watchdog_stop(watchdog *w) {
  if (!w->started) return;
  pthread_mutex_lock(&w->lock);
  w->done = 1;
  pthread_cond_signal(&w->done_cond);
  pthread_mutex_unlock(&w->lock);
  pthread_join(w->thread, NULL);
  pthread_cond_destroy(&w->done_cond);
  pthread_mutex_destroy(&w->lock);
}

/* A parser whose diagnostics are collected instead of written to stderr. */
static struct fy_parser *quiet_parser(struct fy_diag **diag_out) {
  struct fy_diag_cfg dcfg;
  fy_diag_cfg_default(&dcfg);
  dcfg.fp = NULL;
  dcfg.output_fn = NULL;
  dcfg.colorize = false;
  struct fy_diag *diag = fy_diag_create(&dcfg);
  if (!diag) return NULL;
  fy_diag_set_collect_errors(diag, true);

  struct fy_parse_cfg cfg;
  memset(&cfg, 0, sizeof cfg);
  cfg.flags = FYPCF_QUIET | FYPCF_ALLOW_DUPLICATE_KEYS | FYPCF_DEFAULT_VERSION_1_2 |
              FYPCF_JSON_NONE;
  cfg.diag = diag;
  struct fy_parser *parser = fy_parser_create(&cfg);
  if (!parser) {
    fy_diag_destroy(diag);
    return NULL;
  }
  *diag_out = diag;
  return parser;
}

static void quiet_parser_destroy(struct fy_parser *parser, struct fy_diag *diag) {
  fy_parser_destroy(parser);
  fy_diag_destroy(diag);
}

/* The first collected error, or NULL. */
static struct fy_diag_error *first_error(struct fy_diag *diag) {
  void *iter = NULL;
  struct fy_diag_error *e;
  while ((e = fy_diag_errors_iterate(diag, &iter)))
    if (e->type >= FYET_ERROR) return e;
  return NULL;
}

/* 1-based line where a node starts, or fallback when libfyaml kept no token for it (an
 * empty value) */
static int node_line(struct fy_node *node, int fallback) {
  if (!node) return fallback;
  switch (fy_node_get_type(node)) {
    case FYNT_SCALAR: {
      struct fy_token *t = fy_node_get_scalar_token(node);
      const struct fy_mark *m = t ? fy_token_start_mark(t) : NULL;
      return m ? m->line + 1 : fallback;
    }
    case FYNT_MAPPING: {
      void *iter = NULL;
      struct fy_node_pair *pair = fy_node_mapping_iterate(node, &iter);
      return pair ? node_line(fy_node_pair_key(pair), fallback) : fallback;
    }
    case FYNT_SEQUENCE: {
      void *iter = NULL;
      struct fy_node *item = fy_node_sequence_iterate(node, &iter);
      return item ? node_line(item, fallback) : fallback;
    }
  }
  return fallback;
}

/* ---- scalar text ---- */

/* libfyaml 0.7.12 misreads a single-quoted scalar holding two escaped quotes in a row
 * ('a''''b' comes back as a''') and leaks the buffer it built, so crater unquotes
 * single-quoted scalars itself, from the bytes the parser read. The copies live until the
 * source is released. */
typedef struct yaml_source {
  const char *text; /* the bytes given to the parser */
  size_t len;
  char **copies;
  int count, cap;
} yaml_source;

static void yaml_source_release(yaml_source *src) {
  for (int i = 0; i < src->count; i++) free(src->copies[i]);
  free(src->copies);
  src->copies = NULL;
  src->count = src->cap = 0;
}

static int is_blank(char c) { return c == ' ' || c == '\t'; }
static int is_break(char c) { return c == '\n' || c == '\r'; }

/* The value of a single-quoted scalar's content (the n bytes between its quotes) into out,
 * which holds n bytes; returns its length. YAML 1.2, section 7.3.2: '' is one quote; blanks
 * next to a line break are dropped; one break folds to a space, and a break followed by k
 * empty lines to k newlines. */
static size_t unquote_single(const char *raw, size_t n, char *out) {
  size_t used = 0;
  for (size_t i = 0; i < n;) {
    if (raw[i] == '\'' && i + 1 < n && raw[i + 1] == '\'') {
      out[used++] = '\'';
      i += 2;
    } else if (is_blank(raw[i])) {
      size_t j = i;
      while (j < n && is_blank(raw[j])) j++;
      if (j == n || !is_break(raw[j]))
        while (i < j) out[used++] = raw[i++];
      i = j;
    } else if (is_break(raw[i])) {
      int breaks = 0;
      while (i < n && (is_break(raw[i]) || is_blank(raw[i]))) {
        if (raw[i] == '\r' && i + 1 < n && raw[i + 1] == '\n') i++;
        if (is_break(raw[i])) breaks++;
        i++;
      }
      if (breaks == 1) out[used++] = ' ';
      else
        for (int b = 1; b < breaks; b++) out[used++] = '\n';
    } else {
      out[used++] = raw[i++];
    }
  }
  return used;
}

/* The text of a scalar node (NULL when it has none). */
static const char *scalar_text(yaml_source *src, struct fy_node *node, size_t *len) {
  struct fy_token *t = fy_node_get_scalar_token(node);
  if (t && fy_token_scalar_style(t) == FYSS_SINGLE_QUOTED) {
    const struct fy_mark *a = fy_token_start_mark(t), *b = fy_token_end_mark(t);
    /* the marks bound the content, inside the quotes */
    if (a && b && a->input_pos >= 1 && a->input_pos <= b->input_pos && b->input_pos < src->len &&
        src->text[a->input_pos - 1] == '\'' && src->text[b->input_pos] == '\'') {
      size_t n = b->input_pos - a->input_pos;
      char *copy = crater_alloc(n + 1);
      *len = unquote_single(src->text + a->input_pos, n, copy);
      copy[*len] = 0;
      if (src->count == src->cap) {
        src->cap = src->cap ? 2 * src->cap : 8;
        src->copies = crater_realloc(src->copies, (size_t)src->cap * sizeof *src->copies);
      }
      src->copies[src->count++] = copy;
      return copy;
    }
  }
  return fy_node_get_scalar(node, len);
}

static scene_value value_of(yaml_source *src, struct fy_node *node) {
  scene_value v = {VALUE_NULL, "", 0, 0};
  if (!node) return v;
  switch (fy_node_get_type(node)) {
    case FYNT_MAPPING: v.kind = VALUE_MAPPING; break;
    case FYNT_SEQUENCE: v.kind = VALUE_SEQUENCE; break;
    case FYNT_SCALAR: {
      enum fy_node_style style = fy_node_get_style(node);
      v.kind = VALUE_SCALAR;
      v.text = scalar_text(src, node, &v.len);
      if (!v.text) v.text = "", v.len = 0;
      v.quoted = style != FYNS_PLAIN;
      /* an empty plain value ("key:") is YAML's null */
      if (!v.quoted && v.len == 0) v.kind = VALUE_NULL;
      break;
    }
  }
  return v;
}

typedef struct load_context {
  crater_scene *scene;
  const char *file;
  crater_error *err;
  yaml_source *src;
} load_context;

/* Reads one mapping level whose keys are below prefix ("" at the top). */
static int load_mapping(load_context *c, struct fy_node *map, const char *prefix, int map_line) {
  enum { SEEN_MAX = 128 };
  struct { const char *text; size_t len; int line; } seen[SEEN_MAX];
  int seen_count = 0;
  void *iter = NULL;
  struct fy_node_pair *pair;
  while ((pair = fy_node_mapping_iterate(map, &iter))) {
    struct fy_node *key_node = fy_node_pair_key(pair);
    struct fy_node *value_node = fy_node_pair_value(pair);
    int line = node_line(key_node, map_line);
    if (!key_node || fy_node_get_type(key_node) != FYNT_SCALAR || fy_node_is_alias(key_node))
      return crater_fail(c->err, 2, "%s:%d: %s%skeys must be plain names", c->file, line,
                         prefix, prefix[0] ? ": " : "");
    size_t key_len;
    const char *key_text = scalar_text(c->src, key_node, &key_len);
    char path[PATH_MAX_KEY];
    if (!key_text || key_len == 0 || key_len + strlen(prefix) + 2 > sizeof path)
      return crater_fail(c->err, 2, "%s:%d: %s%sempty or overlong key", c->file, line, prefix,
                         prefix[0] ? ": " : "");
    snprintf(path, sizeof path, "%s%s%.*s", prefix, prefix[0] ? "." : "", (int)key_len, key_text);
    /* a quoted key may hold control characters; keep the message on one line */
    for (char *ch = path; *ch; ch++)
      if ((unsigned char)*ch < 0x20 || *ch == 0x7f) *ch = '?';
    if (key_len == 2 && !memcmp(key_text, "<<", 2))
      return crater_fail(c->err, 2, "%s:%d: %s: YAML merge keys are not supported; write the keys out",
                         c->file, line, path);

    for (int i = 0; i < seen_count; i++)
      if (seen[i].len == key_len && !memcmp(seen[i].text, key_text, key_len))
        return crater_fail(c->err, 2, "%s:%d: %s: duplicate key (first given on line %d)",
                           c->file, line, path, seen[i].line);
    if (seen_count < SEEN_MAX) {
      seen[seen_count].text = key_text;
      seen[seen_count].len = key_len;
      seen[seen_count].line = line;
      seen_count++;
    }

    /* "container.diameter: 3" written flat: the format nests sections, and a flat key
     * would escape the duplicate check */
    if (memchr(key_text, '.', key_len)) {
      const char *dot = strrchr(path, '.');
      if (scene_key_find(path, strlen(path)))
        return crater_fail(c->err, 2, "%s:%d: %s: unknown key (sections nest: write %.*s: {%s: ...})",
                           c->file, line, path, (int)(dot - path), path, dot + 1);
      char hint[PATH_MAX_KEY + 32];
      scene_suggest(path, hint, sizeof hint);
      return crater_fail(c->err, 2, "%s:%d: %s: unknown key%s", c->file, line, path, hint);
    }

    /* aliases (&anchor / *anchor) are followed here rather than by resolving the whole
     * document, which would re-check duplicate keys with a message naming neither key */
    int aliased = value_node && fy_node_is_alias(value_node);
    if (aliased) {
      struct fy_node *target = fy_node_resolve_alias(value_node);
      if (!target) {
        size_t alias_len;
        const char *alias = fy_node_get_scalar(value_node, &alias_len);
        return crater_fail(c->err, 2, "%s:%d: %s: unknown alias *%.*s", c->file, line, path,
                           (int)alias_len, alias ? alias : "");
      }
      value_node = target;
    }

    const scene_key *k = scene_key_find(path, strlen(path));
    if (k) {
      char where[PATH_MAX_KEY + CRATER_TEXT_MAX];
      scene_value v = value_of(c->src, value_node);
      /* the value's own line, except for an alias, whose target may be far away */
      int value_line = (v.kind == VALUE_SCALAR && !aliased) ? node_line(value_node, line) : line;
      snprintf(where, sizeof where, "%s:%d: %s", c->file, value_line, path);
      if (scene_assign(c->scene, k, &v, where, c->scene->source_dir, c->err) != 0) return -1;
      continue;
    }
    if (scene_is_section(path, strlen(path))) {
      scene_value v = value_of(c->src, value_node);
      if (v.kind == VALUE_NULL) continue; /* "section:" with every key commented out */
      if (v.kind != VALUE_MAPPING) {
        char got[96];
        if (v.kind == VALUE_SCALAR) scene_quote_for_message(v.text, v.len, got, sizeof got);
        else snprintf(got, sizeof got, "a sequence");
        const char *example = scene_section_example(path, strlen(path));
        size_t path_len = strlen(path);
        return crater_fail(c->err, 2,
                           "%s:%d: %s: is a section and needs a mapping of its keys "
                           "(for example %s: {%.*s: ...}), got %s",
                           c->file, line, path, path, (int)strcspn(example + path_len + 1, "."),
                           example + path_len + 1, got);
      }
      if (load_mapping(c, value_node, path, line) != 0) return -1;
      continue;
    }
    char hint[PATH_MAX_KEY + 32];
    scene_suggest(path, hint, sizeof hint);
    return crater_fail(c->err, 2, "%s:%d: %s: unknown key%s", c->file, line, path, hint);
  }
  return 0;
}

/* The whole file in memory, so a missing or unreadable file gets the system's reason. */
static char *read_file(const char *path, size_t *len, crater_error *err) {
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    crater_fail(err, 2, "%s: cannot read: %s", path, strerror(errno));
    return NULL;
  }
  size_t cap = 4096, used = 0;
  char *buf = crater_alloc(cap);
  for (;;) {
    size_t got = fread(buf + used, 1, cap - used, fp);
    used += got;
    if (used < cap || used > SCENE_FILE_MAX) break;
    cap *= 2;
    buf = crater_realloc(buf, cap);
  }
  int failed = ferror(fp);
  int saved = errno;
  fclose(fp);
  if (failed) {
    free(buf);
    crater_fail(err, 2, "%s: cannot read: %s", path, strerror(saved));
    return NULL;
  }
  if (used > SCENE_FILE_MAX) {
    free(buf);
    crater_fail(err, 2, "%s: more than %d bytes: not a scene file", path, SCENE_FILE_MAX);
    return NULL;
  }
  *len = used;
  return buf;
}

/* 1 when text holds only blanks, line breaks and comments; otherwise 0 with *line the
 * first line holding something else. */
static int text_is_blank(const char *text, size_t len, int *line) {
  int at = 1, in_comment = 0;
  for (size_t i = 0; i < len; i++) {
    char c = text[i];
    if (c == '\n') at++, in_comment = 0;
    else if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n'))
      in_comment = 1;
    else if (!in_comment && c != ' ' && c != '\t' && c != '\r') {
      *line = at;
      return 0;
    }
  }
  return 1;
}

static int yaml_error(crater_error *err, const char *file, struct fy_diag *diag, int fallback) {
  struct fy_diag_error *e = first_error(diag);
  if (!e) return crater_fail(err, 2, "%s:%d: YAML syntax error", file, fallback);
  return crater_fail(err, 2, "%s:%d: YAML syntax error: %s", file, e->line + 1,
                     e->msg ? e->msg : "invalid YAML");
}

int crater_scene_load(crater_scene *scene, const char *path, crater_error *err) {
  crater_scene_defaults(scene);
  snprintf(scene->source_path, sizeof scene->source_path, "%s", path);
  crater_path_dirname(scene->source_dir, sizeof scene->source_dir, path);
  scene_file_stem(path, scene->name, sizeof scene->name);

  size_t len = 0;
  char *text = read_file(path, &len, err);
  if (!text) return -1;
  if (screen_text(text, len, path, 1, err) != 0) {
    free(text);
    return -1;
  }

  struct fy_diag *diag = NULL;
  struct fy_parser *parser = quiet_parser(&diag);
  if (!parser) {
    free(text);
    return crater_fail(err, 1, "%s: cannot start the YAML parser", path);
  }
  int status = 0;
  struct fy_document *doc = NULL, *extra = NULL;
  yaml_source src = {text, len, NULL, 0, 0};
  if (fy_parser_set_string(parser, text, len) != 0) {
    status = crater_fail(err, 2, "%s: cannot read as YAML", path);
    goto done;
  }
  watchdog dog;
  watchdog_start(&dog, path);
  doc = fy_parse_load_document(parser);
  if (doc && !first_error(diag)) extra = fy_parse_load_document(parser);
  watchdog_stop(&dog);
  if (first_error(diag) && !extra) {
    status = yaml_error(err, path, diag, 1);
    goto done;
  }
  if (!doc) {
    /* empty (or comments only): every key at its default; anything else read as no
     * document is not what its author meant */
    int line = 0;
    if (text_is_blank(text, len, &line)) goto done;
    status = crater_fail(err, 2, "%s:%d: no YAML document (a scene is a mapping of keys and "
                         "sections)", path, line);
    goto done;
  }

  if (extra || first_error(diag)) {
    status = extra ? crater_fail(err, 2, "%s:%d: a scene file holds one YAML document, found a second",
                                 path, node_line(fy_document_root(extra), 1))
                   : yaml_error(err, path, diag, 1);
    goto done;
  }

  struct fy_node *root = fy_document_root(doc);
  if (!root) goto done;
  if (fy_node_get_type(root) != FYNT_MAPPING) {
    scene_value v = value_of(&src, root);
    /* a lone "~" or "null" is an empty scene, like an empty file */
    if (v.kind == VALUE_NULL || (!v.quoted && ((v.len == 1 && v.text[0] == '~') ||
                                               (v.len == 4 && !memcmp(v.text, "null", 4)))))
      goto done;
    status = crater_fail(err, 2, "%s:%d: a scene is a mapping of keys and sections, got %s",
                         path, node_line(root, 1),
                         v.kind == VALUE_SEQUENCE ? "a sequence" : "a scalar");
    goto done;
  }
  load_context c = {scene, path, err, &src};
  status = load_mapping(&c, root, "", 1);

done:
  if (extra) fy_parse_document_destroy(parser, extra);
  if (doc) fy_parse_document_destroy(parser, doc);
  quiet_parser_destroy(parser, diag);
  yaml_source_release(&src);
  free(text);
  return status;
}

int crater_scene_set(crater_scene *scene, const char *assignment, crater_error *err) {
  const char *eq = strchr(assignment, '=');
  if (!eq || eq == assignment)
    return crater_fail(err, 2, "--set %s: expected section.key=value", assignment);
  size_t key_len = (size_t)(eq - assignment);
  const char *value_text = eq + 1;
  char key[PATH_MAX_KEY];
  snprintf(key, sizeof key, "%.*s", (int)(key_len < sizeof key ? key_len : sizeof key - 1),
           assignment);
  char where[PATH_MAX_KEY + CRATER_TEXT_MAX];
  snprintf(where, sizeof where, "--set %.*s", CRATER_TEXT_MAX, assignment);
  /* the message stays one line of valid text whatever the value holds */
  for (size_t i = 0; where[i];) {
    unsigned char *u = (unsigned char *)where + i;
    size_t n = utf8_sequence(u, strlen(where + i));
    if (n == 0 || u[0] < 0x20 || u[0] == 0x7f) u[0] = '?', n = 1;
    i += n;
  }

  const scene_key *k = scene_key_find(assignment, key_len);
  if (!k) {
    if (scene_is_section(assignment, key_len)) {
      const char *example = scene_section_example(key, key_len);
      return crater_fail(err, 2, "%s: %s is a section; set one of its keys, for example %s",
                         where, key, example);
    }
    char hint[PATH_MAX_KEY + 32];
    scene_suggest(key, hint, sizeof hint);
    return crater_fail(err, 2, "%s: unknown key %s%s", where, key, hint);
  }

  /* the value is read as a YAML scalar, so "5e6", "true", "'text'" mean what they mean in a file */
  struct fy_diag *diag = NULL;
  struct fy_parser *parser = quiet_parser(&diag);
  if (!parser) return crater_fail(err, 1, "%s: cannot start the YAML parser", where);
  int status = 0;
  struct fy_document *doc = NULL, *extra = NULL;
  size_t value_len = strlen(value_text);
  if (value_len == 0) {
    /* "key=" gives nothing, as "key:" does in a file */
    scene_value nothing = {VALUE_NULL, "", 0, 0};
    status = scene_assign(scene, k, &nothing, where, "", err);
    goto done;
  }
  if (screen_text(value_text, value_len, where, 0, err) != 0) {
    status = -1;
    goto done;
  }
  if (fy_parser_set_string(parser, value_text, value_len) != 0) {
    status = crater_fail(err, 2, "%s: cannot read the value as YAML", where);
    goto done;
  }
  watchdog dog;
  watchdog_start(&dog, where);
  doc = fy_parse_load_document(parser);
  if (doc && !first_error(diag)) extra = fy_parse_load_document(parser);
  watchdog_stop(&dog);
  if (extra) {
    status = crater_fail(err, 2, "%s: a value is one YAML scalar, found a second document", where);
    goto done;
  }
  if (!doc && !first_error(diag)) {
    int line = 0;
    if (!text_is_blank(value_text, value_len, &line)) {
      status = crater_fail(err, 2, "%s: no YAML value found", where);
      goto done;
    }
  }
  if (first_error(diag)) {
    struct fy_diag_error *e = first_error(diag);
    status = crater_fail(err, 2, "%s: not a valid YAML value: %s", where,
                         e && e->msg ? e->msg : "syntax error");
    goto done;
  }
  struct fy_node *root = doc ? fy_document_root(doc) : NULL;
  if (root && fy_node_is_alias(root)) {
    status = crater_fail(err, 2, "%s: an alias cannot be resolved in a --set value", where);
    goto done;
  }
  yaml_source src = {value_text, value_len, NULL, 0, 0};
  scene_value v = value_of(&src, root);
  /* --set paths are typed on the command line, so they resolve against the current folder */
  status = scene_assign(scene, k, &v, where, "", err);
  yaml_source_release(&src);

done:
  if (extra) fy_parse_document_destroy(parser, extra);
  if (doc) fy_parse_document_destroy(parser, doc);
  quiet_parser_destroy(parser, diag);
  return status;
}
