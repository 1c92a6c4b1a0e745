#version 460
// variants: cookies
// The forward reference: every light looped per fragment, same BRDF include as deferred.
#include "forward.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;
layout(location = 0) out vec4 out_accum;

void main() {
    MaterialSample m = sample_material(v_uv);
    out_accum = vec4(forward_shade(v_position, v_normal, v_tangent, m), 1.0);
}
