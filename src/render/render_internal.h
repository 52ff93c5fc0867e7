/* Pieces shared between the renderer's files (not part of the public API). */
#ifndef CRATER_RENDER_INTERNAL_H
#define CRATER_RENDER_INTERNAL_H

#include "render/context.h"
#include "render/gl_api.h"
#include "render/render.h"

/* Draws the text panel and the colour bar or legend of a list onto a top-down BGRA frame. */
int crater_render_overlay(const crater_draw_list *list, crater_image *frame, crater_error *err);

/* Resolves every entry point of gl_api.h; names the first missing one on failure. */
int crater_gl_load(const crater_gl_context *ctx, crater_gl *gl, crater_error *err);

#endif
