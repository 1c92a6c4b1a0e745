// Forward shading of one fragment: the forward renderer loops over every light; translucent
// surfaces (LIGHT_LISTS defined, forward+) over the list of their fragment's cluster, then
// the extra directional lights. Same BRDF as the deferred passes.
#ifndef FORWARD_GLSL
#define FORWARD_GLSL
#include "frame.glsl"
#include "material.glsl"
#include "lights.glsl"
#include "shadows.glsl"
#include "ibl.glsl"
#ifdef LIGHT_LISTS
#include "clusters.glsl"
#include "list_meter.glsl"
#endif

vec3 forward_shade(vec3 position, vec3 normal, vec4 tangent, MaterialSample m) {
    vec3 n, t, b;
    tangent_frame(normal, tangent, n, t, b);
    Surface s;
    s.position = position;
    s.normal = normalize(mat3(t, b, n) * m.normal_ts);
    s.base_color = m.base_color;
    s.metallic = m.metallic;
    s.roughness = m.roughness;
    s.occlusion = m.occlusion;
    s.specular = m.specular;
    vec3 c = ambient_light(s) + m.emissive; // ibl.glsl
    if (frame.sun_color.w > 0.0) {
        vec3 l = normalize(frame.sun_dir.xyz);
        c += surface_light(s, l, frame.sun_color.rgb) * sun_shadow(s.position, s.normal, l); // shadows.glsl
    }
#ifdef LIGHT_LISTS
    uvec2 list = cluster_list(gl_FragCoord.xy, position.z);
    if (CFG_COUNTERS) {
        count_list_reads(1, list.y); // the traffic model's forward+ list reads
    }
    add_cluster_lights(c, s, list);
    uvec2 extra = cluster_extra();
    for (uint i = 0u; i < extra.y; ++i) {
        c += light_contribution(s, light_at(extra.x + i));
    }
#else
    for (uint i = 0u; i < light_count(); ++i) {
        c += light_contribution(s, light_at(i));
    }
#endif
    return c;
}
#endif
