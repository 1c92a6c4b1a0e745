#version 460
// Image-based lighting on: the environment behind the scene, over the sky pixels only
// (depth equal to the reverse-Z far clear), replacing the background colour. Drawn by the
// lighting subpass where the frame shows the lit image (passes/lighting, `sky`).
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "config.glsl"
#include "brdf.glsl"
#include "ibl.glsl"

layout(location = 0) out vec4 out_accum;

void main() {
    // A point on the pixel's ray (reverse-Z: depth 1 is the near plane).
    vec2 ndc = gl_FragCoord.xy * frame.viewport.zw * 2.0 - 1.0;
    vec4 p = frame.inv_proj * vec4(ndc, 1.0, 1.0);
    vec3 ray = normalize(p.xyz / p.w);
    out_accum = vec4(env_radiance(view_to_world(ray), 0.0) * frame.env_params.y, 1.0);
}
