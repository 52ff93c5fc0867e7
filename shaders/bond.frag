#version 330 core
// Force-chain links: lit as the meshes are (mesh.frag), with a colour per instance.
in vec3 v_normal;
in vec3 v_position;
in vec4 v_color;

uniform vec3 u_light;

layout(location = 0) out vec4 o_color;

void main() {
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_position);
  if (dot(n, v) < 0.0) n = -n;
  float lambert = max(dot(n, u_light), 0.0);
  vec3 half_vector = normalize(u_light + v);
  float spec = pow(max(dot(n, half_vector), 0.0), 32.0) * 0.25;
  o_color = vec4(v_color.rgb * (0.45 + 0.6 * lambert) + vec3(spec), 1.0);
}
