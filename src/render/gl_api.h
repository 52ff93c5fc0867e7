/* The GL entry points the renderer uses, resolved at run time through the active backend
 * (OSMesaGetProcAddress or eglGetProcAddress) into a table. Two backends in one binary cannot
 * both own the gl* symbols (libOSMesa exports its own; EGL's go through glvnd's libOpenGL),
 * so nothing here calls a gl* symbol directly: the
 * renderer calls gl->Clear(...), and libGL/libOpenGL are never linked. */
#ifndef CRATER_RENDER_GL_API_H
#define CRATER_RENDER_GL_API_H

#include <GL/glcorearb.h>

#define CRATER_GL_FUNCTIONS(X)                                          \
  X(PFNGLGETSTRINGPROC, GetString)                                      \
  X(PFNGLGETERRORPROC, GetError)                                        \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                  \
  X(PFNGLVIEWPORTPROC, Viewport)                                        \
  X(PFNGLCLEARCOLORPROC, ClearColor)                                    \
  X(PFNGLCLEARDEPTHPROC, ClearDepth)                                    \
  X(PFNGLCLEARPROC, Clear)                                              \
  X(PFNGLENABLEPROC, Enable)                                            \
  X(PFNGLDISABLEPROC, Disable)                                          \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                      \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                      \
  X(PFNGLBLENDFUNCPROC, BlendFunc)                                      \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)                      \
  X(PFNGLLINEWIDTHPROC, LineWidth)                                      \
  X(PFNGLFINISHPROC, Finish)                                            \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                                  \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                    \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                                    \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                  \
  X(PFNGLGENTEXTURESPROC, GenTextures)                                  \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                            \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                                  \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                              \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                    \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                              \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                          \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                    \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                          \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)            \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                    \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                              \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                    \
  X(PFNGLBUFFERDATAPROC, BufferData)                                    \
  X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                              \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                          \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                    \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                          \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)          \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                  \
  X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)                  \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                    \
  X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)                  \
  X(PFNGLCREATESHADERPROC, CreateShader)                                \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                                \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                              \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                  \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                        \
  X(PFNGLDELETESHADERPROC, DeleteShader)                                \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                              \
  X(PFNGLATTACHSHADERPROC, AttachShader)                                \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                  \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                      \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                              \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                    \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                    \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                      \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                      \
  X(PFNGLUNIFORM2FPROC, Uniform2f)                                      \
  X(PFNGLUNIFORM3FPROC, Uniform3f)                                      \
  X(PFNGLUNIFORM4FPROC, Uniform4f)                                      \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                        \
  X(PFNGLGENQUERIESPROC, GenQueries)                                    \
  X(PFNGLDELETEQUERIESPROC, DeleteQueries)                              \
  X(PFNGLBEGINQUERYPROC, BeginQuery)                                    \
  X(PFNGLENDQUERYPROC, EndQuery)                                        \
  X(PFNGLGETQUERYOBJECTUI64VPROC, GetQueryObjectui64v)

typedef struct crater_gl {
#define CRATER_GL_MEMBER(type, name) type name;
  CRATER_GL_FUNCTIONS(CRATER_GL_MEMBER)
#undef CRATER_GL_MEMBER
} crater_gl;

#endif
