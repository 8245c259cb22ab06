#version 300 es
// The view-dependent blend of `vdtm render` (src/render/compositor.cc, fitness.h), per pixel:
//   1. every photo: project the surface point, frame and side tests, thesis fitness penalty
//      D = |d x u_v| / |n . d| (continued by 2|d| - |d x u_v| past 90 degrees);
//   2. by increasing D, the photos that pass the depth-map visibility test and whose feather is
//      not 0, until their slot shares (SlotShare: min(1, feather / 0.5)) add up to k + 1;
//   3. ULR weights (1 - D / thresh) / max(D, epsilon) times the feather, with thresh where the
//      shares reach k + 1 (SlotThreshold; UlrThreshold's tie case), colour blended in linear light.
// Photos are sampled bilinearly at their full exported size, each tap decoded from sRGB and
// premultiplied by its feather (SampleLevel); mip-maps for minified photos are not used.
precision highp float;
precision highp int;
precision highp sampler2DArray;
precision highp sampler2D;

uniform sampler2DArray uColor;    // SRGB8: texelFetch decodes to linear
uniform sampler2DArray uFeather;  // R8
uniform sampler2DArray uDepth;    // DEPTH_COMPONENT32F: z / far
// Per photo 5 vectors: the rows of P = K [R | t] (pixels, local frame), (centre, far), (width,
// height, focal, bias per depth). kMaxPhotos is set by the viewer to the site's photo count.
layout(std140) uniform Cameras { vec4 uCam[5 * kMaxPhotos]; };
uniform int uCount;
uniform int uK;
uniform float uEpsilon;
uniform float uFullSlot;
uniform bool uThesis;
uniform vec3 uEye;
uniform int uMode;                // 0 colour, 1 top photo, 2 photo count, 3 ids (read back)
uniform vec4 uHole;               // colour of surface pixels no photo sees
uniform float uFar;

in vec3 vPosition;
in float vDepth;
flat in vec3 vNormal;
out vec4 outColor;

const int kMaxSelected = 16;
const float kMaxTanIncidence = 20.0;
const float kInf = 1e30;

vec4 Tap(int x, int y, int layer, float weight) {
  ivec3 at = ivec3(x, y, layer);
  float a = weight * texelFetch(uFeather, at, 0).r;
  return vec4(texelFetch(uColor, at, 0).rgb * a, a);
}

vec4 SampleBilinear(int layer, float u, float v, int w, int h) {
  float x = u - 0.5, y = v - 0.5;
  float fx0 = floor(x), fy0 = floor(y);
  float ax = x - fx0, ay = y - fy0;
  int x0 = clamp(int(fx0), 0, w - 1), x1 = clamp(int(fx0) + 1, 0, w - 1);
  int y0 = clamp(int(fy0), 0, h - 1), y1 = clamp(int(fy0) + 1, 0, h - 1);
  return Tap(x0, y0, layer, (1.0 - ax) * (1.0 - ay)) + Tap(x1, y0, layer, ax * (1.0 - ay)) +
         Tap(x0, y1, layer, (1.0 - ax) * ay) + Tap(x1, y1, layer, ax * ay);
}

