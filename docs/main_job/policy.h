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
    -0.00596682914f, 0.00178234023f, -0.115792565f, -0.00893165823f, -0.00708475569f, -0.213155404f,
    -0.0463330746f, 0.481871247f, -0.00283311144f, -0.481265187f, -0.0452806465f, -0.000472472049f,
    -0.00262760022f, 0.00336399442f, 0.889875412f, -0.0344685689f, 0.00854517892f, -0.233487278f};
static const float quad_policy_obs_inv_std[QUAD_POLICY_OBS_DIM] = {
    1.06064939f, 1.05603886f, 1.27358496f, 1.28395021f, 1.29408526f, 1.1388756f,
    1.84909284f, 1.50541604f, 5.59697294f, 1.50433445f, 1.84947717f, 5.58171368f,
    5.60135078f, 5.57824659f, 2.63436937f, 0.27681455f, 0.287597805f, 0.378948569f};
static const float quad_policy_W0[4 * 18] = {
    -0.0641392171f, -0.172124758f, -0.93295753f, -0.0890235901f, -0.0148769859f, -0.667658448f,
    0.189412341f, 0.297287345f, 0.26816538f, 0.163735703f, 0.469498605f, -0.0323048495f,
    -0.197357878f, 0.213167429f, -0.287174523f, 0.568739653f, 0.618449211f, 0.507700741f,
    -0.41323179f, 0.351953238f, -0.41017437f, -0.270286232f, 0.2655572f, -0.251156718f,
    -1.09139395f, -0.123889506f, 0.2752451f, 0.0466256961f, -0.147401631f, -0.160519883f,
    0.323917687f, 0.744990051f, 0.329166532f, 1.19966769f, -0.885117352f, -0.975961745f,
    0.423878849f, 0.360256702f, -0.59308219f, 0.281613588f, 0.300144464f, -0.432339191f,
    -0.0520743616f, -0.231324181f, -0.113972895f, -0.306426018f, -0.0688692629f, -0.36647439f,
    0.801917315f, -0.381162494f, 0.232219219f, -1.24087596f, -1.03923929f, 0.0604979247f,
    0.178392828f, -0.262882322f, -0.431605548f, 0.162675738f, -0.233416498f, -0.225556463f,
    -0.583340645f, 0.21337606f, -0.167495027f, 0.496574074f, -0.967473567f, 0.0196104851f,
    -0.286257088f, -0.368367732f, 0.797456324f, -1.01021039f, 0.773390114f, -1.11938739f};
static const float quad_policy_b0[4] = {
    1.00699115f, 0.984048665f, 0.958449125f, 0.829495549f};
static const float quad_policy_W1[4 * 4] = {
    1.59579575f, -0.224584863f, -0.394643396f, -0.264879823f, -0.010926839f, 1.04665244f,
    0.0482531562f, -0.092043303f, 0.474724382f, -0.439689398f, 1.26534474f, -0.619791448f,
    0.101222306f, -0.233302206f, -0.143788576f, 1.32894564f};
static const float quad_policy_b1[4] = {
    -0.0561088063f, -0.999505222f, -0.213437811f, -0.936120927f};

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
