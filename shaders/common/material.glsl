// Material maps of the scene pipelines, set 1 (mirrors `render::materials`), sampled the same
// way by the geometry pass and the forward renderer.
#ifndef MATERIAL_GLSL
#define MATERIAL_GLSL
#include "draw.glsl"

layout(set = 1, binding = 0) uniform sampler2D albedo_map;    // base colour, sRGB: sampled linear
layout(set = 1, binding = 1) uniform sampler2D metal_rough_map; // linear: G roughness, B metallic
layout(set = 1, binding = 2) uniform sampler2D normal_map;    // tangent space, 128 = 0, green up
layout(set = 1, binding = 3) uniform sampler2D alpha_map;     // alpha: cut-out below 0.5
layout(set = 1, binding = 4) uniform sampler2D occlusion_map; // linear: R ambient occlusion
layout(set = 1, binding = 5) uniform sampler2D emissive_map;  // sRGB: sampled linear

struct MaterialSample {
    vec3 base_color;
    float metallic;
    float roughness;
    float occlusion;
    float specular;
    vec3 emissive;
    vec3 normal_ts; // unit tangent-space normal
    float alpha;    // the albedo map's alpha where MAP_BLEND_ALPHA, else 1 (translucent draws)
};

// draw.albedo.w holds which maps the material has (bits of render::DrawPush): absent maps
// are not sampled at all (sampling costs, on CPU devices most of all).
#define MAP_ALPHA 1u
#define MAP_ALBEDO 2u
#define MAP_METAL_ROUGH 4u
#define MAP_NORMAL 8u
#define MAP_OCCLUSION 16u
#define MAP_EMISSIVE 32u
// From 64 up, bits of the translucency subpass's draws only.
#define MAP_BLEND_ALPHA 64u
#define MAP_UNLIT 128u // not a map: the translucency subpass shows the albedo unlit
// TAA's mip bias (the `+motion` geometry variant, where geometry_variant.glsl turns it on:
// with a render scale below 1 the scene's texels are larger than the output's pixels, and
// TAA's upsampling recovers the detail of the finer mip, log2(scale) levels down). Elsewhere
// no bias operand at all.
#ifdef MOTION
#include "geometry_variant.glsl"
#define MATERIAL_TEXTURE(map, uv) (MATERIAL_LOD_BIAS ? texture(map, uv, frame.jitter.z) : texture(map, uv))
#else
#define MATERIAL_TEXTURE(map, uv) texture(map, uv)
#endif
MaterialSample sample_material(vec2 uv) {
    uint maps = uint(draw.albedo.w + 0.5);
    if ((maps & MAP_ALPHA) != 0u && MATERIAL_TEXTURE(alpha_map, uv).a < 0.5) {
        discard;
    }
    MaterialSample m;
    m.base_color = draw.albedo.rgb;
    m.alpha = 1.0;
    if ((maps & MAP_ALBEDO) != 0u) {
        vec4 c = MATERIAL_TEXTURE(albedo_map, uv);
        m.base_color *= c.rgb;
        if ((maps & MAP_BLEND_ALPHA) != 0u) {
            m.alpha = c.a;
        }
    }
    m.metallic = draw.material.x;
    m.roughness = draw.material.y;
    if ((maps & MAP_METAL_ROUGH) != 0u) {
        vec4 t = MATERIAL_TEXTURE(metal_rough_map, uv);
        m.roughness *= t.g;
        m.metallic *= t.b;
    }
    m.specular = draw.material.z;
    m.occlusion = 1.0;
    if ((maps & MAP_OCCLUSION) != 0u) {
        m.occlusion = 1.0 + draw.material.w * (MATERIAL_TEXTURE(occlusion_map, uv).r - 1.0);
    }
    m.emissive = draw.emissive.rgb;
    if ((maps & MAP_EMISSIVE) != 0u) {
        m.emissive *= MATERIAL_TEXTURE(emissive_map, uv).rgb;
    }
    m.normal_ts = vec3(0.0, 0.0, 1.0);
    if ((maps & MAP_NORMAL) != 0u) {
        // 8-bit normal maps: 128 is zero (so the flat 128,128,255 is exactly +Z), 255 is +1.
        // Maps follow the OpenGL convention (green points up the image) while the bitangent
        // points along +v, down the image (UVs are stored top-down): flip green.
        vec3 n = (MATERIAL_TEXTURE(normal_map, uv).xyz * 255.0 - 128.0) / 127.0;
        n.y = -n.y;
        m.normal_ts = length(n) > 1e-4 ? normalize(n) : vec3(0.0, 0.0, 1.0);
    }
    return m;
}

// Unit tangent frame from interpolated vertex data (Gram-Schmidt), bitangent by handedness.
void tangent_frame(vec3 normal, vec4 tangent, out vec3 n, out vec3 t, out vec3 b) {
    n = normalize(normal);
    vec3 tt = tangent.xyz - n * dot(n, tangent.xyz);
    t = length(tt) > 1e-6 ? normalize(tt) : normalize(cross(abs(n.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), n));
    b = cross(n, t) * (tangent.w < 0.0 ? -1.0 : 1.0);
}
#endif
