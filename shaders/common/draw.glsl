// Per-draw push constants of the geometry and forward passes. Mirrors `render::DrawPush`.
#ifndef DRAW_GLSL
#define DRAW_GLSL
layout(push_constant) uniform Draw {
    mat4 model;
    vec4 albedo;    // rgb linear albedo
    vec4 specular;  // rgb specular colour x intensity, a: shininess
    vec4 params;    // x: opacity
} draw;
#endif
