#version 330 core
in vec3 v_normal;
in vec3 v_position;

uniform vec4 u_color;
uniform vec3 u_light;
uniform int u_lit;          // 0: flat colour (lines); 1: lit; 2: lit, and seen from inside flat
                            // and lighter: a cut solid shows its section
uniform float u_inside_push; // m: the inside is drawn this much nearer (mode 2), so grains
                            // resting in the dips of a pebble clump's surface do not show
                            // through its cut
uniform mat4 u_proj;

layout(location = 0) out vec4 o_color;

void main() {
  gl_FragDepth = gl_FragCoord.z;
  if (u_lit == 0) {
    o_color = u_color;
    return;
  }
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_position);
  if (dot(n, v) < 0.0) {
    if (u_lit == 2) {
      o_color = vec4(min(u_color.rgb * 1.6 + vec3(0.08), vec3(1.0)), u_color.a);
      vec3 nearer = v_position * max(0.0, 1.0 - u_inside_push / length(v_position));
      vec4 clip = u_proj * vec4(nearer, 1.0);
      gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);
      return;
    }
    n = -n;
  }
  float lambert = max(dot(n, u_light), 0.0);
  vec3 half_vector = normalize(u_light + v);
  float spec = pow(max(dot(n, half_vector), 0.0), 32.0) * 0.35;
  o_color = vec4(u_color.rgb * (0.35 + 0.7 * lambert) + vec3(spec), u_color.a);
}
