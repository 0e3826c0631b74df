// The GPU formulation of the cubic B-spline (Sigg and Hadwiger, GPU Gems 2, ch. 20): per axis
// the four taps become two linear fetches at h0 = i - 1 + w1 / g0 and h1 = i + 1 + w3 / g1 with
// weights g0 = w0 + w1, g1 = w2 + w3, so a value costs 8 trilinear fetches and a gradient
// component 8 more. Second derivatives cannot use that trick (their weights give g0 = 2a - 1,
// zero at a = 0.5); instead f'' along an axis is exactly L(x - 1) - 2 L(x) + L(x + 1), where L is
// the linear interpolation along that axis: 12 fetches per diagonal entry, no division, finite
// everywhere. Mixed entries use derivative pairs on two axes: 8 fetches each.
// endocast_fetch_linear(p) is the hardware trilinear fetch at index position p (voxel centres
// at integers, clamp to edge). Shared C++/GLSL source: see kernels/shared_begin.inl.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/gpu_bspline.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(gpu_bspline_common,
ENDOCAST_FN void endocast_gpu_pairs(vec3 p, int order, ENDOCAST_OUT(vec3) ga, ENDOCAST_OUT(vec3) gb,
                                    ENDOCAST_OUT(vec3) ha, ENDOCAST_OUT(vec3) hb) {
  vec3 fl = floor(p);
  vec3 a = p - fl;
  for (int axis = 0; axis < 3; ++axis) {
    vec4 w = order == 0 ? endocast_bspline_w(a[axis]) : endocast_bspline_dw(a[axis]);
    ga[axis] = w.x + w.y;
    gb[axis] = w.z + w.w;
    ha[axis] = fl[axis] - real(1) + w.y / ga[axis];
    hb[axis] = fl[axis] + real(1) + w.w / gb[axis];
  }
}
ENDOCAST_FN real endocast_gpu_combine8(vec3 ga, vec3 gb, vec3 ha, vec3 hb) {
  real sum = real(0);
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) {
        vec3 q = vec3(i == 0 ? ha.x : hb.x, j == 0 ? ha.y : hb.y, k == 0 ? ha.z : hb.z);
        real w = (i == 0 ? ga.x : gb.x) * (j == 0 ? ga.y : gb.y) * (k == 0 ? ga.z : gb.z);
        sum += w * endocast_fetch_linear(q);
      }
    }
  }
  return sum;
}
ENDOCAST_FN real endocast_gpu_combine4(vec3 q, int axis, vec3 ga, vec3 gb, vec3 ha, vec3 hb) {
  int u = axis == 0 ? 1 : 0;
  int v = axis == 2 ? 1 : 2;
  real sum = real(0);
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      vec3 pos = q;
      pos[u] = i == 0 ? ha[u] : hb[u];
      pos[v] = j == 0 ? ha[v] : hb[v];
      sum += (i == 0 ? ga[u] : gb[u]) * (j == 0 ? ga[v] : gb[v]) * endocast_fetch_linear(pos);
    }
  }
  return sum;
}
ENDOCAST_FN vec3 endocast_gpu_pick(vec3 v, vec3 d, int axis_a, int axis_b) {
  vec3 r = v;
  r[axis_a] = d[axis_a];
  r[axis_b] = d[axis_b];
  return r;
}
)
ENDOCAST_SHARED_SOURCE(gpu_bspline_value,
ENDOCAST_FN real endocast_gpu_value(vec3 p) {
  vec3 ga;
  vec3 gb;
  vec3 ha;
  vec3 hb;
  endocast_gpu_pairs(p, 0, ga, gb, ha, hb);
  return endocast_gpu_combine8(ga, gb, ha, hb);
}
)
ENDOCAST_SHARED_SOURCE(gpu_bspline_gradient,
ENDOCAST_FN vec3 endocast_gpu_gradient(vec3 p) {
  vec3 ga;
  vec3 gb;
  vec3 ha;
  vec3 hb;
  vec3 da;
  vec3 db;
  vec3 ka;
  vec3 kb;
  endocast_gpu_pairs(p, 0, ga, gb, ha, hb);
  endocast_gpu_pairs(p, 1, da, db, ka, kb);
  vec3 g;
  for (int axis = 0; axis < 3; ++axis) {
    g[axis] = endocast_gpu_combine8(endocast_gpu_pick(ga, da, axis, axis), endocast_gpu_pick(gb, db, axis, axis),
                                    endocast_gpu_pick(ha, ka, axis, axis), endocast_gpu_pick(hb, kb, axis, axis));
  }
  return g;
}
)
ENDOCAST_SHARED_SOURCE(gpu_bspline_hessian,
ENDOCAST_FN mat3 endocast_gpu_hessian(vec3 p) {
  vec3 ga;
  vec3 gb;
  vec3 ha;
  vec3 hb;
  vec3 da;
  vec3 db;
  vec3 ka;
  vec3 kb;
  endocast_gpu_pairs(p, 0, ga, gb, ha, hb);
  endocast_gpu_pairs(p, 1, da, db, ka, kb);
  vec3 diagonal;
  for (int axis = 0; axis < 3; ++axis) {
    vec3 q = p;
    real sum = real(0);
    for (int s = -1; s <= 1; ++s) {
      q[axis] = p[axis] + real(s);
      sum += (s == 0 ? real(-2) : real(1)) * endocast_gpu_combine4(q, axis, ga, gb, ha, hb);
    }
    diagonal[axis] = sum;
  }
  real xy = endocast_gpu_combine8(endocast_gpu_pick(ga, da, 0, 1), endocast_gpu_pick(gb, db, 0, 1),
                                  endocast_gpu_pick(ha, ka, 0, 1), endocast_gpu_pick(hb, kb, 0, 1));
  real xz = endocast_gpu_combine8(endocast_gpu_pick(ga, da, 0, 2), endocast_gpu_pick(gb, db, 0, 2),
                                  endocast_gpu_pick(ha, ka, 0, 2), endocast_gpu_pick(hb, kb, 0, 2));
  real yz = endocast_gpu_combine8(endocast_gpu_pick(ga, da, 1, 2), endocast_gpu_pick(gb, db, 1, 2),
                                  endocast_gpu_pick(ha, ka, 1, 2), endocast_gpu_pick(hb, kb, 1, 2));
  return mat3(diagonal.x, xy, xz, xy, diagonal.y, yz, xz, yz, diagonal.z);
}
)
