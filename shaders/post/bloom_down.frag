#version 460
// One bloom downsample. Level 1 reads the HDR accumulation texel by texel and keeps only
// the part of each texel's luminance above the threshold (per texel, so a single bright
// pixel keeps exactly its excess energy); deeper levels filter the level above.
#include "bloom.glsl"
layout(set = 1, binding = 0) uniform sampler2D src;
layout(push_constant) uniform Down {
    vec2 src_texel;  // 1 / source size
    float threshold; // level 1: luminance kept above this
    uint first;      // 1: level 1 (bright pass)
} down;
layout(location = 0) out vec4 out_color;

vec3 bright(ivec2 px) {
    ivec2 size = textureSize(src, 0);
    vec3 c = max(texelFetch(src, clamp(px, ivec2(0), size - 1), 0).rgb, vec3(0.0));
    float l = bloom_luminance(c);
    return l > down.threshold ? c * ((l - down.threshold) / l) : vec3(0.0);
}

// The 2x2 average of bright texels with top-left corner `px`.
vec3 box(ivec2 px) {
    return 0.25 * (bright(px) + bright(px + ivec2(1, 0)) + bright(px + ivec2(0, 1)) + bright(px + ivec2(1, 1)));
}

void main() {
    vec2 uv = gl_FragCoord.xy * 2.0 * down.src_texel;
    if (down.first == 1u) {
        // bloom_down() with the bright pass applied before filtering.
        ivec2 tl = ivec2(gl_FragCoord.xy) * 2;
        vec3 c = box(tl) * 4.0 + box(tl + ivec2(-1, -1)) + box(tl + ivec2(1, -1)) + box(tl + ivec2(-1, 1))
                 + box(tl + ivec2(1, 1));
        out_color = vec4(c / 8.0, 1.0);
    } else {
        out_color = vec4(bloom_down(src, uv, down.src_texel), 1.0);
    }
}
