#version 450
// semgrasp's forward shader pack (sim/shaders/forward): one pass that shades as it
// rasterises, so the renderer needs no lookup table of image-based lighting (whose
// generation costs seconds on a software Vulkan driver at every process start).
// The uniform blocks are SAPIEN's interface for a camera pass (names and sets as its
// renderer fills them); the shading is ours.

layout(set = 0, binding = 0) uniform CameraBuffer {
  mat4 viewMatrix;
  mat4 projectionMatrix;
  mat4 viewMatrixInverse;
  mat4 projectionMatrixInverse;
  float width;
  float height;
} cameraBuffer;

layout(set = 1, binding = 0) uniform ObjectTransformBuffer {
  mat4 modelMatrix;
} objectTransformBuffer;

layout(set = 1, binding = 1) uniform ObjectDataBuffer {
  uvec4 segmentation;
  float transparency;
  int shadeFlat;
} objectDataBuffer;

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec3 tangent;
layout(location = 4) in vec3 bitangent;

layout(location = 0) out vec4 outPosition;  // camera space (metres)
layout(location = 1) out vec2 outUV;
layout(location = 2) out flat uvec4 outSeg;
layout(location = 3) out vec3 outNormal;    // camera space, unit

void main() {
  mat4 modelView = cameraBuffer.viewMatrix * objectTransformBuffer.modelMatrix;
  // primitives are scaled unevenly (a box is a scaled cube): normals need the inverse transpose
  outNormal = normalize(transpose(inverse(mat3(modelView))) * normal);
  outSeg = objectDataBuffer.segmentation;
  outUV = uv;
  outPosition = modelView * vec4(position, 1);
  gl_Position = cameraBuffer.projectionMatrix * outPosition;
}
