#version 460
// variants: msaa motion
// The `#msaa` variant (`--msaa-shading list`) also writes each sample's depth as a colour
// after the targets, which the subpass resolves to the mean depth the lighting reads. The
// `+motion` variant (TAA) writes the screen-space motion there instead: this frame's UV
// minus the last frame's, both unjittered.
#include "frame.glsl"
#include "material.glsl"
#define GBUFFER_WRITE
#include "gbuffer.glsl"

#ifndef GBUFFER_POSITION_FROM_DEPTH
layout(location = 0) in vec3 v_position;
#endif
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;
#ifdef MSAA
layout(location = GBUFFER_TARGETS) out float sample_depth;
#endif
#ifdef MOTION
#include "geometry_variant.glsl"
layout(location = 4) in vec4 v_clip;
layout(location = 5) in vec4 v_prev_clip;
layout(location = GBUFFER_TARGETS) out vec2 motion;
#endif

void main() {
    MaterialSample m = sample_material(v_uv);
    GeometrySample g;
#ifdef GBUFFER_POSITION_FROM_DEPTH
    g.position = vec3(0.0); // rebuilt from depth by the lighting pass
#else
    g.position = v_position;
#endif
    tangent_frame(v_normal, v_tangent, g.normal, g.tangent, g.bitangent);
    g.normal_map = m.normal_ts;
    g.base_color = m.base_color;
    g.metallic = m.metallic;
    g.roughness = m.roughness;
    g.occlusion = m.occlusion;
    g.specular = m.specular;
    gbuffer_write(g);
#ifdef MSAA
    sample_depth = gl_FragCoord.z;
#endif
#ifdef MOTION
    motion = WRITE_MOTION ? (v_clip.xy / v_clip.w - v_prev_clip.xy / v_prev_clip.w) * 0.5 : vec2(0.0);
#endif
}
