// SPDX-License-Identifier: Apache-2.0
// KinChain (kinematics.hpp) over a block of scans at a time, for any
// number of links: the scans in the inner loop, so it vectorizes across
// them. A joint is a few passes over the block; the chain's shape (which
// joints sit on a flexible tip, which are turned, pinned, revolute or
// prismatic) is known when it is made and chooses each pass's template
// arguments, so no loop has a branch in it. Exp(r) takes both of
// exp_coef's forms and a select per scan, or, where small() says every tip
// of the block turns less than 31 mrad (|r|^2 < 1e-3, exp_coef's own
// test: every block of a real arm), its series alone. The exact variant's
// rotation vector (rotation_between) is its series over the whole block,
// redone scan by scan only where a scan turned too far for it. The whole
// block, joint trigonometry included, runs in the CPU's widest kernels.
//
// The same bits as KinChain, scan for scan: the same operations in the
// same order. Eigen (without its own SIMD packets, as the chain plugin
// builds it) sums three products as x0 + (x1 + x2), in a matrix product,
// a matrix times a vector, a dot product and a squared norm; the helpers
// below do the same. test_kin_block checks both variants bit for bit on
// the repository's arms and random ones, in every kernel copy the CPU runs.
#pragma once

#include <strainflow/channels.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/simd.hpp>

#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <vector>

#if defined(__GNUC__)
#define SF_KIN_ALWAYS __attribute__((always_inline))
#else
#define SF_KIN_ALWAYS
#endif
#define SF_KIN_INLINE inline SF_KIN_ALWAYS

