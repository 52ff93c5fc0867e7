#version 330 core
// Meshes (hammer, platen) and lines (container outline), in world space.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec4 u_clip_plane;  // world plane; dot(p, xyz) + w < 0 is clipped away (when enabled)

out vec3 v_normal;          // view space
out vec3 v_position;        // view space

void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  gl_ClipDistance[0] = dot(world.xyz, u_clip_plane.xyz) + u_clip_plane.w;
  vec4 view = u_view * world;
  v_position = view.xyz;
  v_normal = mat3(u_view) * mat3(u_model) * a_normal;
  gl_Position = u_proj * view;
}
