#include "ur_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flyswatter {

namespace {

constexpr double kPi = 3.141592653589793;      // numpy.pi
constexpr double kTwoPi = 6.283185307179586;   // 2 numpy.pi
constexpr double kHalfPi = 1.5707963267948966; // 0.5 numpy.pi
constexpr double kShoulderSign[2] = {-1.0, 1.0};
constexpr double kUpDownSign[2] = {1.0, -1.0};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// numpy.mod of doubles (npy_divmod's remainder).
double numpy_mod(double a, double b) {
  double mod = std::fmod(a, b);
  if (b == 0.0) return mod;
  if (mod != 0.0) {
    if ((b < 0) != (mod < 0)) mod += b;
  } else {
    mod = std::copysign(0.0, b);
  }
  return mod;
}

// ur_kinematics.wrap_angle: into (-pi, pi].
double wrap_angle(double angle) { return kPi - numpy_mod(kPi - angle, kTwoPi); }

// out = a b of row-major 4x4 matrices, each entry summed in order from zero.
void multiply(const double* a, const double* b, double* out) {
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      double sum = 0.0;
      for (int k = 0; k < 4; ++k) sum += a[4 * i + k] * b[4 * k + j];
      out[4 * i + j] = sum;
    }
  }
}

double norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// numpy.cross of 3-vectors.
void cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// One pose: T06 (row-major 4x4) to the eight branches (ur_inverse.inverse_kinematics).
void solve(const UrArm& arm, const double* T06, double* q, bool* valid) {
  const double x6[3] = {T06[0], T06[4], T06[8]};
  const double y6[3] = {T06[1], T06[5], T06[9]};
  const double z6[3] = {T06[2], T06[6], T06[10]};
  const double p05[3] = {T06[3] - arm.d6 * z6[0], T06[7] - arm.d6 * z6[1],
                         T06[11] - arm.d6 * z6[2]};
  // 1. the shoulder
  const double radius_sq = p05[0] * p05[0] + p05[1] * p05[1];
  const double slack = (1.0 + arm.acos_tolerance) * (1.0 + arm.acos_tolerance);
  const bool shoulder_valid = radius_sq * slack >= arm.d4 * arm.d4;
  const double half_chord = std::sqrt(std::max(radius_sq - arm.d4 * arm.d4, 0.0));
  const double phi = std::atan2(half_chord, arm.d4);
  const double psi = std::atan2(p05[1], p05[0]);
  const double reach_scale = 0.5 * (std::abs(arm.a2) + std::abs(arm.a3));
  for (int s = 0; s < 2; ++s) {
    const double q1 = psi + kHalfPi + kShoulderSign[s] * phi;
    const double c1 = std::cos(q1), s1 = std::sin(q1);
    const auto on_z1 = [&](const double* v) { return s1 * v[0] - c1 * v[1]; };
    const auto on_x1 = [&](const double* v) { return c1 * v[0] + s1 * v[1]; };
    // 2. the wrist
    const double x6_z1 = on_z1(x6), y6_z1 = on_z1(y6), z6_z1 = on_z1(z6);
    const double abs_s5 = std::hypot(x6_z1, y6_z1);
    const bool singular = abs_s5 < arm.wrist_tolerance;
    const double w_x = on_x1(p05), w_y = p05[2] - arm.d1;
    const double w_norm = std::max(std::hypot(w_x, w_y), 1e-12);
    const double toward = w_norm > reach_scale ? 1.0 : -1.0;
    const double z4_x = toward * w_x / w_norm, z4_y = toward * w_y / w_norm;
    const double z4[3] = {z4_x * c1, z4_x * s1, z4_x * 0.0 + z4_y};
    const double q6_free =
        std::atan2(-(z4[0] * x6[0] + z4[1] * x6[1] + z4[2] * x6[2]),
                   -(z4[0] * y6[0] + z4[1] * y6[1] + z4[2] * y6[2]));
    const double x6_x1 = on_x1(x6), y6_x1 = on_x1(y6), z6_x1 = on_x1(z6);
    const double x6_y1 = x6[2], y6_y1 = y6[2], z6_y1 = z6[2];
    const double p05_x1 = on_x1(p05);
    for (int w = 0; w < 2; ++w) {
      const double sign5 = -kShoulderSign[s] * kUpDownSign[w];
      const double s5 = sign5 * abs_s5, c5 = z6_z1;
      const double q5 = std::atan2(s5, c5);
      const double q6 = singular ? q6_free : std::atan2(-sign5 * y6_z1, sign5 * x6_z1);
      const double c6 = std::cos(q6), s6 = std::sin(q6);
      // 3. the arm plane
      const double z4_x1 = -(s6 * x6_x1 + c6 * y6_x1);
      const double z4_y1 = -(s6 * x6_y1 + c6 * y6_y1);
      const double x4_x1 = c5 * (c6 * x6_x1 - s6 * y6_x1) - s5 * z6_x1;
      const double x4_y1 = c5 * (c6 * x6_y1 - s6 * y6_y1) - s5 * z6_y1;
      const double q234 = std::atan2(x4_y1, x4_x1);
      const double reach_x = p05_x1 - arm.d5 * z4_x1;
      const double reach_y = p05[2] - arm.d1 - arm.d5 * z4_y1;
      double c3 = (reach_x * reach_x + reach_y * reach_y - arm.a2 * arm.a2 - arm.a3 * arm.a3) /
                  (2.0 * arm.a2 * arm.a3);
      const bool elbow_valid = std::abs(c3) <= 1.0 + arm.acos_tolerance;
      c3 = std::min(std::max(c3, -1.0), 1.0);
      const double reach_angle = std::atan2(reach_y, reach_x);
      for (int e = 0; e < 2; ++e) {
        const double s3 = kShoulderSign[s] * kUpDownSign[e] * std::sqrt(1.0 - c3 * c3);
        const double q3 = std::atan2(s3, c3);
        const double q2 = reach_angle - std::atan2(arm.a3 * s3, arm.a2 + arm.a3 * c3);
        const double q4 = q234 - q2 - q3;
        const int branch = 4 * s + 2 * w + e;
        const bool ok = shoulder_valid && elbow_valid;
        valid[branch] = ok;
        const double joints[6] = {q1, q2, q3, q4, q5, q6};
        for (int j = 0; j < 6; ++j) q[6 * branch + j] = ok ? wrap_angle(joints[j]) : kNaN;
      }
    }
  }
}

