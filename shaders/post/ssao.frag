#version 460
// Screen-space ambient occlusion: samples in a normal-oriented hemisphere around each
// pixel's view-space position, each occluded when the depth buffer holds a surface in front
// of it (within the radius: a range check keeps distant foreground from darkening).
// The kernel is rotated per pixel by a 4x4 tiled angle that ssao_blur.frag averages away.
#include "frame.glsl"
#include "gbuffer.glsl"
layout(set = 1, binding = 0) uniform sampler2D depth_tex;
layout(set = 1, binding = 1) uniform sampler2D normal_tex;
layout(push_constant) uniform Ssao {
    float radius;  // view-space units
    float bias;    // view-space units
    float power;   // contrast: ao^power
    uint samples;
} ssao;
layout(location = 0) out vec4 out_ao;

float view_z(ivec2 px) {
    float d = texelFetch(depth_tex, px, 0).r;
    return d <= 0.0 ? -1e30 : view_position_from_depth(vec2(px) + 0.5, d).z;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d = texelFetch(depth_tex, px, 0).r;
    if (d <= 0.0) {
        out_ao = vec4(1.0); // sky
        return;
    }
    vec3 p = view_position_from_depth(gl_FragCoord.xy, d);
    vec3 n = gbuffer_normal_texel(texelFetch(normal_tex, px, 0));
    // 16 rotations on a 4x4 tile, in an order that spreads neighbours apart.
    int cell = (px.x & 3) + 4 * (px.y & 3);
    float angle = 6.2831853 * float((cell * 7) & 15) / 16.0;
    vec3 r = vec3(cos(angle), sin(angle), 0.0);
    vec3 t = r - n * dot(r, n);
    t = dot(t, t) < 1e-4 ? normalize(cross(n, vec3(0.0, 0.0, 1.0)) + vec3(1e-3, 0.0, 0.0)) : normalize(t);
    mat3 tbn = mat3(t, cross(n, t), n);
    ivec2 size = ivec2(frame.viewport.xy);
    float occluded = 0.0;
    for (uint i = 0u; i < ssao.samples; ++i) {
        // Golden-angle spiral over the hemisphere, lengths growing quadratically (more
        // samples close to the surface).
        float f = (float(i) + 0.5) / float(ssao.samples);
        float z = mix(0.15, 1.0, fract(f * 7.0 + 0.5));
        float phi = float(i) * 2.3999632;
        vec3 k = vec3(cos(phi) * sqrt(1.0 - z * z), sin(phi) * sqrt(1.0 - z * z), z) * mix(0.1, 1.0, f * f);
        vec3 s = p + tbn * k * ssao.radius;
        vec4 clip = frame.proj * vec4(s, 1.0);
        if (clip.w <= 0.0) {
            continue;
        }
        ivec2 q = ivec2((clip.xy / clip.w * 0.5 + 0.5) * frame.viewport.xy);
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
            continue; // off screen: unknown, counted as open
        }
        float scene = view_z(q);
        float range = smoothstep(0.0, 1.0, ssao.radius / max(abs(p.z - scene), 1e-4));
        occluded += (scene >= s.z + ssao.bias ? 1.0 : 0.0) * range;
    }
    float ao = 1.0 - occluded / float(max(ssao.samples, 1u));
    out_ao = vec4(pow(clamp(ao, 0.0, 1.0), ssao.power));
}
