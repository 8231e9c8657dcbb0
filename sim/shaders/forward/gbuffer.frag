#version 450
// semgrasp's forward shader pack: see gbuffer.vert. Shading: the ambient light on the
// diffuse colour, plus for each directional light a Lambert term (albedo / pi: the light's
// emission is the irradiance of a surface facing it, as SAPIEN's lights) and a GGX lobe
// (Schlick's Fresnel from F0 = 4 % for dielectrics, the base colour for metals; Smith's
// masking in Schlick's form, k = (roughness + 1)^2 / 8), all in camera space.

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

layout(set = 2, binding = 0) uniform MaterialBuffer {
  vec4 emission;
  vec4 baseColor;
  float fresnel;
  float roughness;
  float metallic;
  float transmission;
  float ior;
  float transmissionRoughness;
  int textureMask;
  int padding1;
  vec4 textureTransforms[6];
} materialBuffer;

layout(set = 2, binding = 1) uniform sampler2D colorTexture;
layout(set = 2, binding = 2) uniform sampler2D roughnessTexture;
layout(set = 2, binding = 3) uniform sampler2D normalTexture;
layout(set = 2, binding = 4) uniform sampler2D metallicTexture;
layout(set = 2, binding = 5) uniform sampler2D emissionTexture;

struct PointLight {
  vec4 position;
  vec4 emission;
};

struct DirectionalLight {
  vec4 direction;
  vec4 emission;
};

struct SpotLight {
  vec4 position;
  vec4 direction;
  vec4 emission;
};

layout(set = 3, binding = 0) uniform SceneBuffer {
  vec4 ambientLight;
  DirectionalLight directionalLights[3];
  SpotLight spotLights[10];
  PointLight pointLights[10];
  SpotLight texturedLights[1];
} sceneBuffer;

layout(location = 0) in vec4 inPosition;
layout(location = 1) in vec2 inUV;
layout(location = 2) in flat uvec4 inSeg;
layout(location = 3) in vec3 inNormal;

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outPosition;
layout(location = 2) out uvec4 outSegmentation;

layout(constant_id = 0) const int NUM_DIRECTIONAL_LIGHTS = 3;  // set to the scene's count

const float PI = 3.14159265358979;

vec3 directLight(vec3 n, vec3 v, vec3 l, vec3 emission, vec3 diffuse, vec3 f0, float roughness) {
  float nl = dot(n, l);
  if (nl <= 0.0) {
    return vec3(0.0);
  }
  vec3 h = normalize(l + v);
  float nv = max(dot(n, v), 1e-4);
  float nh = max(dot(n, h), 0.0);
  float a2 = max(roughness * roughness * roughness * roughness, 1e-6);
  float d = a2 / (PI * pow(nh * nh * (a2 - 1.0) + 1.0, 2.0));
  float k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
  float g = nv / (nv * (1.0 - k) + k) * nl / (nl * (1.0 - k) + k);
  vec3 f = f0 + (1.0 - f0) * pow(1.0 - max(dot(h, v), 0.0), 5.0);
  vec3 specular = d * g * f / (4.0 * nv * nl);
  return emission * nl * (diffuse / PI * (1.0 - f) + specular);
}

void main() {
  outPosition = inPosition;
  outSegmentation = inSeg;
  vec4 albedo = materialBuffer.baseColor;
  if ((materialBuffer.textureMask & 1) != 0) {
    albedo = texture(colorTexture, inUV);
  }
  float metallic = clamp(materialBuffer.metallic, 0.0, 1.0);
  float roughness = clamp(materialBuffer.roughness, 0.05, 1.0);
  vec3 diffuse = albedo.rgb * (1.0 - metallic);
  vec3 f0 = mix(vec3(0.04), albedo.rgb, metallic);
  vec3 n = normalize(inNormal);
  vec3 v = normalize(-inPosition.xyz);
  if (dot(n, v) < 0.0) {
    n = -n;  // a face seen from behind (thin geometry)
  }
  vec3 color = sceneBuffer.ambientLight.rgb * albedo.rgb;
  for (int i = 0; i < NUM_DIRECTIONAL_LIGHTS; ++i) {
    vec3 l = -normalize(mat3(cameraBuffer.viewMatrix) * sceneBuffer.directionalLights[i].direction.xyz);
    color += directLight(n, v, l, sceneBuffer.directionalLights[i].emission.rgb, diffuse, f0, roughness);
  }
  // linear light to display values (gamma 2.2), as SAPIEN's own camera passes write "Color"
  outColor = vec4(pow(clamp(color + materialBuffer.emission.rgb, 0.0, 1.0), vec3(1.0 / 2.2)), albedo.a);
}
