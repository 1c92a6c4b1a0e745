#version 460
// variants: msaa per-sample
// Debug views of the G-buffer, decoded by the preset's own gbuffer_read(): replaces the
// accumulation (the resolve subpass then shows it without tonemapping).
layout(early_fragment_tests) in;
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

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

void main() {
    Surface s = gbuffer_read(gbuffer_coord());
    vec3 c = vec3(0.0);
    if (dbg.view == VIEW_ALBEDO) {
        out_accum = vec4(s.albedo, 1.0); // colours: shown as colours (the output encodes sRGB)
        return;
    } else if (dbg.view == VIEW_SPECULAR) {
        out_accum = vec4(s.specular, 1.0);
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
        c = vec3(0.15 + 0.35 * dot(s.albedo, vec3(0.2126, 0.7152, 0.0722)));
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