namespace sf::est {

namespace lane {

struct V {
  double x, y, z;
};
// Column-major, as Eigen's: m[i + 3 * j] is row i, column j.
struct M {
  double m[9];
};

SF_KIN_INLINE double sum3(double a, double b, double c) { return a + (b + c); }
SF_KIN_INLINE V add(const V& a, const V& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
SF_KIN_INLINE V sub(const V& a, const V& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
SF_KIN_INLINE V scale(const V& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
SF_KIN_INLINE double dot(const V& a, const V& b) { return sum3(a.x * b.x, a.y * b.y, a.z * b.z); }
SF_KIN_INLINE V cross(const V& a, const V& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
SF_KIN_INLINE V mul(const M& a, const V& v) {
  const double* m = a.m;
  return {sum3(m[0] * v.x, m[3] * v.y, m[6] * v.z), sum3(m[1] * v.x, m[4] * v.y, m[7] * v.z),
          sum3(m[2] * v.x, m[5] * v.y, m[8] * v.z)};
}
SF_KIN_INLINE M mul(const M& a, const M& b) {
  M r;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      r.m[i + 3 * j] = sum3(a.m[i] * b.m[3 * j], a.m[i + 3] * b.m[3 * j + 1], a.m[i + 6] * b.m[3 * j + 2]);
  return r;
}
SF_KIN_INLINE M identity() { return {{1, 0, 0, 0, 1, 0, 0, 0, 1}}; }
inline M of(const Mat3& a) {
  M r;
  for (int k = 0; k < 9; ++k) r.m[k] = a.data()[k];
  return r;
}
inline V of(const Vec3& a) { return {a.x(), a.y(), a.z()}; }

// exp_matrix (kinematics.hpp): Small, by exp_coef's series (the caller
// knows every |w|^2 < 1e-3); else both of exp_coef's forms and a select.
template <bool Small>
SF_KIN_INLINE M exp_m(const V& w) {
  const double t2 = sum3(w.x * w.x, w.y * w.y, w.z * w.z);
  const ExpCoef k = Small ? exp_coef<true>(t2) : exp_coef_any(t2);
  const double xx = w.x * w.x, yy = w.y * w.y, zz = w.z * w.z;
  const double xy = w.x * w.y, xz = w.x * w.z, yz = w.y * w.z;
  return {{1 - k.b * (yy + zz), k.b * xy + k.a * w.z, k.b * xz - k.a * w.y,  // column 0
           k.b * xy - k.a * w.z, 1 - k.b * (xx + zz), k.b * yz + k.a * w.x,  // column 1
           k.b * xz + k.a * w.y, k.b * yz - k.a * w.x, 1 - k.b * (xx + yy)}};
}
// axis_rotation (kinematics.hpp) from the angle's sine and cosine.
SF_KIN_INLINE M axis_rot(const V& a, double s, double c) {
  const double v = 1 - c;
  return {{c + v * a.x * a.x, v * a.x * a.y + s * a.z, v * a.x * a.z - s * a.y,  // column 0
           v * a.x * a.y - s * a.z, c + v * a.y * a.y, v * a.y * a.z + s * a.x,  // column 1
           v * a.x * a.z + s * a.y, v * a.y * a.z - s * a.x, c + v * a.z * a.z}};
}

SF_KIN_INLINE M load(double* const* c, uint32_t i) {
  M r;
  for (int k = 0; k < 9; ++k) r.m[k] = c[k][i];
  return r;
}
SF_KIN_INLINE void store(double* const* c, uint32_t i, const M& r) {
  for (int k = 0; k < 9; ++k) c[k][i] = r.m[k];
}
SF_KIN_INLINE V load3(const double* const* c, uint32_t i) { return {c[0][i], c[1][i], c[2][i]}; }
// What a pinned joint keeps of a tip rotation w: all but its component
// about the pin's unit axis a (kinematics.hpp: r - r.dot(drop) * drop).
SF_KIN_INLINE V unpinned(const V& w, const V& a) { return sub(w, scale(a, dot(w, a))); }
// A flexible link's tip displacement and rotation, from its six columns.
SF_KIN_INLINE V tip_d(const double* const* t, uint32_t i) {
  return {t[sf::channels::kTipU][i], t[sf::channels::kTipV][i], t[sf::channels::kTipW][i]};
}
SF_KIN_INLINE V tip_w(const double* const* t, uint32_t i) {
  return {t[sf::channels::kTipTx][i], t[sf::channels::kTipTy][i], t[sf::channels::kTipTz][i]};
}
SF_KIN_INLINE void store3(double* const* c, uint32_t i, const V& v) {
  c[0][i] = v.x;
  c[1][i] = v.y;
  c[2][i] = v.z;
}

}  // namespace lane

class KinBlock {
 public:
  // At most `capacity` scans a block.
  KinBlock(const KinChain& c, uint32_t capacity);

  // Every tip rotation of the block (and every pinned joint's share of it)
  // small enough for Exp's series alone: then run<Exact, true> may be used.
  // `tips`: per flexible link, its six tip columns in sf::channels' order.
  SF_KIN_INLINE bool small(uint32_t n, const double* const* tips) const;

  // A block (at most `capacity` scans) as the chain stage runs it, in
  // `level`'s kernels (strainflow/simd.hpp): angles(), run() (with the
  // series alone where small() allows it) and, exact, finish(). `q`: the
  // moving joints' columns; `out`: the EECP, its deflection, its rotation
  // (three columns each) and every joint's origin (three each), as the
  // chain stage lists them; `strokes`: the actuators' stroke columns, in
  // the chain's order (KinChain::add_actuator), when it has any.
  void block(sf::simd::Level level, bool exact, uint32_t n, const double* const* inputs, const double* const* tips,
             double* const* out, const double* const* strokes = nullptr) {
    const double* const* q = moving_columns(n, inputs);
    if (!exact)
      sf::simd::run(level, [&]() SF_KERNEL { return run<false>(n, q, tips, strokes, out); });
    else
      sf::simd::run(level, [&]() SF_KERNEL {
        small(n, tips) ? run<true, true>(n, q, tips, strokes, out) : run<true, false>(n, q, tips, strokes, out);
        return finish(n, out);
      });
  }

 private:
  // Each moving joint's column: its input's, or a mimic's own, computed
  // from its master's (KinChain::value).
  const double* const* moving_columns(uint32_t n, const double* const* inputs) {
    for (const Step& s : steps_) {
      if (s.moving < 0) continue;
      if (s.input >= 0) {
        q_[static_cast<size_t>(s.moving)] = inputs[s.input];
        continue;
      }
      double* __restrict v = col(mimic_first_ + static_cast<size_t>(s.mimic));
      const double* __restrict m = inputs[s.master];
      for (uint32_t i = 0; i < n; ++i) v[i] = s.mult * m[i] + s.add;
      q_[static_cast<size_t>(s.moving)] = v;
    }
    return q_.data();
  }

  // The block's joint trigonometry (sincos_fast, a loop that vectorizes),
  // and each actuated joint's turn (actuator_dphi, scan by scan: libm's
  // trigonometry, as KinChain's) and the trigonometry of its angle plus it.
  SF_KIN_INLINE void angles(uint32_t n, const double* const* q, const double* const* strokes);

  // Exact leaves the rotation to finish().
  template <bool Exact, bool Small = false>
  SF_KIN_INLINE void run(uint32_t n, const double* const* q, const double* const* tips, const double* const* strokes,
                         double* const* out);

  // The exact variant's rotation vector: the deflected EECP frame against
  // the nominal one (rotation_between, as KinChain): by the series over the
  // block, then again scan by scan for any scan that is not small.
  SF_KIN_INLINE void finish(uint32_t n, double* const* out) const;

  struct Step {
    int flex = -1;  // the flexible link whose tip carries this joint, or -1
    bool off_zero = false, drop_zero = true, turned = false;
    KinJoint::Type type = KinJoint::kFixed;
    int moving = -1;              // its index among the moving joints
    int input = -1;               // its input's (a moving joint but a mimic), or -1
    int mimic = -1, master = -1;  // a mimic: its index among them, its master's input
    double mult = 1, add = 0;     // and its value's multiplier and offset
    int driven = -1;              // its index among the actuated joints, or -1
    lane::V p0{}, off{}, drop{}, axis{}, tip{};
    lane::M r0{};
  };
  // Flexible link `flex`'s six tip columns among `tips`.
  static SF_KIN_INLINE const double* const* tip_of(const double* const* tips, int flex) {
    return tips + sf::channels::kTipQuantities * static_cast<size_t>(flex);
  }
  std::vector<Step> steps_;
  std::vector<const double*> q_;  // each moving joint's column (moving_columns)
  size_t mimic_first_ = 0;        // the first scratch column of the mimics' values
  Step eecp_;                     // the EECP as a step: its offset in p0, carried by eecp_flex
  std::vector<KinActuator> act_;
  size_t trig_driven_ = 0;  // the first scratch column of the actuated joints' turn, sine, cosine
  uint32_t stride_;
  std::vector<double> scratch_;
  double* col(size_t k) { return scratch_.data() + k * stride_; }
  const double* col(size_t k) const { return scratch_.data() + k * stride_; }
  // The scratch's columns, by role.
  struct Cols {
    double* r[9];   // the frame
    double* p[3];   // its origin
    double* nr[9];  // exact: the nominal frame; superposition: A (0-2) and B (3-5)
    double* np[3];  // exact: the nominal origin
    double* tu[9];  // exact: a tip's turn; then the EECP's frame
    double* at[3];  // exact: where a tip puts the next joint (or the EECP)
  };
  Cols cols_{};
  // The passes over a block (kin_block.hpp's definitions below).
  template <bool Exact>
  SF_KIN_INLINE void start(uint32_t n);
  template <bool Small, bool OffZero, bool DropZero>
  SF_KIN_INLINE void tip_exact(const Step& s, uint32_t n, const double* const* t);
  template <bool Small>
  SF_KIN_INLINE void tip_exact(const Step& s, uint32_t n, const double* const* t);
  template <bool DropZero>
  SF_KIN_INLINE void tip_sup(const Step& s, uint32_t n, const double* const* t);
  template <bool FromTip, bool Turned>
  SF_KIN_INLINE void advance(const Step& s, uint32_t n);
  template <bool Turned>
  SF_KIN_INLINE void nominal(const Step& s, uint32_t n);
  template <bool Exact, int Type, bool Driven = false>
  SF_KIN_INLINE void move(const Step& s, uint32_t n, const double* const* q, double* const* jo);
  template <bool FromTip>
  SF_KIN_INLINE void eecp_exact(uint32_t n, double* const* out);
  SF_KIN_INLINE void eecp_sup(uint32_t n, double* const* out);

  // Scratch columns: R (9), P (3), NR or A+B (9), NP (3), a tip's turn
  // and then the EECP's frame (9), a tip's point (3), then sine and cosine
  // per moving joint, then turn, sine and cosine per actuated joint.
  static constexpr size_t kR = 0, kP = 9, kN = 12, kNP = 21, kRe = 24, kAt = 33, kTrig = 36;
};

inline KinBlock::KinBlock(const KinChain& c, uint32_t capacity) : stride_(capacity + 8) {
  const auto step_of = [&](int flex, const Vec3& local, const Vec3& drop) {
    Step s;
    s.flex = flex;
    s.p0 = lane::of(local);
    if (flex >= 0) {
      const Vec3 tip(c.flex_[static_cast<size_t>(flex)].length, 0, 0);
      s.tip = lane::of(tip);
      const Vec3 off = local - tip;
      s.off = lane::of(off);
      s.off_zero = off.isZero();
    }
    s.drop_zero = drop.isZero();
    s.drop = lane::of(drop);
    return s;
  };
  int moving = 0, driven = 0, input = 0, mimics = 0;
  for (const KinJoint& j : c.joints_) {
    Step s = step_of(j.on_flex, j.p0, j.drop);
    s.turned = j.turned;
    s.r0 = lane::of(j.r0);
    s.type = j.type;
    s.axis = lane::of(j.axis);
    if (j.type != KinJoint::kFixed) {
      s.moving = moving++;
      if (j.master >= 0)
        s.mimic = mimics++, s.master = j.master, s.mult = j.mult, s.add = j.off;
      else
        s.input = input++;
    }
    if (j.actuated) s.driven = driven++;
    steps_.push_back(s);
  }
  eecp_ = step_of(c.eecp_flex_, c.eecp_, Vec3::Zero());
  act_ = c.act_;
  q_.assign(static_cast<size_t>(moving), nullptr);
  trig_driven_ = kTrig + 2 * static_cast<size_t>(moving);
  mimic_first_ = trig_driven_ + 3 * static_cast<size_t>(driven);
  scratch_.assign((mimic_first_ + static_cast<size_t>(mimics)) * stride_, 0.0);
  for (size_t k = 0; k < 9; ++k) cols_.r[k] = col(kR + k), cols_.nr[k] = col(kN + k), cols_.tu[k] = col(kRe + k);
  for (size_t k = 0; k < 3; ++k) cols_.p[k] = col(kP + k), cols_.np[k] = col(kNP + k), cols_.at[k] = col(kAt + k);
}

SF_KIN_INLINE bool KinBlock::small(uint32_t n, const double* const* tips) const {
  int large = 0;  // a NaN counts
  const auto check = [&](const Step& s) {
    if (s.flex < 0) return;
    const double* const* t = tip_of(tips, s.flex);
    for (uint32_t i = 0; i < n; ++i) {
      const lane::V w = lane::tip_w(t, i);
      large += !(lane::dot(w, w) < kExpSeriesT2);
      if (!s.drop_zero) {
        const lane::V wd = lane::unpinned(w, s.drop);
        large += !(lane::dot(wd, wd) < kExpSeriesT2);
      }
    }
  };
  for (const Step& s : steps_) check(s);
  check(eecp_);
  return large == 0;
}

#if defined(__GNUC__) && !defined(__clang__)
#define SF_KIN_IVDEP _Pragma("GCC ivdep")  // the columns never overlap
#else
#define SF_KIN_IVDEP
#endif

SF_KIN_INLINE void KinBlock::angles(uint32_t n, const double* const* q, const double* const* strokes) {
  for (const Step& s : steps_) {
    if (s.type != KinJoint::kRevolute) continue;
    const double* __restrict a = q[s.moving];
    double* __restrict sn = col(kTrig + 2 * static_cast<size_t>(s.moving));
    double* __restrict cs = sn + stride_;
    SF_KIN_IVDEP
    for (uint32_t i = 0; i < n; ++i) sincos_fast(a[i], sn[i], cs[i]);
    if (s.driven < 0) continue;
    // KinChain::actuator_turn's sum, in its order.
    double* __restrict t = col(trig_driven_ + 3 * static_cast<size_t>(s.driven));
    double* __restrict dsn = t + stride_;
    double* __restrict dcs = dsn + stride_;
    for (uint32_t i = 0; i < n; ++i) t[i] = 0;
    for (size_t k = 0; k < act_.size(); ++k) {
      if (act_[k].moving != static_cast<size_t>(s.input)) continue;  // (KinChain's input index)
      const double* __restrict st = strokes[k];
      for (uint32_t i = 0; i < n; ++i) t[i] = t[i] + actuator_dphi(act_[k].geometry, a[i], st[i]);
    }
    SF_KIN_IVDEP
    for (uint32_t i = 0; i < n; ++i) sincos_fast(a[i] + t[i], dsn[i], dcs[i]);
  }
}

// A joint is a few passes over the block, each a loop with no branch (the
// joint's shape is in the passes' template arguments), so each vectorizes.
// Each pass reads the scratch's column pointers into a local copy first.

template <bool Exact>
SF_KIN_INLINE void KinBlock::start(uint32_t n) {
  using namespace lane;
  const Cols c = cols_;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    store(c.r, i, identity());
    store3(c.p, i, V{0, 0, 0});
    if constexpr (Exact) {
      store(c.nr, i, identity());
      store3(c.np, i, V{0, 0, 0});
    } else {
      store3(c.nr, i, V{0, 0, 0});
      store3(c.nr + 3, i, V{0, 0, 0});
    }
  }
}

// Exact: where the tip puts the step's point (into at) and the frame's
// turn beyond it (into tu): kinematics.hpp's tip_carry.
template <bool Small, bool OffZero, bool DropZero>
SF_KIN_INLINE void KinBlock::tip_exact(const Step& s, uint32_t n, const double* const* t) {
  using namespace lane;
  const Cols c = cols_;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const V d = tip_d(t, i), w = tip_w(t, i);
    const M full = exp_m<Small>(w);
    const V base = add(s.tip, d);
    if constexpr (DropZero)
      store(c.tu, i, full);
    else
      store(c.tu, i, exp_m<Small>(unpinned(w, s.drop)));
    if constexpr (OffZero)
      store3(c.at, i, base);
    else
      store3(c.at, i, add(base, mul(full, s.off)));
  }
}
template <bool Small>
SF_KIN_INLINE void KinBlock::tip_exact(const Step& s, uint32_t n, const double* const* t) {
  if (s.off_zero)
    s.drop_zero ? tip_exact<Small, true, true>(s, n, t) : tip_exact<Small, true, false>(s, n, t);
  else
    s.drop_zero ? tip_exact<Small, false, true>(s, n, t) : tip_exact<Small, false, false>(s, n, t);
}

// Superposition: what the step's link adds to A and B (kinematics.hpp's carry).
template <bool DropZero>
SF_KIN_INLINE void KinBlock::tip_sup(const Step& s, uint32_t n, const double* const* t) {
  using namespace lane;
  const Cols c = cols_;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const M rot = load(c.r, i);
    const V pos = load3(c.p, i);
    const V d = tip_d(t, i), w = tip_w(t, i);
    const V tip = add(pos, mul(rot, s.tip));
    const V j = add(pos, mul(rot, s.p0));
    const V dd = mul(rot, d), rf = mul(rot, w);
    V rp = rf;
    if constexpr (!DropZero) rp = mul(rot, unpinned(w, s.drop));
    store3(c.nr, i, add(load3(c.nr, i), sub(add(dd, cross(rf, sub(j, tip))), cross(rp, j))));
    store3(c.nr + 3, i, add(load3(c.nr + 3, i), rp));
  }
}

// pos += rot * x, rot = rot * t (* r0): x and t from the tip's pass, or the
// step's own offset.
template <bool FromTip, bool Turned>
SF_KIN_INLINE void KinBlock::advance(const Step& s, uint32_t n) {
  using namespace lane;
  const Cols c = cols_;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    M rot = load(c.r, i);
    V pos = load3(c.p, i);
    if constexpr (FromTip) {
      pos = add(pos, mul(rot, load3(c.at, i)));
      const M t = mul(rot, load(c.tu, i));
      rot = Turned ? mul(t, s.r0) : t;
    } else {
      pos = add(pos, mul(rot, s.p0));
      if constexpr (Turned) rot = mul(rot, s.r0);
    }
    store(c.r, i, rot);
    store3(c.p, i, pos);
  }
}

// The nominal frame (exact only): npos += nrot * p0, nrot = nrot * r0.
template <bool Turned>
SF_KIN_INLINE void KinBlock::nominal(const Step& s, uint32_t n) {
  using namespace lane;
  const Cols c = cols_;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const M nrot = load(c.nr, i);
    store3(c.np, i, add(load3(c.np, i), mul(nrot, s.p0)));
    if constexpr (Turned) store(c.nr, i, mul(nrot, s.r0));
  }
}

