#version 330 core
// Compositing: background gradient where nothing was drawn, and a screen-space ambient
// occlusion term from the depth buffer (a ring of samples compared in linear depth), which
// darkens the crevices between grains and the crater floor so depth reads.
in vec2 v_uv;

uniform sampler2D u_color;
uniform sampler2D u_depth;
uniform vec2 u_texel;           // 1 / size
uniform float u_near, u_far;
uniform float u_proj_scale;     // pixels per metre at 1 m: 0.5 * height * proj[1][1]
uniform float u_ao_radius;      // m
uniform float u_ao_strength;    // 0 disables
uniform vec3 u_sky_top, u_sky_bottom;
uniform int u_flip;             // 1: image rows are top-down (v_uv.y = 0 at the top)

layout(location = 0) out vec4 o_color;

float linear_depth(float z) {
  float ndc = 2.0 * z - 1.0;
  return 2.0 * u_near * u_far / (u_far + u_near - ndc * (u_far - u_near));
}

const int SAMPLES = 12;

void main() {
  float z = texture(u_depth, v_uv).r;
  float screen_y = u_flip != 0 ? 1.0 - v_uv.y : v_uv.y;
  vec4 scene = texture(u_color, v_uv);
  if (z >= 1.0) {
    // only blended things (outline, ghosts) here: colour over black with coverage in alpha
    vec3 sky = mix(u_sky_bottom, u_sky_top, screen_y);
    o_color = vec4(scene.rgb + (1.0 - scene.a) * sky, 1.0);
    return;
  }
  vec3 color = scene.rgb;
  if (u_ao_strength > 0.0) {
    float d = linear_depth(z);
    float radius_px = clamp(u_ao_radius * u_proj_scale / d, 2.0, 40.0);
    float occlusion = 0.0;
    // a fixed per-pixel rotation keeps the pattern deterministic and breaks up banding
    float rot = fract(sin(dot(floor(gl_FragCoord.xy), vec2(12.9898, 78.233))) * 43758.5453) * 6.2831853;
    for (int i = 0; i < SAMPLES; i++) {
      float a = rot + float(i) * 2.399963;      // golden angle
      float rr = radius_px * sqrt((float(i) + 0.5) / float(SAMPLES));
      vec2 offset = vec2(cos(a), sin(a)) * rr * u_texel;
      float sz = texture(u_depth, v_uv + offset).r;
      float sd = linear_depth(sz);
      float dz = d - sd;                         // > 0: the sample is in front
      float range = u_ao_radius * 2.0;
      occlusion += (dz > 0.02 * u_ao_radius && sz < 1.0) ? clamp(1.0 - (dz - range) / range, 0.0, 1.0) * min(dz / u_ao_radius, 1.0) : 0.0;
    }
    color *= 1.0 - u_ao_strength * occlusion / float(SAMPLES);
  }
  o_color = vec4(color, 1.0);
}
