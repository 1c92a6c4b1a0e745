// Bloom filters (every tap is bilinear and the weights sum to 1, so both filters keep the
// image's mean: a level's texel sum times its area equals the
// energy of the level above).
#ifndef BLOOM_GLSL
#define BLOOM_GLSL
#include "config.glsl"
// `uv`, clamped to `hi` where the scene may fill only part of the image (CFG_SCALED).
#define SCENE_CLAMP(uv, hi) (CFG_SCALED ? min(uv, hi) : (uv))
// Downsample at uv (destination texel centre) from a source of texel size `t`:
// the centre 2x2 average (weight 1/2) and the four diagonal 2x2 averages (1/8 each). Every
// tap stays at or before `hi`, the last texel centre the scene filled (render scale).
vec3 bloom_down(sampler2D src, vec2 uv, vec2 t, vec2 hi) {
    vec3 c = textureLod(src, SCENE_CLAMP(uv, hi), 0.0).rgb * 4.0;
    c += textureLod(src, SCENE_CLAMP(uv + vec2(-t.x, -t.y), hi), 0.0).rgb;
    c += textureLod(src, SCENE_CLAMP(uv + vec2(t.x, -t.y), hi), 0.0).rgb;
    c += textureLod(src, SCENE_CLAMP(uv + vec2(-t.x, t.y), hi), 0.0).rgb;
    c += textureLod(src, SCENE_CLAMP(uv + vec2(t.x, t.y), hi), 0.0).rgb;
    return c / 8.0;
}
// Upsample at uv from a source of texel size `t`: four bilinear taps half a texel off on
// each diagonal. At a texel centre that is exactly the 3x3 tent (1 2 1 / 2 4 2 / 1 2 1, /16);
// each tap keeps the sum, so the filter does too. Four fetches instead of nine. Taps clamp
// to `hi` as in bloom_down.
vec3 bloom_up(sampler2D src, vec2 uv, vec2 t, vec2 hi) {
    vec2 h = 0.5 * t;
    vec3 c = textureLod(src, SCENE_CLAMP(uv + vec2(-h.x, -h.y), hi), 0.0).rgb
             + textureLod(src, SCENE_CLAMP(uv + vec2(h.x, -h.y), hi), 0.0).rgb
             + textureLod(src, SCENE_CLAMP(uv + vec2(-h.x, h.y), hi), 0.0).rgb
             + textureLod(src, SCENE_CLAMP(uv + vec2(h.x, h.y), hi), 0.0).rgb;
    return c * 0.25;
}
float bloom_luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
#endif