vec3 SrgbFromLinear(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

vec3 Hue(int id) {
  float h = fract(float(id) * 0.618034);
  return clamp(abs(mod(h * 6.0 + vec3(0.0, 4.0, 2.0), 6.0) - 3.0) - 1.0, 0.0, 1.0);
}

void main() {
  vec3 p = vPosition;
  vec3 n = normalize(vNormal);
  vec3 vr = normalize(p - uEye);
  float n_dot_v = dot(n, vr);

  // Step 1: the visible photos, sorted by penalty (ties keep photo order, as the renderer's
  // stable insertion does); their samples are taken in step 2 only as far as the walk goes.
  float pen[kMaxSelected];
  vec2 uv[kMaxSelected];
  int id[kMaxSelected];
  int selected = 0;
  for (int j = 0; j < uCount; ++j) {
    vec4 r0 = uCam[5 * j], r1 = uCam[5 * j + 1], r2 = uCam[5 * j + 2];
    vec4 cf = uCam[5 * j + 3];  // centre, far
    vec4 sz = uCam[5 * j + 4];  // width, height, focal, bias per depth
    vec4 ph = vec4(p, 1.0);
    float hx = dot(r0, ph), hy = dot(r1, ph), hz = dot(r2, ph);
    vec3 d = p - cf.xyz;
    float nd = dot(n, d);
    if (!(hz > 0.0 && hx >= 0.0 && hy >= 0.0 && hx <= sz.x * hz && hy <= sz.y * hz &&
          nd * n_dot_v > 0.0)) continue;
    float sin_len = length(cross(d, vr));
    float cos_len = dot(d, vr);
    float penalty;
    if (uThesis) {
      penalty = (cos_len >= 0.0 ? sin_len : 2.0 * length(d) - sin_len) / abs(nd);
    } else {
      penalty = atan(sin_len, cos_len);
    }
    float u = hx / hz, v = hy / hz;
    int w = int(sz.x), h = int(sz.y);
    // Visibility: the depth map's nearest texel within a bias that grows with depth and slope.
    float d2 = dot(d, d);
    float tan_incidence = sqrt(max(0.0, d2 - nd * nd)) / abs(nd);
    float seen = texelFetch(uDepth, ivec3(clamp(int(u), 0, w - 1), clamp(int(v), 0, h - 1), j), 0).r;
    if (seen >= 1.0) continue;
    float tolerance = hz * sz.w * (1.0 + min(tan_incidence, kMaxTanIncidence));
    if (abs(seen * cf.w - hz) > tolerance) continue;
    if (selected == kMaxSelected && penalty >= pen[kMaxSelected - 1]) continue;
    int at = selected < kMaxSelected ? selected++ : kMaxSelected - 1;
    while (at > 0 && pen[at - 1] > penalty) {
      pen[at] = pen[at - 1];
      uv[at] = uv[at - 1];
      id[at] = id[at - 1];
      --at;
    }
    pen[at] = penalty;
    uv[at] = vec2(u, v);
    id[at] = j;
  }

  // Step 2: by increasing penalty, the photos whose feather is not 0, until their slot shares
  // reach k + 1.
  float needed = float(uK + 1);
  float mass = 0.0;
  int used = 0;
  float upen[kMaxSelected];
  float share[kMaxSelected];
  vec4 texel[kMaxSelected];
  int uid[kMaxSelected];
  for (int q = 0; q < selected; ++q) {
    int j = id[q];
    vec4 sz = uCam[5 * j + 4];
    float u = uv[q].x, v = uv[q].y;
    vec4 t = SampleBilinear(j, u, v, int(sz.x), int(sz.y));
    float edge = min(min(u, sz.x - u), min(v, sz.y - v));
    if (edge < 0.5) t *= 2.0 * max(edge, 0.0);
    if (!(t.a > 0.0)) continue;  // masked or outside: the next photo serves
    upen[used] = pen[q];
    share[used] = min(1.0, t.a / uFullSlot);
    texel[used] = t;
    uid[used] = j;
    mass += share[used];
    ++used;
    if (mass >= needed) break;
  }

  // Step 3: ULR weights with the threshold where the shares reach k + 1.
  float thresh = kInf;
  if (used > 0) {
    float last = upen[used - 1];
    float before = used >= 2 ? upen[used - 2] : 0.0;
    float slot = mass >= needed
                     ? before + (last - before) * (needed - (mass - share[used - 1])) / share[used - 1]
                     : last * needed / mass;
    thresh = slot > upen[0] ? slot : kInf;
  }
  vec3 sum = vec3(0.0);
  float total = 0.0, top_weight = 0.0;
  int top = -1, count = 0;
  for (int q = 0; q < used; ++q) {
    float falloff = thresh >= kInf ? 1.0 : 1.0 - upen[q] / thresh;
    float weight = falloff > 0.0 ? texel[q].a * falloff / max(upen[q], uEpsilon) : 0.0;
    if (!(weight > 0.0)) continue;
    sum += (weight / texel[q].a) * texel[q].rgb;
    total += weight;
    ++count;
    if (weight > top_weight) {
      top_weight = weight;
      top = uid[q];
    }
  }
  gl_FragDepth = clamp(vDepth / uFar, 0.0, 1.0);
  if (uMode == 3) {
    outColor = vec4(float(top + 1) / 255.0, float(count) / 255.0, 0.0, 1.0);
  } else if (!(total > 0.0)) {
    outColor = uHole;
  } else if (uMode == 1) {
    outColor = vec4(Hue(top) * (0.35 + 0.65 * top_weight / total), 1.0);
  } else if (uMode == 2) {
    float c = float(count) / float(uK + 1);
    outColor = vec4(c, 1.0 - abs(2.0 * c - 1.0), 1.0 - c, 1.0);
  } else {
    outColor = vec4(SrgbFromLinear(sum / total), 1.0);
  }
}
