#version 460
// The forward reference: every light looped per fragment, same BRDF include as deferred.
#include "frame.glsl"
#include "draw.glsl"
#include "lights.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;
layout(location = 0) out vec4 out_accum;

void main() {
    Surface s;
    s.position = v_position;
    s.normal = normalize(v_normal);
    s.albedo = draw.albedo.rgb;
    s.specular = draw.specular.rgb;
    s.shininess = draw.specular.a;
    vec3 c = ambient_term(s, frame.ambient.rgb);
    if (frame.sun_color.w > 0.0) {
        c += blinn_phong(s, normalize(frame.sun_dir.xyz), frame.sun_color.rgb);
    }
    for (uint i = 0u; i < light_count; ++i) {
        c += light_contribution(s, lights[i]);
    }
    out_accum = vec4(c, 1.0);
}
