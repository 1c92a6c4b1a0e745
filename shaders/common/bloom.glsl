// Bloom filters (dual filter: every tap is a bilinear 2x2 average, weights sum to 1, so
// both filters keep the image's mean: a level's texel sum times its area equals the
// energy of the level above).
#ifndef BLOOM_GLSL
#define BLOOM_GLSL
// Downsample at uv (destination texel centre) from a source of texel size `t`:
// the centre 2x2 average (weight 1/2) and the four diagonal 2x2 averages (1/8 each).
vec3 bloom_down(sampler2D src, vec2 uv, vec2 t) {
    vec3 c = textureLod(src, uv, 0.0).rgb * 4.0;
    c += textureLod(src, uv + vec2(-t.x, -t.y), 0.0).rgb;
    c += textureLod(src, uv + vec2(t.x, -t.y), 0.0).rgb;
    c += textureLod(src, uv + vec2(-t.x, t.y), 0.0).rgb;
    c += textureLod(src, uv + vec2(t.x, t.y), 0.0).rgb;
    return c / 8.0;
}
// Upsample at uv from a source of texel size `t`: a tent over 8 bilinear taps.
vec3 bloom_up(sampler2D src, vec2 uv, vec2 t) {
    vec3 c = textureLod(src, uv + vec2(-2.0 * t.x, 0.0), 0.0).rgb;
    c += textureLod(src, uv + vec2(2.0 * t.x, 0.0), 0.0).rgb;
    c += textureLod(src, uv + vec2(0.0, -2.0 * t.y), 0.0).rgb;
    c += textureLod(src, uv + vec2(0.0, 2.0 * t.y), 0.0).rgb;
    c += textureLod(src, uv + vec2(-t.x, -t.y), 0.0).rgb * 2.0;
    c += textureLod(src, uv + vec2(t.x, -t.y), 0.0).rgb * 2.0;
    c += textureLod(src, uv + vec2(-t.x, t.y), 0.0).rgb * 2.0;
    c += textureLod(src, uv + vec2(t.x, t.y), 0.0).rgb * 2.0;
    return c / 12.0;
}
float bloom_luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
#endif
