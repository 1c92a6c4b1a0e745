// Ambient (image-based) light plus the first directional light (the sun, with its shadow),
// times the SSAO term: the base every lighting method starts from. Needs frame.glsl,
// shadows.glsl and gbuffer.glsl (with GBUFFER_READ).
#ifndef BASE_LIGHT_GLSL
#define BASE_LIGHT_GLSL
#include "ibl.glsl"
vec3 base_light(Surface s, vec2 frag_coord) {
    vec3 c = ambient_light(s);
    if (frame.sun_color.w > 0.0) {
        vec3 l = normalize(frame.sun_dir.xyz);
        c += surface_light(s, l, frame.sun_color.rgb) * sun_shadow(s.position, s.normal, l);
    }
    // Ambient occlusion darkens the ambient and directional terms (1 with SSAO off).
    return c * gbuffer_ao(frag_coord);
}
#endif
