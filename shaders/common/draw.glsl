// Per-draw push constants of the geometry and forward passes (128 bytes, the guaranteed
// limit). Mirrors `render::DrawPush`.
#ifndef DRAW_GLSL
#define DRAW_GLSL
layout(push_constant) uniform Draw {
    mat4 model;
    vec4 albedo;    // rgb linear base colour, w: which maps the material has (MAP_* bits)
    vec4 material;  // x metallic, y perceptual roughness, z specular (F0 = 0.04 z), w occlusion strength
    vec4 params;    // x: opacity
    vec4 emissive;  // rgb linear emissive radiance (x strength)
} draw;
#endif
