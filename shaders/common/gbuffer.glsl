// Encode and decode of every G-buffer preset. build.rs compiles each shader that
// includes this file once per preset with GBUFFER_<PRESET> defined. The target
// lists mirror `render::gbuffer::Preset::targets` (same order, same formats).
//
// Geometry shaders call gbuffer_write(); lighting shaders call gbuffer_read(),
// which reads the targets (and depth) through input attachments, set 1.
#ifndef GBUFFER_GLSL
#define GBUFFER_GLSL
#include "config.glsl"
#include "brdf.glsl"

// Everything the geometry pass knows about a visible surface.
struct GeometrySample {
    vec3 position;   // view space
    vec3 normal;     // view space geometric (interpolated) normal, unit
    vec3 tangent;    // view space, unit
    vec3 bitangent;  // view space, unit
    vec3 normal_map; // tangent-space normal, unit ((0,0,1) when the material has none)
    vec3 base_color;
    float metallic;
    float roughness;
    float occlusion;
    float specular;
};

vec3 perturbed_normal(vec3 n, vec3 t, vec3 b, vec3 nm) {
    return normalize(mat3(t, b, n) * nm);
}

// Octahedral normal encoding into [0,1]^2.
vec2 oct_encode(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 p = n.xy;
    if (n.z < 0.0) {
        p = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return p * 0.5 + 0.5;
}
vec3 oct_decode(vec2 e) {
    vec2 f = e * 2.0 - 1.0;
    vec3 n = vec3(f, 1.0 - abs(f.x) - abs(f.y));
    float t = clamp(-n.z, 0.0, 1.0);
    n.xy += vec2(n.x >= 0.0 ? -t : t, n.y >= 0.0 ? -t : t);
    return normalize(n);
}

#if defined(GBUFFER_COMPACT)
// 64 bits. Occlusion is multiplied into the base colour (it then darkens direct light in
// creases too); the dielectric specular factor keeps 2 bits (0, 1/3, 2/3, 1: 0 and the
// default 1 exactly).
// 0: R8G8B8A8_SRGB        base colour x occlusion, metallic
// 1: A2B10G10R10_UNORM    octahedral normal.xy, roughness, specular
#define GBUFFER_TARGETS 2
#define GBUFFER_POSITION_FROM_DEPTH
#elif defined(GBUFFER_STANDARD)
// 80 bits, in the manner of UE4's GBufferA-C.
// 0: R8G8B8A8_SRGB        base colour, metallic
// 1: A2B10G10R10_UNORM    octahedral normal.xy, roughness, unused
// 2: R8G8_UNORM           occlusion, specular
#define GBUFFER_TARGETS 3
#define GBUFFER_POSITION_FROM_DEPTH
#elif defined(GBUFFER_WIDE)
// 160 bits, half floats.
// 0: R16G16B16A16_SFLOAT  view position.xyz, occlusion
// 1: R16G16B16A16_SFLOAT  octahedral normal.xy, roughness, specular
// 2: R8G8B8A8_SRGB        base colour, metallic
#define GBUFFER_TARGETS 3
#elif defined(GBUFFER_REPORT)
// The original report's prototype: seven RGBA32F targets; normal mapping in the lighting pass.
// 0 position, 1 base colour, 2 geometric normal, 3 metallic/roughness/occlusion/specular,
// 4 tangent, 5 binormal, 6 normal map
#define GBUFFER_TARGETS 7
#else
#error "no GBUFFER_<PRESET> defined"
#endif

// The view-space normal stored in the preset's normal target (`Preset::normal_target`),
// from a sampled texel (the report preset's geometric normal, before normal mapping).
vec3 gbuffer_normal_texel(vec4 t) {
#if !defined(GBUFFER_REPORT)
    return oct_decode(t.xy);
#else
    return normalize(t.xyz);
#endif
}

#ifdef GBUFFER_WRITE
layout(location = 0) out vec4 gb0;
layout(location = 1) out vec4 gb1;
#if GBUFFER_TARGETS > 2
layout(location = 2) out vec4 gb2;
#endif
#if GBUFFER_TARGETS > 3
layout(location = 3) out vec4 gb3;
layout(location = 4) out vec4 gb4;
layout(location = 5) out vec4 gb5;
layout(location = 6) out vec4 gb6;
#endif
void gbuffer_write(GeometrySample g) {
#if defined(GBUFFER_REPORT)
    gb0 = vec4(g.position, 1.0);
    gb1 = vec4(g.base_color, 1.0);
    gb2 = vec4(g.normal, 0.0);
    gb3 = vec4(g.metallic, g.roughness, g.occlusion, g.specular);
    gb4 = vec4(g.tangent, 0.0);
    gb5 = vec4(g.bitangent, 0.0);
    gb6 = vec4(g.normal_map, 0.0);
#else
    vec3 n = perturbed_normal(g.normal, g.tangent, g.bitangent, g.normal_map);
#if defined(GBUFFER_COMPACT)
    gb0 = vec4(g.base_color * g.occlusion, g.metallic);
    gb1 = vec4(oct_encode(n), g.roughness, g.specular);
#elif defined(GBUFFER_STANDARD)
    gb0 = vec4(g.base_color, g.metallic);
    gb1 = vec4(oct_encode(n), g.roughness, 0.0);
    gb2 = vec4(g.occlusion, g.specular, 0.0, 0.0);
#elif defined(GBUFFER_WIDE)
    gb0 = vec4(g.position, g.occlusion);
    gb1 = vec4(oct_encode(n), g.roughness, g.specular);
    gb2 = vec4(g.base_color, g.metallic);
#endif
#endif
}
#endif // GBUFFER_WRITE

#ifdef GBUFFER_READ
// Single-sampled: `subpassInput`. With MSAA (build.rs `// variants: msaa per-sample`) the
// targets are `subpassInputMS`: a per-sample shader (PER_SAMPLE, complex pixels) reads its
// own sample; a per-pixel one reads the sample in `gb_sample`, where -1 (the default) means
// the pixel as a whole: sample 0's attributes and the mean of the samples' depths (for a
// plane with the standard sample pattern, exactly the depth at the pixel centre, so simple
// pixels light as without MSAA).
#ifdef MSAA
#define GB_INPUT subpassInputMS
#ifdef PER_SAMPLE
#define GB_LOAD(t) subpassLoad(t, gl_SampleID)
#else
int gb_sample = -1;
#define GB_LOAD(t) subpassLoad(t, max(gb_sample, 0))
#endif
#else
#define GB_INPUT subpassInput
#define GB_LOAD(t) subpassLoad(t)
#endif
layout(input_attachment_index = 0, set = 1, binding = 0) uniform GB_INPUT gb_in0;
#if GBUFFER_TARGETS > 1
layout(input_attachment_index = 1, set = 1, binding = 1) uniform GB_INPUT gb_in1;
#endif
#if GBUFFER_TARGETS > 2
layout(input_attachment_index = 2, set = 1, binding = 2) uniform GB_INPUT gb_in2;
#endif
#if GBUFFER_TARGETS > 3
layout(input_attachment_index = 3, set = 1, binding = 3) uniform GB_INPUT gb_in3;
layout(input_attachment_index = 4, set = 1, binding = 4) uniform GB_INPUT gb_in4;
layout(input_attachment_index = 5, set = 1, binding = 5) uniform GB_INPUT gb_in5;
layout(input_attachment_index = 6, set = 1, binding = 6) uniform GB_INPUT gb_in6;
#endif
// Depth aspect of the depth/stencil attachment, always the binding after the targets.
layout(input_attachment_index = GBUFFER_TARGETS, set = 1, binding = GBUFFER_TARGETS) uniform GB_INPUT gb_depth;

#if defined(MSAA) && !defined(PER_SAMPLE)
float gbuffer_depth() {
    if (gb_sample >= 0) {
        return subpassLoad(gb_depth, gb_sample).r;
    }
    float d = 0.0;
    for (int i = 0; i < CFG_MSAA_SAMPLES; ++i) {
        d += subpassLoad(gb_depth, i).r;
    }
    return d / float(CFG_MSAA_SAMPLES);
}
#else
float gbuffer_depth() { return GB_LOAD(gb_depth).r; }
#endif

// Where the shaded point is in the framebuffer: the pixel centre, or the sample's position
// when shading per sample.
vec2 gbuffer_coord() {
#ifdef PER_SAMPLE
    return floor(gl_FragCoord.xy) + gl_SamplePosition;
#else
    return gl_FragCoord.xy;
#endif
}

// Ambient occlusion, the binding after depth: the blurred half-resolution SSAO term (r) with
// the view z of the pixel each texel stands for (g), upsampled with bilinear weights times
// depth similarity, so AO does not bleed across depth edges (a 1x1 white image with SSAO
// off). Needs frame.glsl.
layout(set = 1, binding = GBUFFER_TARGETS + 1) uniform sampler2D gb_ao;
float gbuffer_ao(vec2 frag_coord) {
    if (!CFG_SSAO) {
        return 1.0;
    }
    if (textureSize(gb_ao, 0) == ivec2(1)) {
        return texelFetch(gb_ao, ivec2(0), 0).r;
    }
    // The half-resolution texels this frame filled (all of the image at render scale 1).
    ivec2 size = scene_region(1);
    float d = gbuffer_depth();
    float z = d <= 0.0 ? -65000.0 : -frame.proj[3][2] / d;
    vec2 t = frag_coord * vec2(size) * frame.viewport.zw - 0.5;
    ivec2 base = ivec2(floor(t));
    vec2 f = t - vec2(base);
    float tolerance = 0.02 + 0.02 * abs(z);
    float sum = 0.0;
    float weight = 0.0;
    float plain = 0.0;
    for (int i = 0; i < 4; ++i) {
        ivec2 o = ivec2(i & 1, i >> 1);
        vec2 s = texelFetch(gb_ao, clamp(base + o, ivec2(0), size - 1), 0).rg;
        float wb = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y);
        float w = wb * max(0.0, 1.0 - abs(s.g - z) / tolerance);
        sum += s.r * w;
        weight += w;
        plain += s.r * wb;
    }
    return weight > 1e-4 ? sum / weight : plain;
}

