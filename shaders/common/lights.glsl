// Point, spot and extra directional lights: the storage buffer (set 0, binding 1) and the
// contribution of one light to a surface. Mirrors `render::frame::GpuLight`.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL
#include "lighting.glsl"
#include "shadows.glsl"

#define LIGHT_POINT 1.0
#define LIGHT_SPOT 2.0
#define LIGHT_DIRECTIONAL 3.0

struct GpuLight {
    mat4 volume;                 // view-space transform of the unit volume mesh
    vec4 position_range;         // view-space position, range
    vec4 radiance_type;          // rgb radiance, type
    vec4 direction_cos_outer;    // view-space direction the light shines, cos(outer)
    vec4 attenuation_cos_inner;  // constant, linear, quadratic, cos(inner)
    vec4 spot;                   // x: exponent of the report's spot model, 0: smooth inner/outer
};

layout(set = 0, binding = 1, std430) readonly buffer Lights {
    uint light_count;
    uint pad0, pad1, pad2;
    GpuLight lights[];
};

// Radiance of light `l` arriving at `s`, shaded with the one BRDF. Zero outside the
// light's range (and cone), so a volume that encloses the range loses nothing.
vec3 light_contribution(Surface s, GpuLight l) {
    float kind = l.radiance_type.w;
    if (kind == LIGHT_DIRECTIONAL) {
        return blinn_phong(s, -l.direction_cos_outer.xyz, l.radiance_type.rgb);
    }
    vec3 to_light = l.position_range.xyz - s.position;
    float d = length(to_light);
    float range = l.position_range.w;
    if (d >= range || d <= 0.0) {
        return vec3(0.0);
    }
    vec3 L = to_light / d;
    vec3 k = l.attenuation_cos_inner.xyz;
    float att = 1.0 / (k.x + k.y * d + k.z * d * d);
    // Window that takes the light smoothly to zero at its range.
    float x = d / range;
    float x2 = x * x;
    float window = clamp(1.0 - x2 * x2, 0.0, 1.0);
    att *= window * window;
    if (kind == LIGHT_SPOT) {
        float c = dot(-L, l.direction_cos_outer.xyz);
        float cos_outer = l.direction_cos_outer.w;
        if (c <= cos_outer) {
            return vec3(0.0);
        }
        float exponent = l.spot.x;
        att *= exponent > 0.0 ? pow(c, exponent)
                              : smoothstep(cos_outer, max(l.attenuation_cos_inner.w, cos_outer + 1e-4), c);
        att *= spot_shadow(l.spot.y, s.position, s.normal, L); // shadows.glsl
    } else {
        att *= point_shadow(l.spot.y, -to_light, s.position, s.normal, L); // shadows.glsl
    }
    return blinn_phong(s, L, l.radiance_type.rgb * att);
}
#endif
