#version 460
// Emissive opaque surfaces in the deferred FORWARD subpass: drawn again over the G-buffer
// pass's depth (depth test GREATER_OR_EQUAL, invariant positions: the visible surface only),
// their emitted radiance added to the accumulation. So no G-buffer preset stores emission,
// and a scene without emissive materials draws nothing here.
#include "frame.glsl"
#include "material.glsl"

layout(location = 3) in vec2 v_uv; // forward/emission.vert
layout(location = 0) out vec4 out_accum;

void main() {
    // The alpha cut-out as in the G-buffer pass; the maps this shader does not use are
    // compiled out with their samples.
    MaterialSample m = sample_material(v_uv);
    out_accum = vec4(m.emissive, 0.0);
}