Surface gbuffer_read(vec2 frag_coord) {
    Surface s;
#if defined(GBUFFER_COMPACT)
    vec4 a = GB_LOAD(gb_in0);
    vec4 b = GB_LOAD(gb_in1);
    s.position = view_position_from_depth(frag_coord, gbuffer_depth());
    s.normal = oct_decode(b.xy);
    s.base_color = a.rgb;
    s.metallic = a.a;
    s.roughness = b.z;
    s.occlusion = 1.0;
    s.specular = b.w;
#elif defined(GBUFFER_STANDARD)
    vec4 a = GB_LOAD(gb_in0);
    vec4 b = GB_LOAD(gb_in1);
    vec4 c = GB_LOAD(gb_in2);
    s.position = view_position_from_depth(frag_coord, gbuffer_depth());
    s.normal = oct_decode(b.xy);
    s.base_color = a.rgb;
    s.metallic = a.a;
    s.roughness = b.z;
    s.occlusion = c.r;
    s.specular = c.g;
#elif defined(GBUFFER_WIDE)
    vec4 p = GB_LOAD(gb_in0);
    vec4 n = GB_LOAD(gb_in1);
    vec4 c = GB_LOAD(gb_in2);
    s.position = p.xyz;
    s.normal = oct_decode(n.xy);
    s.base_color = c.rgb;
    s.metallic = c.a;
    s.roughness = n.z;
    s.occlusion = p.w;
    s.specular = n.w;
#elif defined(GBUFFER_REPORT)
    vec4 m = GB_LOAD(gb_in3);
    s.position = GB_LOAD(gb_in0).xyz;
    s.base_color = GB_LOAD(gb_in1).rgb;
    s.metallic = m.x;
    s.roughness = m.y;
    s.occlusion = m.z;
    s.specular = m.w;
    s.normal = perturbed_normal(normalize(GB_LOAD(gb_in2).xyz), normalize(GB_LOAD(gb_in4).xyz),
                                normalize(GB_LOAD(gb_in5).xyz), normalize(GB_LOAD(gb_in6).xyz));
#endif
    return s;
}

// The texel of the preset's normal target (`Preset::normal_targets()[0]`; decode with
// gbuffer_normal_texel).
vec4 gbuffer_normal_target() {
#if defined(GBUFFER_REPORT)
    return GB_LOAD(gb_in2);
#else
    return GB_LOAD(gb_in1);
#endif
}
#endif // GBUFFER_READ
#endif
