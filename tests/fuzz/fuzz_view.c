/* libFuzzer target: the viewer's request parsing. The input is a query string: it is
 * unescaped and split into key=value pairs as libmicrohttpd does, then checked against the
 * parameters of /api/frame (the route with the most of them) and parsed as a view.
 * server.c is included so that its static parsers are reached without an HTTP server. */
#include "../../src/view/server.c"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  enum { MAX = 4096 };
  if (size >= MAX) return 0;
  char text[MAX];
  memcpy(text, data, size);
  text[size] = 0;
  params p;
  memset(&p, 0, sizeof p);
  /* the pairs point into text, split in place; each key and value is unescaped on its own */
  for (char *pair = text; pair && *pair;) {
    char *amp = strchr(pair, '&');
    if (amp) *amp = 0;
    char *eq = strchr(pair, '=');
    if (eq) *eq = 0;
    unescape(NULL, NULL, pair);
    if (eq) unescape(NULL, NULL, eq + 1);
    if (collect(&p, MHD_GET_ARGUMENT_KIND, pair, eq ? eq + 1 : NULL) != MHD_YES) break;
    pair = amp ? amp + 1 : NULL;
  }
  viewer_request req;
  if (check_keys(&p, FRAME_KEYS) == 0) parse_view(&p, &req);
  quote(text, (char[64]){0}, 64);
  return 0;
}
