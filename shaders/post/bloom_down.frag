#version 460
// variants: msaa
// One bloom downsample. Level 1 reads the HDR accumulation texel by texel and keeps only
// the part of each texel's luminance above the threshold (per texel, so a single bright
// pixel keeps exactly its excess energy); deeper levels filter the level above. With MSAA
// level 1 reads the multisampled accumulation: the bright pass per sample, averaged.
#include "frame.glsl"
#include "bloom.glsl"
#ifdef MSAA
layout(set = 1, binding = 0) uniform sampler2DMS src;
#else
layout(set = 1, binding = 0) uniform sampler2D src;
#endif
layout(push_constant) uniform Down {
    vec2 src_texel;  // 1 / source size
    float threshold; // level 1: luminance kept above this
    uint first;      // 1: level 1 (bright pass)
    vec2 src_region; // the source texels this frame's scene filled (render scale)
} down;
layout(location = 0) out vec4 out_color;

vec3 bright_part(vec3 c) {
    c = max(c, vec3(0.0));
    float l = bloom_luminance(c);
    return l > down.threshold ? c * ((l - down.threshold) / l) : vec3(0.0);
}

vec3 bright(ivec2 px) {
#ifdef MSAA
    ivec2 p = clamp(px, ivec2(0), ivec2(down.src_region) - 1);
    int n = int(frame.msaa.x);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < n; ++i) {
        sum += bright_part(texelFetch(src, p, i).rgb);
    }
    return sum / float(n);
#else
    return bright_part(texelFetch(src, clamp(px, ivec2(0), ivec2(down.src_region) - 1), 0).rgb);
#endif
}


void main() {
    vec2 uv = gl_FragCoord.xy * 2.0 * down.src_texel;
    if (down.first == 1u) {
        // bloom_down() with the bright pass applied before filtering: its five 2x2 averages
        // cover the 4x4 texels around the destination, the inner 2x2 with weight 5/32 each
        // and the outer ring with 1/32 each.
        ivec2 tl = ivec2(gl_FragCoord.xy) * 2 - 1;
        vec3 inner = vec3(0.0);
        vec3 ring = vec3(0.0);
        for (int y = 0; y < 4; ++y) {
            for (int x = 0; x < 4; ++x) {
                vec3 b = bright(tl + ivec2(x, y));
                if (x == 1 || x == 2) {
                    if (y == 1 || y == 2) {
                        inner += b;
                        continue;
                    }
                }
                ring += b;
            }
        }
        out_color = vec4((inner * 5.0 + ring) / 32.0, 1.0);
    } else {
#ifdef MSAA
        out_color = vec4(0.0); // level 1 only reads the multisampled accumulation
#else
        out_color = vec4(bloom_down(src, uv, down.src_texel, (down.src_region - LAST_TEXEL_INSET) * down.src_texel), 1.0);
#endif
    }
}