// The joint's origin into its output columns, then its own motion.
// Driven (an actuated revolute joint): exact, the deflected frame turns by
// the angle plus the actuators' turn, the nominal by the angle; first
// order, the turn about the joint's axis joins A and B (KinChain's).
template <bool Exact, int Type, bool Driven>
SF_KIN_INLINE void KinBlock::move(const Step& s, uint32_t n, const double* const* q, double* const* jo) {
  using namespace lane;
  const Cols c = cols_;
  const double* sn = col(kTrig + 2 * static_cast<size_t>(std::max(s.moving, 0)));
  const double* cs = sn + stride_;
  const double* dt = Driven ? col(trig_driven_ + 3 * static_cast<size_t>(s.driven)) : nullptr;
  const double* dsn = Driven ? dt + stride_ : nullptr;
  const double* dcs = Driven ? dsn + stride_ : nullptr;
  const double* qv = s.moving >= 0 ? q[s.moving] : nullptr;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const M rot = load(c.r, i);
    const V pos = load3(c.p, i);
    if constexpr (Exact)
      store3(jo, i, pos);
    else
      store3(jo, i, add(add(pos, load3(c.nr, i)), cross(load3(c.nr + 3, i), pos)));
    if constexpr (Type == KinJoint::kRevolute) {
      const M t = axis_rot(s.axis, sn[i], cs[i]);
      if constexpr (Exact) {
        store(c.r, i, mul(rot, Driven ? axis_rot(s.axis, dsn[i], dcs[i]) : t));
        store(c.nr, i, mul(load(c.nr, i), t));
      } else {
        if constexpr (Driven) {
          const V w = scale(mul(rot, s.axis), dt[i]);
          store3(c.nr, i, sub(load3(c.nr, i), cross(w, pos)));
          store3(c.nr + 3, i, add(load3(c.nr + 3, i), w));
        }
        store(c.r, i, mul(rot, t));
      }
    } else if constexpr (Type == KinJoint::kPrismatic) {
      const V step = scale(s.axis, qv[i]);
      store3(c.p, i, add(pos, mul(rot, step)));
      if constexpr (Exact) store3(c.np, i, add(load3(c.np, i), mul(load(c.nr, i), step)));
    }
  }
}

