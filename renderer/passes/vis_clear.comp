// Clears a visibility or depth buffer to kVisEmpty and resets the big-triangle list (its indirect
// dispatch: no triangles, kRasterSlices slices). A compute clear: glClearNamedBufferData cost
// ~0.4 ms at 1080p on an H100, this a few microseconds.
layout(local_size_x = 256) in;
layout(std430, binding = kSsboVis) writeonly buffer Vis { uvec4 vis[]; };
layout(std430, binding = kSsboBigTris) writeonly buffer BigTris { uvec4 bigHeader; };
uniform uint uCount;  // uvec4s to clear
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i == 0u) bigHeader = uvec4(0u, uint(kRasterSlices), 1u, 0u);
    if (i < uCount) vis[i] = uvec4(kVisEmpty);
}
