// Forward shading of one fragment with every light (the forward renderer, and translucent
// surfaces in the deferred renderer's FORWARD subpass). Same BRDF as the deferred passes.
#ifndef FORWARD_GLSL
#define FORWARD_GLSL
#include "frame.glsl"
#include "material.glsl"
#include "lights.glsl"

vec3 forward_shade(vec3 position, vec3 normal, vec4 tangent, MaterialSample m) {
    vec3 n, t, b;
    tangent_frame(normal, tangent, n, t, b);
    Surface s;
    s.position = position;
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
    return c;
}
#endif
