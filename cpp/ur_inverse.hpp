// The eight closed-form inverse kinematics branches of a UR arm, and the candidate
// search's hit poses built on them: src/flyswatter/model/ur_inverse.py and
// hit_states.hit_poses, pose by pose, the NumPy forms' operations in their order (their
// arctan2 is NumPy's vectorised one, which differs from the C library's in the last bit
// on a few inputs in a hundred: the two agree to 1e-15 rad, not bit for bit). The NumPy
// forms are tests/reference/ur_inverse.py.
#pragma once

#include <cstddef>
#include <vector>

namespace flyswatter {

// The six non-zero lengths of the DH table [m] (ur_dh.DHParameters), and the two
// tolerances of ur_inverse (ACOS_TOLERANCE, WRIST_SINGULARITY_TOLERANCE).
struct UrArm {
  double d1, a2, a3, d4, d5, d6;
  double acos_tolerance, wrist_tolerance;
};

// The tool0 placements T (n, 4, 4), row-major, in the world (base_link): world_dh0 is
// DH frame 0 in the world and dh6_tool0_inverse the inverse of tool0 in DH frame 6 (each
// 4x4). q (n, 8, 6) gets the branches' joints wrapped to (-pi, pi] (NaN where invalid),
// valid (n, 8) whether each branch has a solution; branch k = 4 shoulder + 2 wrist + elbow.
void ur_inverse_kinematics(const UrArm& arm, const double* world_dh0,
                           const double* dh6_tool0_inverse, const double* T, std::size_t n,
                           double* q, bool* valid);

// Every (contact, pan, branch) hit pose (hit_states.hit_poses): the tip at each of the C
// contacts (tips (C, 3)) with its x axis along the contact's normal (normals (C, 3)),
// turned about it by each pan; tool0 there by tip_tool0 (4x4); the valid IK branches'
// joints unwrapped towards `reference` within [lower, upper].
struct HitPoseRows {
  std::vector<double> q;          // (K, 6)
  std::vector<double> pan;        // (K,)
  std::vector<long long> branch;  // (K,)
  std::vector<double> rotation;   // (K, 3, 3)
  std::vector<long long> contact; // (K,)
};

HitPoseRows hit_poses(const UrArm& arm, const double* world_dh0, const double* dh6_tool0_inverse,
                      const double* tip_tool0, const double* tips, const double* normals,
                      std::size_t contacts, const double* pans, std::size_t pan_count,
                      const double* reference, const double* lower, const double* upper);

}  // namespace flyswatter
