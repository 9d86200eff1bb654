#ifndef RFPT_ACCUMULATE_GLSL
#define RFPT_ACCUMULATE_GLSL
// Kahan-compensated running sum: the mean (sum - comp) / count stays accurate past 10^6
// samples, where a plain float running mean drifts. `precise` forbids the compiler from
// contracting or reassociating the compensation away.
void accumulate_sample(inout AccumPixel a, vec3 x) {
  precise vec3 y = x - a.comp.xyz;
  precise vec3 t = a.sum.xyz + y;
  precise vec3 c = (t - a.sum.xyz) - y;
  a.comp.xyz = c;
  a.sum.xyz = t;
  a.sum.w += 1.0;
  a.sum_sq.xyz += x * x;
}
#endif
