#version 460
// variants: msaa per-sample
// Debug views of the G-buffer, decoded by the preset's own gbuffer_read(): replaces the
// accumulation (the resolve subpass then shows it without tonemapping).
layout(early_fragment_tests) in;
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#include "shadows.glsl"

layout(push_constant) uniform View {
    uint view; // mirrors render::DebugView
} dbg;
layout(location = 0) out vec4 out_accum;

#define VIEW_ALBEDO 1u
#define VIEW_NORMAL 2u
#define VIEW_SPECULAR 3u
#define VIEW_DEPTH 4u
#define VIEW_POSITION 5u
#define VIEW_AO 9u
#define VIEW_COMPLEX 11u
#define VIEW_SHADOW_CASCADES 12u
#define VIEW_SHADOW_ATLAS 13u

const vec3 CASCADE_TINTS[4] = vec3[4](vec3(1.0, 0.25, 0.2), vec3(0.3, 1.0, 0.3), vec3(0.3, 0.45, 1.0), vec3(1.0, 0.9, 0.2));

void main() {
    vec3 c = vec3(0.0);
    if (dbg.view == VIEW_SHADOW_ATLAS) {
        // The atlas fitted to the window (dark blue around it): its depth through the compare
        // sampler, the fraction of 16 reference depths each texel is at or beyond (white:
        // the far plane, darker: nearer casters).
        vec2 atlas = 1.0 / max(shadows.params.zw, vec2(1e-9));
        float scale = min(frame.viewport.x / atlas.x, frame.viewport.y / atlas.y);
        vec2 uv = gl_FragCoord.xy / (atlas * scale);
        if (shadows.params.z <= 0.0 || any(greaterThan(uv, vec2(1.0)))) {
            c = vec3(0.05, 0.05, 0.2);
        } else {
            float d = 0.0;
            for (int k = 1; k <= 16; ++k) {
                d += texture(shadow_atlas, vec3(uv, float(k) / 16.0));
            }
            c = vec3(d / 16.0);
        }
        out_accum = vec4(mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c)), 1.0);
        return;
    }
    Surface s = gbuffer_read(gbuffer_coord());
    if (dbg.view == VIEW_SHADOW_CASCADES) {
        // The sun's cascade holding the pixel (the one sun_shadow() starts from), tinted
        // over the grey-scale albedo; grey beyond the last cascade or without a sun shadow.
        float grey = 0.3 + 0.7 * dot(s.base_color, vec3(0.2126, 0.7152, 0.0722));
        vec3 tint = vec3(0.6);
        for (int i = 0; i < int(shadows.params.x); ++i) {
            if (-s.position.z < shadows.splits[i]) {
                tint = CASCADE_TINTS[i];
                break;
            }
        }
        c = tint * grey;
    } else if (dbg.view == VIEW_ALBEDO) {
        out_accum = vec4(s.base_color, 1.0); // colours: shown as colours (the output encodes sRGB)
        return;
    } else if (dbg.view == VIEW_SPECULAR) {
        out_accum = vec4(s.metallic, s.roughness, s.occlusion, 1.0); // linear values, shown as colours
        return;
    } else if (dbg.view == VIEW_NORMAL) {
        c = s.normal * 0.5 + 0.5;
    } else if (dbg.view == VIEW_DEPTH) {
        // Linear view distance: 0 white .. 30 units black.
        c = vec3(1.0 - clamp(-s.position.z / 30.0, 0.0, 1.0));
    } else if (dbg.view == VIEW_AO) {
        // The blurred SSAO term: white unoccluded.
        c = vec3(gbuffer_ao(gbuffer_coord()));
    } else if (dbg.view == VIEW_COMPLEX) {
        // MSAA complex pixels (lit per sample) red over the grey-scale albedo of the rest.
#ifdef PER_SAMPLE
        c = vec3(1.0, 0.15, 0.1);
#else
        c = vec3(0.15 + 0.35 * dot(s.base_color, vec3(0.2126, 0.7152, 0.0722)));
#endif
    } else if (dbg.view == VIEW_POSITION) {
        // View-space position: 0.05 per unit, the eye at 0.5.
        c = clamp(s.position * 0.05 + 0.5, 0.0, 1.0);
    }
    // Data, not colours: the resolve subpass shows debug views without tonemapping and the
    // output format sRGB-encodes, so store the linear value whose encoding is `c`: the
    // image's 8-bit values are then `c` itself.
    vec3 lin = mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
    out_accum = vec4(lin, 1.0);
}