void to_dh(const double* world_dh0, const double* dh6_tool0_inverse, const double* T,
           double* T06) {
  double transposed[16], first[16];
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) transposed[4 * i + j] = world_dh0[4 * j + i];
  }
  multiply(transposed, T, first);
  multiply(first, dh6_tool0_inverse, T06);
}

}  // namespace

void ur_inverse_kinematics(const UrArm& arm, const double* world_dh0,
                           const double* dh6_tool0_inverse, const double* T, std::size_t n,
                           double* q, bool* valid) {
  double T06[16];
  for (std::size_t k = 0; k < n; ++k) {
    to_dh(world_dh0, dh6_tool0_inverse, T + 16 * k, T06);
    solve(arm, T06, q + 48 * k, valid + 8 * k);
  }
}

HitPoseRows hit_poses(const UrArm& arm, const double* world_dh0, const double* dh6_tool0_inverse,
                      const double* tip_tool0, const double* tips, const double* normals,
                      std::size_t contacts, const double* pans, std::size_t pan_count,
                      const double* reference, const double* lower, const double* upper) {
  HitPoseRows rows;
  std::vector<double> cosines(pan_count), sines(pan_count);
  for (std::size_t p = 0; p < pan_count; ++p) {
    cosines[p] = std::cos(pans[p]);
    sines[p] = std::sin(pans[p]);
  }
  double T[16], tool0[16], T06[16], q[48];
  bool valid[8];
  for (std::size_t c = 0; c < contacts; ++c) {
    // hit_states.tip_orientations: x along the normal, y and z turned about it
    const double length = norm3(normals + 3 * c);
    const double n[3] = {normals[3 * c] / length, normals[3 * c + 1] / length,
                         normals[3 * c + 2] / length};
    const double helper[3] = {std::abs(n[2]) < 0.9 ? 0.0 : 1.0, 0.0,
                              std::abs(n[2]) < 0.9 ? 1.0 : 0.0};
    double e1[3], e2[3];
    cross(helper, n, e1);
    const double e1_length = norm3(e1);
    for (double& x : e1) x /= e1_length;
    cross(n, e1, e2);
    for (std::size_t p = 0; p < pan_count; ++p) {
      double y[3], z[3];
      for (int i = 0; i < 3; ++i) y[i] = cosines[p] * e1[i] + sines[p] * e2[i];
      cross(n, y, z);
      for (int i = 0; i < 3; ++i) {
        T[4 * i] = n[i];
        T[4 * i + 1] = y[i];
        T[4 * i + 2] = z[i];
        T[4 * i + 3] = tips[3 * c + i];
      }
      T[12] = T[13] = T[14] = 0.0;
      T[15] = 1.0;
      multiply(T, tip_tool0, tool0);
      to_dh(world_dh0, dh6_tool0_inverse, tool0, T06);
      solve(arm, T06, q, valid);
      for (int b = 0; b < 8; ++b) {
        if (!valid[b]) continue;
        for (int j = 0; j < 6; ++j) {  // hit_states.unwrap_towards
          double shifted = reference[j] + wrap_angle(q[6 * b + j] - reference[j]);
          if (shifted > upper[j]) shifted = shifted - kTwoPi;
          if (shifted < lower[j]) shifted = shifted + kTwoPi;
          rows.q.push_back(shifted);
        }
        rows.pan.push_back(pans[p]);
        rows.branch.push_back(b);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) rows.rotation.push_back(T[4 * i + j]);
        }
        rows.contact.push_back(static_cast<long long>(c));
      }
    }
  }
  return rows;
}

}  // namespace flyswatter
