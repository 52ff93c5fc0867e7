#version 330 core
// Force-chain links: a unit cylinder side (x, y on the unit circle, z in [0, 1]) stretched per
// instance from a_start to a_end with radius a_start_radius.w, in world space.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_start_radius;
layout(location = 3) in vec3 a_end;
layout(location = 4) in vec4 a_color;

uniform mat4 u_view;
uniform mat4 u_proj;

out vec3 v_normal;          // view space
out vec3 v_position;        // view space
out vec4 v_color;

void main() {
  vec3 p0 = a_start_radius.xyz;
  vec3 axis = a_end - p0;
  float len = length(axis);
  vec3 z = len > 0.0 ? axis / len : vec3(0.0, 0.0, 1.0);
  // any unit vector across the axis, then a right-handed frame
  vec3 helper = abs(z.z) < 0.9 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
  vec3 x = normalize(cross(helper, z));
  vec3 y = cross(z, x);
  vec3 world = p0 + axis * a_position.z + a_start_radius.w * (x * a_position.x + y * a_position.y);
  vec4 view = u_view * vec4(world, 1.0);
  v_position = view.xyz;
  v_normal = mat3(u_view) * (x * a_normal.x + y * a_normal.y);
  v_color = a_color;
  gl_Position = u_proj * view;
}
