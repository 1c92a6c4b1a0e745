// The one BRDF: Blinn-Phong as in the original report. Used by every lighting
// shader and by the forward renderer, so deferred and forward cannot drift apart.
#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL

struct Surface {
    vec3 position;   // view space
    vec3 normal;     // view space, unit length
    vec3 albedo;     // linear
    vec3 specular;   // linear specular colour x intensity
    float shininess; // Blinn-Phong exponent
};

// Light arriving along unit vector `l` (towards the light) with `radiance`.
vec3 blinn_phong(Surface s, vec3 l, vec3 radiance) {
    float ndl = max(dot(s.normal, l), 0.0);
    if (ndl <= 0.0) {
        return vec3(0.0);
    }
    vec3 v = normalize(-s.position);
    vec3 h = normalize(l + v);
    float spec = pow(max(dot(s.normal, h), 0.0), s.shininess);
    return radiance * (s.albedo * ndl + s.specular * spec);
}

vec3 ambient_term(Surface s, vec3 ambient) {
    return s.albedo * ambient;
}
#endif