// The EECP, exact: its place and deflection, and its frame into tu.
template <bool FromTip>
SF_KIN_INLINE void KinBlock::eecp_exact(uint32_t n, double* const* out) {
  using namespace lane;
  const Cols c = cols_;
  const V e = eecp_.p0;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const M rot = load(c.r, i);
    const V pos = load3(c.p, i);
    V pe;
    if constexpr (FromTip) {
      pe = add(pos, mul(rot, load3(c.at, i)));
      store(c.tu, i, mul(rot, load(c.tu, i)));
    } else {
      pe = add(pos, mul(rot, e));
      store(c.tu, i, rot);
    }
    const V npe = add(load3(c.np, i), mul(load(c.nr, i), e));
    store3(out, i, pe);
    store3(out + 3, i, sub(pe, npe));
  }
}

// The EECP, first order: its place, deflection and rotation.
SF_KIN_INLINE void KinBlock::eecp_sup(uint32_t n, double* const* out) {
  using namespace lane;
  const Cols c = cols_;
  const V e = eecp_.p0;
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    const V pe = add(load3(c.p, i), mul(load(c.r, i), e));
    const V b = load3(c.nr + 3, i);
    const V defl = add(load3(c.nr, i), cross(b, pe));
    store3(out, i, add(pe, defl));
    store3(out + 3, i, defl);
    store3(out + 6, i, b);
  }
}

