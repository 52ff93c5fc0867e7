#version 330 core
// Ray-cast sphere impostor: one instanced quad per sphere, placed perpendicular to the ray
// from the eye to the centre, just in front of the sphere, and sized so that it covers the
// sphere's silhouette cone exactly (perspective included). sphere.frag does the ray test.
layout(location = 0) in vec4 a_sphere;  // world centre xyz, radius
layout(location = 1) in vec4 a_color;   // sRGB, alpha

uniform mat4 u_view;
uniform mat4 u_proj;

out vec3 v_ray;                 // view-space point on the quad (the ray direction)
flat out vec3 v_center;         // view-space centre
flat out float v_radius;
flat out vec4 v_color;

void main() {
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  vec3 c = (u_view * vec4(a_sphere.xyz, 1.0)).xyz;
  float r = a_sphere.w;
  float dist = length(c);
  vec3 axis = c / dist;
  vec3 side = normalize(abs(axis.y) < 0.99 ? cross(axis, vec3(0.0, 1.0, 0.0)) : cross(axis, vec3(1.0, 0.0, 0.0)));
  vec3 upv = cross(side, axis);
  // plane at distance (dist - r) along the axis; the cone's half-angle has sin = r / dist
  float front = max(dist - r, 1e-4);
  float half_size = front * r / sqrt(max(dist * dist - r * r, 1e-12));
  vec3 p = axis * front + (side * corner.x + upv * corner.y) * half_size;
  v_ray = p;
  v_center = c;
  v_radius = r;
  v_color = a_color;
  gl_Position = u_proj * vec4(p, 1.0);
}
