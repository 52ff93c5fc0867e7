#define _POSIX_C_SOURCE 200809L
/* Writing scenes back out: the fully resolved YAML (`crater check`, a run's scene.yaml) and
 * the Markdown key reference of docs/scene-keys.md. Both walk the descriptor table, so a new key
 * in keys.h appears in both without touching this file.
 *
 * Numbers go through crater_fmt_double, the shortest text that reads back to the same
 * double, so loading the output gives a scene equal to the one written. */
#include <inttypes.h>
#include <stddef.h>
#include <string.h>

#include "scene/scene_private.h"

/* 1 when text would read back as the same string without quotes: no YAML indicators, and
 * nothing that a YAML reader (or our number/bool parser) would take for another type. */
static int plain_is_safe(const char *text) {
  double ignored;
  static const char *const special[] = {"true", "false", "null", "yes", "no", "on", "off", "y", "n"};
  if (!text[0]) return 0;
  if (!((text[0] >= 'A' && text[0] <= 'Z') || (text[0] >= 'a' && text[0] <= 'z') ||
        text[0] == '/' || text[0] == '_' || text[0] == '.'))
    return 0;
  for (const char *c = text; *c; c++) {
    int ok = (*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') ||
             *c == '/' || *c == '_' || *c == '.' || *c == '-' || *c == '+';
    if (!ok) return 0;
  }
  for (size_t i = 0; i < sizeof special / sizeof special[0]; i++) {
    size_t n = strlen(special[i]);
    if (strlen(text) != n) continue;
    size_t j = 0;
    while (j < n && (text[j] | 0x20) == special[i][j]) j++;
    if (j == n) return 0;
  }
  if (scene_parse_number(text, strlen(text), &ignored) == 0) return 0;
  if (text[0] == '.' && (text[1] | 0x20) == 'i') return 0; /* .inf */
  if (text[0] == '.' && (text[1] | 0x20) == 'n') return 0; /* .nan */
  return 1;
}

static void quote_text(const char *text, char *out, size_t n) {
  size_t j = 0;
  if (plain_is_safe(text)) {
    snprintf(out, n, "%s", text);
    return;
  }
  if (n < 3) return;
  out[j++] = '"';
  for (const unsigned char *c = (const unsigned char *)text; *c && j + 6 < n; c++) {
    switch (*c) {
      case '"': out[j++] = '\\'; out[j++] = '"'; break;
      case '\\': out[j++] = '\\'; out[j++] = '\\'; break;
      case '\n': out[j++] = '\\'; out[j++] = 'n'; break;
      case '\t': out[j++] = '\\'; out[j++] = 't'; break;
      case '\r': out[j++] = '\\'; out[j++] = 'r'; break;
      default:
        if (*c < 0x20 || *c == 0x7f) j += (size_t)snprintf(out + j, n - j, "\\x%02x", *c);
        else out[j++] = (char)*c;
    }
  }
  out[j++] = '"';
  out[j] = 0;
}

void scene_format_value(const crater_scene *scene, const scene_key *k, char *out, size_t n) {
  const char *field = (const char *)scene + k->offset;
  switch (k->type) {
    case KEY_REAL: {
      double x;
      char buf[32];
      memcpy(&x, field, sizeof x);
      snprintf(out, n, "%s", crater_fmt_double(buf, x));
      break;
    }
    case KEY_INT: {
      int64_t x;
      memcpy(&x, field, sizeof x);
      snprintf(out, n, "%" PRId64, x);
      break;
    }
    case KEY_BOOL: {
      int x;
      memcpy(&x, field, sizeof x);
      snprintf(out, n, "%s", x ? "true" : "false");
      break;
    }
    case KEY_ENUM: {
      int x;
      memcpy(&x, field, sizeof x);
      snprintf(out, n, "%s", (x >= 0 && x < k->choice_count) ? k->choices[x] : "?");
      break;
    }
    case KEY_TEXT:
    case KEY_PATH: quote_text(field, out, n); break;
  }
}

/* Writes the keys below prefix (length prefix_len, "" at the top) at one indentation,
 * opening each sub-section once, at its first key in table order. */
static void write_level(const crater_scene *scene, FILE *out, const char *prefix,
                        size_t prefix_len, int indent) {
  for (int i = 0; i < scene_key_count; i++) {
    const char *path = scene_keys[i].path;
    if (strncmp(path, prefix, prefix_len) != 0) continue;
    const char *rest = path + prefix_len;
    const char *dot = strchr(rest, '.');
    if (!dot) {
      char value[4 * CRATER_TEXT_MAX + 64]; /* room for every byte escaped as \xNN */
      scene_format_value(scene, &scene_keys[i], value, sizeof value);
      int used = fprintf(out, "%*s%s: %s", indent, "", rest, value);
      /* the unit and meaning beside each value, aligned when the value is short */
      int pad = used < 40 ? 40 - used : 1;
      fprintf(out, "%*s# %s%s%s\n", pad, "", scene_keys[i].unit,
              scene_keys[i].unit[0] ? ": " : "", scene_keys[i].doc);
      continue;
    }
    /* a sub-section: open it only at its first key */
    size_t sub_len = (size_t)(dot - path) + 1; /* prefix + "name." */
    int first = 1;
    for (int j = 0; j < i && first; j++)
      if (!strncmp(scene_keys[j].path, path, sub_len)) first = 0;
    if (!first) continue;
    fprintf(out, "%*s%.*s:\n", indent, "", (int)(dot - rest), rest);
    write_level(scene, out, path, sub_len, indent + 2);
  }
}

int crater_scene_write_yaml(const crater_scene *scene, FILE *out) {
  fprintf(out, "# crater scene, fully resolved: every key with its value (SI units).\n");
  fprintf(out, "# Loading this file gives the same scene; `crater check --keys` lists the keys.\n");
  if (scene->source_path[0]) {
    fprintf(out, "# from: ");
    for (const char *c = scene->source_path; *c; c++) fputc(*c == '\n' ? ' ' : *c, out);
    fputc('\n', out);
  }
  write_level(scene, out, "", 0, 0);
  return ferror(out) ? -1 : 0;
}

/* Markdown table cells must not contain a bare '|'. */
static void markdown_cell(FILE *out, const char *text) {
  for (const char *c = text; *c; c++) {
    if (*c == '|') fputc('\\', out);
    fputc(*c, out);
  }
}

void crater_scene_write_markdown(FILE *out) {
  crater_scene defaults;
  crater_scene_defaults(&defaults);
  fprintf(out, "| key | default | unit | range | meaning |\n");
  fprintf(out, "| --- | --- | --- | --- | --- |\n");
  for (int i = 0; i < scene_key_count; i++) {
    const scene_key *k = &scene_keys[i];
    char value[CRATER_TEXT_MAX + 64], range[512] = "";
    char lo[32], hi[32];
    scene_format_value(&defaults, k, value, sizeof value);
    switch (k->type) {
      case KEY_REAL:
        snprintf(range, sizeof range, "[%s, %s]", crater_fmt_double(lo, k->min),
                 crater_fmt_double(hi, k->max));
        break;
      case KEY_INT:
        snprintf(range, sizeof range, "[%.0f, %.0f]", k->min, k->max);
        break;
      case KEY_BOOL: snprintf(range, sizeof range, "true, false"); break;
      case KEY_ENUM:
        for (int c = 0; c < k->choice_count; c++) {
          size_t used = strlen(range);
          snprintf(range + used, sizeof range - used, "%s%s", c ? ", " : "", k->choices[c]);
        }
        break;
      case KEY_TEXT:
        /* the name's default depends on the file, so the table says where it comes from */
        if (k->offset == offsetof(crater_scene, name)) snprintf(value, sizeof value, "file stem");
        break;
      case KEY_PATH: snprintf(value, sizeof value, "none"); break;
    }
    fprintf(out, "| `%s` | ", k->path);
    markdown_cell(out, value);
    fprintf(out, " | ");
    markdown_cell(out, k->unit);
    fprintf(out, " | ");
    markdown_cell(out, range);
    fprintf(out, " | ");
    markdown_cell(out, k->doc);
    fprintf(out, " |\n");
  }
}

char *crater_scene_yaml_text(const crater_scene *scene) {
  char *text = NULL;
  size_t len = 0;
  FILE *mem = open_memstream(&text, &len);
  crater_scene_write_yaml(scene, mem);
  fclose(mem);
  return text;
}