template <bool Exact, bool Small>
SF_KIN_INLINE void KinBlock::run(uint32_t n, const double* const* q, const double* const* tips,
                                 const double* const* strokes, double* const* out) {
  angles(n, q, strokes);
  start<Exact>(n);
  for (size_t k = 0; k < steps_.size(); ++k) {
    const Step& s = steps_[k];
    const bool tip = s.flex >= 0;
    if constexpr (Exact) {
      if (tip) {
        tip_exact<Small>(s, n, tip_of(tips, s.flex));
        s.turned ? advance<true, true>(s, n) : advance<true, false>(s, n);
      } else {
        s.turned ? advance<false, true>(s, n) : advance<false, false>(s, n);
      }
      s.turned ? nominal<true>(s, n) : nominal<false>(s, n);
    } else {
      if (tip) s.drop_zero ? tip_sup<true>(s, n, tip_of(tips, s.flex)) : tip_sup<false>(s, n, tip_of(tips, s.flex));
      s.turned ? advance<false, true>(s, n) : advance<false, false>(s, n);
    }
    double* const* jo = out + 9 + 3 * k;
    if (s.type == KinJoint::kRevolute && s.driven >= 0)
      move<Exact, KinJoint::kRevolute, true>(s, n, q, jo);
    else if (s.type == KinJoint::kRevolute)
      move<Exact, KinJoint::kRevolute>(s, n, q, jo);
    else if (s.type == KinJoint::kPrismatic)
      move<Exact, KinJoint::kPrismatic>(s, n, q, jo);
    else
      move<Exact, KinJoint::kFixed>(s, n, q, jo);
  }
  const bool tip = eecp_.flex >= 0;
  if constexpr (Exact) {
    if (tip) tip_exact<Small>(eecp_, n, tip_of(tips, eecp_.flex));
    tip ? eecp_exact<true>(n, out) : eecp_exact<false>(n, out);
  } else {
    if (tip) tip_sup<true>(eecp_, n, tip_of(tips, eecp_.flex));
    eecp_sup(n, out);
  }
}

