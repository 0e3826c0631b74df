// Perlin gradient noise in 3D (improved version: quintic fade), values in about [-1, 1],
// and a few octaves of it. Integer hashing, so no permutation texture is needed.
vec3 endocast_lattice_gradient(ivec3 c) {
  uint h = uint(c.x) * 73856093u ^ uint(c.y) * 19349663u ^ uint(c.z) * 83492791u;
  h = (h ^ (h >> 16)) * 2246822519u;
  h = (h ^ (h >> 13)) * 3266489917u;
  h ^= h >> 16;
  uvec3 bits = uvec3(h, h >> 10, h >> 20) & 1023u;
  return normalize(vec3(bits) / 511.5 - 1.0 + 1e-4);
}

float endocast_perlin(vec3 p) {
  ivec3 i = ivec3(floor(p));
  vec3 f = p - floor(p);
  vec3 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
  float n[8];
  for (int c = 0; c < 8; ++c) {
    ivec3 o = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    n[c] = dot(endocast_lattice_gradient(i + o), f - vec3(o));
  }
  float x0 = mix(mix(n[0], n[1], u.x), mix(n[2], n[3], u.x), u.y);
  float x1 = mix(mix(n[4], n[5], u.x), mix(n[6], n[7], u.x), u.y);
  return mix(x0, x1, u.z) * 1.4;
}

float endocast_fbm(vec3 p) {
  float sum = 0.0;
  float amplitude = 0.5;
  for (int octave = 0; octave < 4; ++octave) {
    sum += amplitude * endocast_perlin(p);
    p = p * 2.03 + vec3(17.1, 3.7, 9.2);
    amplitude *= 0.5;
  }
  return sum;
}
