// Shadow maps (render::shadows): the atlas (set 0, binding 4, depth-compare sampler) and the
// per-tile matrices (binding 5), and the shadow term of a surface for the sun's cascades and
// for a spot light's tile. Shared by the lighting subpass, the forward reference and the
// translucent subpass, so deferred and forward shadows cannot drift apart.
#ifndef SHADOWS_GLSL
#define SHADOWS_GLSL
#include "config.glsl"

#define SHADOW_TILES 32 // MAX_TILES in render/shadows.rs

layout(set = 0, binding = 5, std140) uniform Shadows {
    mat4 from_view[SHADOW_TILES];  // view space -> tile light clip space
    mat4 from_world[SHADOW_TILES]; // world space -> tile light clip space (casters)
    vec4 rect[SHADOW_TILES];       // tile in atlas uv: offset xy, scale zw
    vec4 texel[SHADOW_TILES];      // x: texel world size (per unit distance if y = 1: perspective)
    vec4 splits;                   // view-space far distance of each cascade
    vec4 params;                   // x: sun cascades (0: none), y: blend band, zw: atlas texel in uv
} shadows;

#ifndef SHADOW_CASTER
#include "frame.glsl"
layout(set = 0, binding = 4) uniform sampler2DShadow shadow_atlas;

// Receiver normal offset, in texels of the map at the receiver, at grazing light (scaled by
// sin of the angle to the light), plus a constant part.
#define SHADOW_NORMAL_OFFSET 2.5
#define SHADOW_NORMAL_OFFSET_MIN 0.5

// Visibility (0 shadowed .. 1 lit) of view-space point p with unit normal n towards the
// light along unit l, from tile t: normal offset, then 3x3 taps one texel apart (each a 2x2
// bilinear comparison where the sampler filters, CFG_SHADOW_LINEAR).
float shadow_tile(int t, vec3 p, vec3 n, vec3 l) {
    float texel = shadows.texel[t].x;
    if (shadows.texel[t].y > 0.5) {
        texel *= max((shadows.from_view[t] * vec4(p, 1.0)).w, 0.0);
    }
    float cos_t = clamp(dot(n, l), 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    vec3 q = p + n * texel * (SHADOW_NORMAL_OFFSET * sin_t + SHADOW_NORMAL_OFFSET_MIN);
    vec4 c = shadows.from_view[t] * vec4(q, 1.0);
    if (c.w <= 0.0) {
        return 1.0;
    }
    vec3 ndc = c.xyz / c.w;
    if (ndc.z >= 1.0) {
        return 1.0; // beyond the map's far plane
    }
    // Keep the kernel inside the tile (2 texels from its edges).
    vec2 inset = 2.0 * shadows.params.zw / shadows.rect[t].zw;
    vec2 uv = clamp(ndc.xy * 0.5 + 0.5, inset, 1.0 - inset);
    vec2 atlas = shadows.rect[t].xy + uv * shadows.rect[t].zw;
    // The 3x3 taps one texel apart read the 4x4 texels from `base - 1` to `base + 2`, four
    // 2x2 gathered comparisons: 16 texel reads in 4 sampler calls instead of 9 calls (36
    // reads with LINEAR). Summed, the taps weigh columns and rows (1 - f, 1, 1, f): with LINEAR
    // `base` is the first texel of the centre tap's 2x2 and f its bilinear fraction; with
    // NEAREST `base` is the centre tap's texel and f = 0. The same filter as nine `texture`
    // calls. Gather order: (i0, j1), (i1, j1), (i1, j0), (i0, j0).
    vec2 size = vec2(textureSize(shadow_atlas, 0));
    vec2 tc = atlas * size - (CFG_SHADOW_LINEAR ? 0.5 : 0.0);
    vec2 base = floor(tc);
    vec2 f = CFG_SHADOW_LINEAR ? tc - base : vec2(0.0);
    // Each gather at the corner between its four texels.
    vec4 g00 = textureGather(shadow_atlas, base / size, ndc.z);                      // cols -1, 0; rows -1, 0
    vec4 g10 = textureGather(shadow_atlas, (base + vec2(2.0, 0.0)) / size, ndc.z);   // cols 1, 2; rows -1, 0
    vec4 g01 = textureGather(shadow_atlas, (base + vec2(0.0, 2.0)) / size, ndc.z);   // cols -1, 0; rows 1, 2
    vec4 g11 = textureGather(shadow_atlas, (base + vec2(2.0, 2.0)) / size, ndc.z);   // cols 1, 2; rows 1, 2
    vec2 w0 = 1.0 - f; // the weight of column and row -1
    float row_m1 = w0.x * g00.w + g00.z + g10.w + f.x * g10.z;
    float row_0 = w0.x * g00.x + g00.y + g10.x + f.x * g10.y;
    float row_1 = w0.x * g01.w + g01.z + g11.w + f.x * g11.z;
    float row_2 = w0.x * g01.x + g01.y + g11.x + f.x * g11.y;
    return (w0.y * row_m1 + row_0 + row_1 + f.y * row_2) / 9.0;
}

// The sun's visibility at view-space p (normal n, unit direction to the sun l): the cascade
// whose depth range holds p, blended into the next over the last band of its range.
float sun_shadow(vec3 p, vec3 n, vec3 l) {
    // No cascades in the configuration: the function folds to a constant (the loop's bound
    // alone would not, being the smaller of it and the uniform).
    if (CFG_SUN_CASCADES == 0) {
        return 1.0;
    }
    int count = min(CFG_SUN_CASCADES, int(shadows.params.x));
    float z = -p.z;
    // The cascade first, then its taps: a loop that sampled inside would run every cascade's
    // taps up to the farthest one any lane of the SIMD row needs (lavapipe masks, it does not
    // branch), the blend's as well.
    int i = 0;
    while (i < count && !(z < shadows.splits[i])) {
        ++i;
    }
    if (i == count) {
        return 1.0; // beyond the last cascade
    }
    float far = shadows.splits[i];
    float v = shadow_tile(i, p, n, l);
    float near = i == 0 ? 0.0 : shadows.splits[i - 1];
    float band = shadows.params.y * (far - near);
    float f = (far - z) / max(band, 1e-6);
    if (f < 1.0 && i + 1 < count) {
        v = mix(shadow_tile(i + 1, p, n, l), v, f);
    }
    return v;
}

// A point light's visibility: `d` the view-space vector from the light to p; the face of
// its major axis (world space, tile order +X -X +Y -Y +Z -Z) after the light's first tile.
float point_shadow(float tile, vec3 d, vec3 p, vec3 n, vec3 l) {
    if (!CFG_POINT_SHADOWS || tile < 0.0) {
        return 1.0;
    }
    vec3 w = transpose(mat3(frame.view)) * d;
    vec3 a = abs(w);
    int face = a.x >= a.y && a.x >= a.z ? (w.x > 0.0 ? 0 : 1)
             : a.y >= a.z               ? (w.y > 0.0 ? 2 : 3)
                                        : (w.z > 0.0 ? 4 : 5);
    return shadow_tile(int(tile + 0.5) + face, p, n, l);
}

// A spot light's visibility (tile < 0: it casts no shadow).
float spot_shadow(float tile, vec3 p, vec3 n, vec3 l) {
    if (!CFG_SPOT_SHADOWS || tile < 0.0) {
        return 1.0;
    }
    return shadow_tile(int(tile + 0.5), p, n, l);
}
#endif
#endif