SF_KIN_INLINE void KinBlock::finish(uint32_t n, double* const* out) const {
  const double* const* fe = cols_.tu;
  const double* const* nr = cols_.nr;
  double* __restrict ox = out[6];
  double* __restrict oy = out[7];
  double* __restrict oz = out[8];
  int large = 0;  // a NaN counts
  SF_KIN_IVDEP
  for (uint32_t i = 0; i < n; ++i) {
    double a[9], b[9];
    for (int k = 0; k < 9; ++k) a[k] = fe[k][i], b[k] = nr[k][i];
    const RelTurn t = rel_turn(a, b);
    large += !rel_small(t);
    const double f = asin_over(t.s2);
    ox[i] = f * t.vx, oy[i] = f * t.vy, oz[i] = f * t.vz;
  }
  if (large == 0) return;
  for (uint32_t i = 0; i < n; ++i) {
    Mat3 a, b;
    for (int k = 0; k < 9; ++k) a.data()[k] = fe[k][i], b.data()[k] = nr[k][i];
    if (rel_small(rel_turn(a.data(), b.data()))) continue;
    const Vec3 rv = rotation_between(a, b);
    ox[i] = rv.x(), oy[i] = rv.y(), oz[i] = rv.z();
  }
}

}  // namespace sf::est
