#version 460
// variants: msaa
// Screen-space ambient occlusion at half resolution: samples in a normal-oriented
// hemisphere around the view-space position of full-resolution pixel 2q, each occluded when
// the depth buffer holds a surface in front of it (within the radius: a range check keeps
// distant foreground from darkening). The kernel is rotated per texel by a 4x4 tiled angle
// that ssao_blur.frag averages away while it upsamples.
#include "frame.glsl"
#include "gbuffer.glsl"
// With MSAA the depth and normals are multisampled: texelFetch's last argument is then the
// sample (0), not the mip level.
#ifdef MSAA
#define GB_TEX sampler2DMS
#else
#define GB_TEX sampler2D
#endif
layout(set = 1, binding = 0) uniform GB_TEX depth_tex;
// Bindings 1..: `Preset::normal_targets`.
layout(set = 1, binding = 1) uniform GB_TEX normal_tex;
#if defined(GBUFFER_REPORT)
layout(set = 1, binding = 2) uniform GB_TEX tangent_tex;
layout(set = 1, binding = 3) uniform GB_TEX binormal_tex;
layout(set = 1, binding = 4) uniform GB_TEX normal_map_tex;
#endif

// The shading normal the lighting pass uses at pixel px.
vec3 surface_normal(ivec2 px) {
#if defined(GBUFFER_REPORT)
    return perturbed_normal(normalize(texelFetch(normal_tex, px, 0).xyz), normalize(texelFetch(tangent_tex, px, 0).xyz),
                            normalize(texelFetch(binormal_tex, px, 0).xyz),
                            normalize(texelFetch(normal_map_tex, px, 0).xyz));
#else
    return gbuffer_normal_texel(texelFetch(normal_tex, px, 0));
#endif
}
layout(push_constant) uniform Ssao {
    float radius;  // view-space units
    float bias;    // view-space units
    float power;   // contrast: ao^power
    uint samples;
} ssao;
layout(location = 0) out vec4 out_ao;

// View-space z of a reverse-Z depth with an infinite far plane: z = -near / depth.
float view_z(float d) {
    return d <= 0.0 ? -1e30 : -frame.proj[3][2] / d;
}

void main() {
    ivec2 q = ivec2(gl_FragCoord.xy);
    ivec2 px = q * 2;
    ivec2 size = ivec2(frame.viewport.xy);
    px = min(px, size - 1);
    float d = texelFetch(depth_tex, px, 0).r;
    if (d <= 0.0) {
        out_ao = vec4(1.0); // sky
        return;
    }
    vec3 p = view_position_from_depth(vec2(px) + 0.5, d);
    vec3 n = surface_normal(px);
    // 16 rotations on a 4x4 tile, in an order that spreads neighbours apart.
    int cell = (q.x & 3) + 4 * (q.y & 3);
    float angle = 6.2831853 * float((cell * 7) & 15) / 16.0;
    vec3 r = vec3(cos(angle), sin(angle), 0.0);
    vec3 t = r - n * dot(r, n);
    t = dot(t, t) < 1e-4 ? normalize(cross(n, vec3(0.0, 0.0, 1.0)) + vec3(1e-3, 0.0, 0.0)) : normalize(t);
    mat3 tbn = mat3(t, cross(n, t), n);
    vec2 scale = vec2(frame.proj[0][0], frame.proj[1][1]) * 0.5 * frame.viewport.xy;
    float occluded = 0.0;
    for (uint i = 0u; i < ssao.samples; ++i) {
        // Golden-angle spiral over the hemisphere, lengths growing quadratically (more
        // samples close to the surface).
        float f = (float(i) + 0.5) / float(ssao.samples);
        float z = mix(0.15, 1.0, fract(f * 7.0 + 0.5));
        float phi = float(i) * 2.3999632;
        vec3 k = vec3(cos(phi) * sqrt(1.0 - z * z), sin(phi) * sqrt(1.0 - z * z), z) * mix(0.1, 1.0, f * f);
        vec3 s = p + tbn * k * ssao.radius;
        if (s.z >= 0.0) {
            continue; // behind the eye
        }
        // The pixel the sample projects to (the projection is diagonal but for z).
        ivec2 sp = ivec2(s.xy / -s.z * scale + 0.5 * frame.viewport.xy);
        if (any(lessThan(sp, ivec2(0))) || any(greaterThanEqual(sp, size))) {
            continue; // off screen: unknown, counted as open
        }
        float scene = view_z(texelFetch(depth_tex, sp, 0).r);
        float range = smoothstep(0.0, 1.0, ssao.radius / max(abs(p.z - scene), 1e-4));
        occluded += (scene >= s.z + ssao.bias ? 1.0 : 0.0) * range;
    }
    float ao = 1.0 - occluded / float(max(ssao.samples, 1u));
    out_ao = vec4(pow(clamp(ao, 0.0, 1.0), ssao.power));
}
