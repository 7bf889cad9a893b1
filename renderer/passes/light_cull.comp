// Tiled light culling. Reads: depth, point lights. Writes: per kTileSize^2 tile the count and
// indices of the point lights whose sphere touches the tile's depth range.
layout(local_size_x = kTileSize, local_size_y = kTileSize) in;
layout(std430, binding = kSsboLights) readonly buffer Lights { PointLight lights[]; };
layout(std430, binding = kSsboTiles) writeonly buffer Tiles { uint tiles[]; };  // [count, idx...]

shared uint sMinZ;
shared uint sMaxZ;
shared uint sCount;
shared uint sList[kMaxLightsPerTile];

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(u.viewport.xy);
    uint li = gl_LocalInvocationIndex;
    if (li == 0u) {
        sMinZ = 0x7f7fffffu;
        sMaxZ = 0u;
        sCount = 0u;
    }
    barrier();
    if (px.x < size.x && px.y < size.y) {
        float d = texelFetch(tDepth, px, 0).r;
        if (!isSky(d)) {
            float z = linearViewDepth(d);  // positive view distance: float bits order as uint
            atomicMin(sMinZ, floatBitsToUint(z));
            atomicMax(sMaxZ, floatBitsToUint(z));
        }
    }
    barrier();
    float zMin = uintBitsToFloat(sMinZ), zMax = uintBitsToFloat(sMaxZ);
    bool empty = sMaxZ == 0u;
    // Tile frustum in view space from its NDC corners.
    vec2 t0 = vec2(gl_WorkGroupID.xy * uint(kTileSize)) * u.viewport.zw * 2.0 - 1.0;
    vec2 t1 = vec2((gl_WorkGroupID.xy + 1u) * uint(kTileSize)) * u.viewport.zw * 2.0 - 1.0;
    float px2v = 1.0 / u.proj[0][0], py2v = 1.0 / u.proj[1][1];
    // Side planes through the eye: normals of the planes x = k z (view looks down -z).
    vec3 planes[4] = vec3[4](normalize(vec3(1.0, 0.0, t0.x * px2v)), normalize(vec3(-1.0, 0.0, -t1.x * px2v)),
                             normalize(vec3(0.0, 1.0, t0.y * py2v)), normalize(vec3(0.0, -1.0, -t1.y * py2v)));
    int count = u.pointLightCount;
    if (!empty) {
        for (int i = int(li); i < count; i += kTileSize * kTileSize) {
            vec4 pr = lights[i].positionRadius;
            vec3 c = (u.view * vec4(pr.xyz, 1.0)).xyz;
            float r = pr.w;
            bool inside = -c.z + r >= zMin && -c.z - r <= zMax;
            for (int k = 0; k < 4 && inside; ++k) inside = dot(planes[k], c) >= -r;
            if (inside) {
                uint slot = atomicAdd(sCount, 1u);
                if (slot < uint(kMaxLightsPerTile)) sList[slot] = uint(i);
            }
        }
    }
    barrier();
    uint tile = gl_WorkGroupID.y * uint(u.tilesX) + gl_WorkGroupID.x;
    uint base = tile * uint(kMaxLightsPerTile + 1);
    uint n = min(sCount, uint(kMaxLightsPerTile));
    if (li == 0u) tiles[base] = n;
    for (uint j = li; j < n; j += uint(kTileSize * kTileSize)) tiles[base + 1u + j] = sList[j];
}
