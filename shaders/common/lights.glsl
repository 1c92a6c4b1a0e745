// Point, spot and extra directional lights: the storage buffer (set 0, binding 1) and the
// contribution of one light to a surface. Mirrors `render::frame::GpuLight`.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL
#include "brdf.glsl"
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

// The light array (set 0, binding 1), a uniform texel buffer of R32G32B32A32_UINT: texel 0
// holds the count, then each light is LIGHT_TEXELS texels in the order of GpuLight's fields
// (the bits of its floats). Lavapipe gathers a texel fetch across the SIMD row where a
// storage-buffer read at a per-pixel index loops over the lanes one load at a time.
layout(set = 0, binding = 1) uniform usamplerBuffer light_texels;
#define LIGHT_TEXELS 9

uint light_count() {
    return texelFetch(light_texels, 0).x;
}

vec4 light_texel(uint i, int t) {
    return uintBitsToFloat(texelFetch(light_texels, 1 + int(i) * LIGHT_TEXELS + t));
}

// Light `i`; the fields a shader does not use are not fetched (the compiler drops them).
GpuLight light_at(uint i) {
    GpuLight l;
    l.volume = mat4(light_texel(i, 0), light_texel(i, 1), light_texel(i, 2), light_texel(i, 3));
    l.position_range = light_texel(i, 4);
    l.radiance_type = light_texel(i, 5);
    l.direction_cos_outer = light_texel(i, 6);
    l.attenuation_cos_inner = light_texel(i, 7);
    l.spot = light_texel(i, 8);
    return l;
}

// Spot-light cookies (render::cookies): square images side by side in one strip. Applied
// only in the `+cookies` variant of a shader (SPOT_COOKIES defined; chosen when the scene
// has cookies: passes::lit_shader), so scenes without any run the code they ran before.
layout(set = 0, binding = 6) uniform sampler2D cookies;

// The cookie of spot light `l` at view-space point p (white without one): its image
// projected along the light's axis over the outer cone, with the light-space basis of the
// spot's shadow map (right = axis x up, up = world +Y, or +Z for an axis within 8 degrees of
// vertical); the image's top towards that up.
vec3 spot_cookie(GpuLight l, vec3 p) {
    float index = l.spot.z;
    if (index < 0.0) {
        return vec3(1.0);
    }
    // The basis in view space: world +Y (or +Z) seen from the camera is a column of the
    // view matrix, and cross products commute with the rotation.
    vec3 axis = l.direction_cos_outer.xyz;
    vec3 world_y = frame.view[1].xyz;
    vec3 up = abs(dot(axis, world_y)) > 0.99 ? frame.view[2].xyz : world_y;
    vec3 right_v = normalize(cross(axis, up));
    vec3 up_v = cross(right_v, axis);
    vec3 q = p - l.position_range.xyz;
    float z = dot(q, axis);
    float c = l.direction_cos_outer.w;
    float tan_outer = sqrt(max(1.0 - c * c, 0.0)) / c;
    if (z <= 0.0) {
        return vec3(0.0);
    }
    vec2 st = vec2(dot(q, right_v), -dot(q, up_v)) / (z * tan_outer) * 0.5 + 0.5;
    vec2 size = vec2(textureSize(cookies, 0));
    st = clamp(st, 0.5 / size.y, 1.0 - 0.5 / size.y);
    return textureLod(cookies, vec2((index + st.x) * size.y / size.x, st.y), 0.0).rgb;
}

// The distance falloff of point or spot light `l` at `s`: false outside its range; else the
// vector `to_light`, its unit `L` and the attenuation times the window to zero at the range.
bool local_falloff(Surface s, GpuLight l, out vec3 to_light, out vec3 L, out float att) {
    to_light = l.position_range.xyz - s.position;
    float d = length(to_light);
    float range = l.position_range.w;
    if (d >= range || d <= 0.0) {
        return false;
    }
    L = to_light / d;
    vec3 k = l.attenuation_cos_inner.xyz;
    att = 1.0 / (k.x + k.y * d + k.z * d * d);
    // Window that takes the light smoothly to zero at its range.
    float x = d / range;
    float x2 = x * x;
    float window = clamp(1.0 - x2 * x2, 0.0, 1.0);
    att *= window * window;
    return true;
}

// Spot light `l`'s cone, cookie and shadow at `s` along unit `L`: false outside the cone.
bool spot_cone(Surface s, GpuLight l, vec3 L, inout vec3 radiance, inout float att) {
    float c = dot(-L, l.direction_cos_outer.xyz);
    float cos_outer = l.direction_cos_outer.w;
    if (c <= cos_outer) {
        return false;
    }
#ifdef SPOT_COOKIES
    // Inside the cone only: outside it the light adds nothing, cookie or not.
    radiance *= spot_cookie(l, s.position);
#endif
    float exponent = l.spot.x;
    att *= exponent > 0.0 ? pow(c, exponent)
                          : smoothstep(cos_outer, max(l.attenuation_cos_inner.w, cos_outer + 1e-4), c);
    att *= spot_shadow(l.spot.y, s.position, s.normal, L); // shadows.glsl
    return true;
}

// Radiance of point light `l` arriving at `s`, shaded with the one BRDF; zero outside its
// range. A loop over point lights only carries no spot code: lavapipe runs the body of a
// branch for every light under masks, so the cone and cookie would cost every point light.
vec3 point_contribution(Surface s, GpuLight l) {
    vec3 to_light, L;
    float att;
    if (!local_falloff(s, l, to_light, L, att)) {
        return vec3(0.0);
    }
    att *= point_shadow(l.spot.y, -to_light, s.position, s.normal, L); // shadows.glsl
    return surface_light(s, L, l.radiance_type.rgb * att);
}

// The same for spot light `l`; zero outside its range and cone.
vec3 spot_contribution(Surface s, GpuLight l) {
    vec3 to_light, L;
    float att;
    vec3 radiance = l.radiance_type.rgb;
    if (!local_falloff(s, l, to_light, L, att) || !spot_cone(s, l, L, radiance, att)) {
        return vec3(0.0);
    }
    return surface_light(s, L, radiance * att);
}

// Radiance of light `l` of any kind arriving at `s`, shaded with the one BRDF (one call of
// it whatever the kind). Zero outside the light's range (and cone), so a volume that
// encloses the range loses nothing.
vec3 light_contribution(Surface s, GpuLight l) {
    float kind = l.radiance_type.w;
    vec3 L = -l.direction_cos_outer.xyz;
    vec3 radiance = l.radiance_type.rgb;
    if (kind != LIGHT_DIRECTIONAL) {
        vec3 to_light;
        float att;
        if (!local_falloff(s, l, to_light, L, att)) {
            return vec3(0.0);
        }
        if (kind == LIGHT_SPOT) {
            if (!spot_cone(s, l, L, radiance, att)) {
                return vec3(0.0);
            }
        } else {
            att *= point_shadow(l.spot.y, -to_light, s.position, s.normal, L); // shadows.glsl
        }
        radiance *= att;
    }
    return surface_light(s, L, radiance);
}
#endif
