/* quad_policy: policy exported by nasrl::deploy::export_c_header. Do not edit.
 *
 * Hidden layers: 4 (ReLU); output linear, clipped to [-1, 1].
 * Shape: 18 -> 4 -> 4
 * Parameters: 96 (float)
 * Flash (static const): 528 bytes = 384 bytes of weights and biases + 144 bytes of observation mean and 1/std (budget 1048576)
 * RAM (stack of quad_policy_act, 2 buffer(s) of 18 floats): 144 bytes (budget 196608)
 *
 * act = clip(MLP(clip((obs - mean) * inv_std, -OBS_CLIP, OBS_CLIP)), -1, 1)
 */
#ifndef QUAD_POLICY_H
#define QUAD_POLICY_H

#define QUAD_POLICY_OBS_DIM 18
#define QUAD_POLICY_ACT_DIM 4
#define QUAD_POLICY_OBS_CLIP 10.0f

static const float quad_policy_obs_mean[QUAD_POLICY_OBS_DIM] = {
    -0.0095569836f, -0.0258681737f, -0.192286864f, -0.0216073543f, -0.0245691147f, -0.245298311f,
    0.0908373445f, 0.325689882f, -0.00305153127f, -0.325598001f, 0.091339685f, -0.00318002189f,
    0.00223379675f, 0.00382878957f, 0.861311913f, -0.0629294068f, 0.0074910149f, -0.0940299332f};
static const float quad_policy_obs_inv_std[QUAD_POLICY_OBS_DIM] = {
    0.978167355f, 0.992503345f, 1.08837092f, 1.46642029f, 1.45907462f, 1.08327556f,
    1.68697691f, 1.40529883f, 5.98493767f, 1.40415967f, 1.68982065f, 5.95016146f,
    6.06785059f, 5.87194109f, 2.22519326f, 0.228390902f, 0.266406387f, 0.3580603f};
static const float quad_policy_W0[4 * 18] = {
    -0.330759823f, -0.332722664f, -0.512942255f, -0.209294856f, -0.166806549f, -0.299934477f,
    -0.0973425731f, 0.263544649f, 0.228751674f, 0.148030609f, 0.32317239f, 0.352903992f,
    -0.410543203f, 0.713579297f, 0.238473371f, 2.00321341f, 0.977117956f, 0.351581842f,
    -0.215495557f, 0.406773299f, -0.228891626f, -0.117927849f, 0.253691375f, -0.270010561f,
    -0.577634156f, 0.265319884f, 0.243912637f, -0.287149072f, -0.329864293f, -0.031511277f,
    0.513156056f, 0.385798931f, -0.136144027f, 0.984805405f, -1.02187812f, -0.703553438f,
    -0.10415978f, 0.304245085f, -0.454547018f, -0.0990064815f, 0.183773756f, -0.210820094f,
    0.746832728f, -0.156394854f, -0.0701870546f, 0.176933363f, 0.502075613f, -0.143324479f,
    0.431274831f, -0.145705193f, 0.406244963f, -0.323447704f, -1.79931736f, 1.04095447f,
    0.38900426f, -0.066904597f, -0.798220575f, 0.309538543f, -0.00107596384f, -0.523765624f,
    0.309651285f, -0.00953786727f, -0.0708106086f, -0.2990762f, -0.234585017f, 0.122739792f,
    -0.330952287f, -0.497281671f, 0.252746791f, -1.3646096f, 1.09993744f, -0.13466309f};
static const float quad_policy_b0[4] = {
    0.674031079f, 0.633837521f, 0.734817803f, 0.655655622f};
static const float quad_policy_W1[4 * 4] = {
    0.851723015f, -0.368703455f, 0.130544394f, 0.250884563f, 0.104303479f, 1.08914471f,
    -0.141461581f, -0.132835805f, -0.277089685f, -0.334192991f, 0.933745384f, 0.419345886f,
    -0.158408865f, 0.256796718f, -0.546071112f, 0.837090611f};
static const float quad_policy_b1[4] = {
    -0.580399394f, -0.547966957f, -0.511730313f, 0.0179069489f};

static inline void quad_policy_act(const float obs[QUAD_POLICY_OBS_DIM], float act[QUAD_POLICY_ACT_DIM]) {
  float a[18];
  float b[18];
  int i, j;
  for (i = 0; i < QUAD_POLICY_OBS_DIM; ++i) {
    const float z = (obs[i] - quad_policy_obs_mean[i]) * quad_policy_obs_inv_std[i];
    a[i] = z > QUAD_POLICY_OBS_CLIP ? QUAD_POLICY_OBS_CLIP : (z < -QUAD_POLICY_OBS_CLIP ? -QUAD_POLICY_OBS_CLIP : z);
  }
  /* layer 0: 18 -> 4, ReLU */
  for (i = 0; i < 4; ++i) {
    float sum = quad_policy_b0[i];
    for (j = 0; j < 18; ++j) sum += quad_policy_W0[i * 18 + j] * a[j];
    b[i] = sum > 0.0f ? sum : 0.0f;
  }
  /* layer 1: 4 -> 4, linear, clipped to [-1, 1] */
  for (i = 0; i < 4; ++i) {
    float sum = quad_policy_b1[i];
    for (j = 0; j < 4; ++j) sum += quad_policy_W1[i * 4 + j] * b[j];
    act[i] = sum > 1.0f ? 1.0f : (sum < -1.0f ? -1.0f : sum);
  }
}

#endif /* QUAD_POLICY_H */
