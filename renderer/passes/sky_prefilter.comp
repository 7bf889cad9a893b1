// Sky prefilter, run once per sky when it is uploaded (SkyGpu.cpp), not per frame. Reads: tSky,
// the sky's cube with box-filtered mips. Writes: level uLevel of the reflection's cube (image 0):
// the sky over the GGX lobe of alpha specularCubeAlpha(uLevel) about each texel's direction, with
// N = V = R (the split sum's assumption, Karis 2013), weighted by N.L; level 0 is the sky itself.
// Each sample reads the source mip whose texels are as large as the solid angle it stands for
// (filtered importance sampling, Krivanek & Colbert 2008), so a few hundred samples leave no speckle.
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(binding = 0, rgba16f) writeonly uniform imageCube oCube;
uniform int uLevel;

// Samples at level 1; each level doubles them (its wider lobe reaches more of the sky, and its
// texels are a quarter as many).
const uint kPrefilterSamples = 128u;

void main() {
    ivec3 id = ivec3(gl_GlobalInvocationID);
    int size = imageSize(oCube).x;
    if (id.x >= size || id.y >= size) return;
    vec3 n = cubeFaceDirection(id.z, (vec2(id.xy) + 0.5) / float(size));
    if (uLevel == 0) {
        imageStore(oCube, id, vec4(textureLod(tSky, n, 0.0).rgb, 1.0));
        return;
    }
    float alpha = specularCubeAlpha(float(uLevel));
    vec3 t, b;
    basisAbout(n, t, b);
    int sourceSize = textureSize(tSky, 0).x;
    float texelSolidAngle = 4.0 * kPi / (6.0 * float(sourceSize * sourceSize));
    vec3 sum = vec3(0.0);
    float weight = 0.0;
    uint samples = kPrefilterSamples << uint(uLevel - 1);
    for (uint i = 0u; i < samples; ++i) {
        // Hammersley point i of samples.
        vec2 xi = vec2((float(i) + 0.5) / float(samples),
                       float(bitfieldReverse(i)) * 2.3283064e-10);
        vec3 hl = ggxHalfVector(xi, alpha);
        vec3 h = t * hl.x + b * hl.y + n * hl.z;
        vec3 l = 2.0 * dot(n, h) * h - n;
        float nl = dot(n, l);
        if (nl <= 0.0) continue;
        // pdf of l: D (n.h) / (4 v.h) = D / 4 with v = n.
        float pdf = ggxD(hl.z, alpha) * 0.25;
        float sampleSolidAngle = 1.0 / (float(samples) * pdf);
        float lod = max(0.5 * log2(sampleSolidAngle / texelSolidAngle) + 0.0, 0.0);
        sum += textureLod(tSky, l, lod).rgb * nl;
        weight += nl;
    }
    imageStore(oCube, id, vec4(sum / max(weight, 1e-6), 1.0));
}
