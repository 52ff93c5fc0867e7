#version 330 core
#extension GL_ARB_conservative_depth : enable
// Exact ray-sphere hit, depth written per fragment so intersecting spheres cut each other
// correctly. Lit with Lambert + a hemispheric ambient + a little Blinn specular, and darkened
// toward the silhouette (a rim) so packed spheres of one colour stay apart.
in vec3 v_ray;
flat in vec3 v_center;
flat in float v_radius;
flat in vec4 v_color;

uniform mat4 u_proj;
uniform vec3 u_light;       // view-space direction to the light (unit)
uniform int u_ghost;        // 1: faint, lighter shading for show = fragments

layout(location = 0) out vec4 o_color;
#ifdef GL_ARB_conservative_depth
// the quad lies in front of the sphere, so the written depth is never nearer than the quad's
layout(depth_greater) out float gl_FragDepth;
#endif

void main() {
  vec3 d = normalize(v_ray);
  float b = dot(d, v_center);
  vec3 closest = v_center - b * d;
  float h = v_radius * v_radius - dot(closest, closest);
  if (h < 0.0) discard;
  float t = b - sqrt(h);
  vec3 p = d * t;
  vec3 n = (p - v_center) / v_radius;
  vec4 clip = u_proj * vec4(p, 1.0);
  gl_FragDepth = clamp(0.5 * (clip.z / clip.w) + 0.5, 0.0, 1.0);

  vec3 v = -d;
  float lambert = max(dot(n, u_light), 0.0);
  float ambient = 0.30 + 0.12 * n.y;
  vec3 half_vector = normalize(u_light + v);
  float spec = pow(max(dot(n, half_vector), 0.0), 48.0) * 0.22;
  float facing = max(dot(n, v), 0.0);
  float rim = 1.0 - 0.35 * pow(1.0 - facing, 2.0);
  vec3 base = v_color.rgb;
  vec3 color;
  if (u_ghost != 0) {
    color = base * (0.75 + 0.35 * lambert);
  } else {
    color = base * (ambient + 0.78 * lambert) * rim + vec3(spec);
  }
  o_color = vec4(color, v_color.a);
}
