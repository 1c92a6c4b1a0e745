// The one BRDF: glTF 2.0's metallic-roughness model (specification, Appendix B). Used by
// every path that lights a surface (light volumes, the clustered loop, MSAA complex pixels,
// translucency and the forward reference), so deferred and forward cannot drift apart.
// Units: a light's `radiance` argument is the illuminance it brings to a surface facing it
// (lux for a directional light; candela / d^2 for point and spot lights), so a white
// Lambertian surface under E lux shows E / pi.
#ifndef BRDF_GLSL
#define BRDF_GLSL

#define PI 3.14159265358979

// Below this perceptual roughness GGX's peak outgrows 32-bit floats at grazing h (as
// Filament's MIN_PERCEPTUAL_ROUGHNESS for highp).
#define MIN_ROUGHNESS 0.045

struct Surface {
    vec3 position;    // view space
    vec3 normal;      // view space, unit length
    vec3 base_color;  // linear
    float metallic;   // 0 dielectric .. 1 metal
    float roughness;  // perceptual roughness; alpha = roughness^2
    float occlusion;  // the material's ambient occlusion (1: none), indirect light only
    float specular;   // dielectric reflectance scale (KHR_materials_specular): F0 = 0.04 x it
};

// Normal incidence reflectance: 0.04 x specular for dielectrics, the base colour for metals.
vec3 surface_f0(Surface s) {
    return mix(vec3(0.04 * s.specular), s.base_color, s.metallic);
}
// Grazing reflectance: 1, or the dielectric's specular factor (KHR_materials_specular).
float surface_f90(Surface s) {
    return mix(s.specular, 1.0, s.metallic);
}
vec3 surface_diffuse(Surface s) {
    return s.base_color * (1.0 - s.metallic);
}
float surface_alpha(Surface s) {
    float r = max(s.roughness, MIN_ROUGHNESS);
    return r * r;
}

// GGX / Trowbridge-Reitz normal distribution (Walter et al. 2007), alpha = roughness^2.
float D_GGX(float ndh, float alpha) {
    float a2 = alpha * alpha;
    float f = (ndh * a2 - ndh) * ndh + 1.0;
    return a2 / (PI * f * f);
}

// Smith height-correlated masking-shadowing as a visibility V = G / (4 n.l n.v) (Heitz 2014,
// "Understanding the Masking-Shadowing Function"), the exact form.
float V_SmithGGXCorrelated(float ndv, float ndl, float alpha) {
    float a2 = alpha * alpha;
    float gv = ndl * sqrt(ndv * ndv * (1.0 - a2) + a2);
    float gl = ndv * sqrt(ndl * ndl * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-7);
}

// Schlick's Fresnel approximation (Schlick 1994) between f0 and f90.
vec3 F_Schlick(vec3 f0, float f90, float vdh) {
    float m = 1.0 - vdh;
    float m2 = m * m;
    return f0 + (f90 - f0) * (m2 * m2 * m);
}

// Lambertian diffuse: 1 / pi (glTF Appendix B weights it by 1 - F).
float Fd_Lambert() {
    return 1.0 / PI;
}

// Outgoing radiance of `s` towards the camera for light arriving along unit `l` (towards
// the light) that brings `illuminance` to a surface facing it: (f_diffuse + f_specular) n.l E.
vec3 surface_light(Surface s, vec3 l, vec3 illuminance) {
    float ndl = dot(s.normal, l);
    if (ndl <= 0.0) {
        return vec3(0.0);
    }
    vec3 v = normalize(-s.position);
    vec3 h = normalize(l + v);
    float ndv = max(dot(s.normal, v), 1e-4);
    float ndh = max(dot(s.normal, h), 0.0);
    float alpha = surface_alpha(s);
    vec3 F = F_Schlick(surface_f0(s), surface_f90(s), max(dot(v, h), 0.0));
    vec3 diffuse = (1.0 - F) * surface_diffuse(s) * Fd_Lambert();
    vec3 specular = F * (D_GGX(ndh, alpha) * V_SmithGGXCorrelated(ndv, ndl, alpha));
    return (diffuse + specular) * (ndl * illuminance);
}
#endif
