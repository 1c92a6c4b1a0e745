#version 460
// The forward reference: every light looped per fragment, same BRDF include as deferred.
#include "frame.glsl"
#include "material.glsl"
#include "lights.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;
layout(location = 0) out vec4 out_accum;

void main() {
    MaterialSample m = sample_material(v_uv);
    vec3 n, t, b;
    tangent_frame(v_normal, v_tangent, n, t, b);
    Surface s;
    s.position = v_position;
    s.normal = normalize(mat3(t, b, n) * m.normal_ts);
    s.albedo = m.albedo;
    s.specular = m.specular;
    s.shininess = m.shininess;
    vec3 c = ambient_term(s, frame.ambient.rgb);
    if (frame.sun_color.w > 0.0) {
        c += blinn_phong(s, normalize(frame.sun_dir.xyz), frame.sun_color.rgb);
    }
    for (uint i = 0u; i < light_count; ++i) {
        c += light_contribution(s, lights[i]);
    }
    out_accum = vec4(c, 1.0);
}
