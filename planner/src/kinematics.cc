#include "planner/kinematics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace climb::planner {
namespace {

using models::JointVector;

constexpr double kStructureTolerance = 1e-12;

void RequireChainStructure(const models::ClimbotParams& p) {
  const double alpha[5] = {M_PI / 2, 0, 0, M_PI / 2, 0};
  for (int i = 0; i < 5; ++i) {
    const models::DhRow& r = p.dh[i];
    const bool d_ok = (i == 0 || i == 4) || std::abs(r.d) < kStructureTolerance;
    const bool a_ok = (i == 1 || i == 2) || std::abs(r.a) < kStructureTolerance;
    if (std::abs(r.alpha - alpha[i]) > kStructureTolerance || !d_ok || !a_ok) {
      throw std::invalid_argument(fmt::format(
          "InverseKinematics: DH row {} (d {}, a {}, alpha {}) breaks the "
          "I-T-T-T-I structure the analytic solution assumes; expected alpha "
          "{}, d only on rows 0 and 4, a only on rows 1 and 2",
          i, r.d, r.a, r.alpha, alpha[i]));
    }
  }
}

bool WithinLimits(const models::ClimbotParams& p, JointVector* q) {
  for (int j = 0; j < 5; ++j) {
    const models::JointLimit& l = p.limits[j];
    double v = WrapAngle((*q)[j]);
    // an unlimited joint's range is one turn: pick the copy inside it
    if (!l.limited) {
      if (v < l.lower) v += 2 * M_PI;
      if (v > l.upper) v -= 2 * M_PI;
    }
    if (v < l.lower - 1e-12 || v > l.upper + 1e-12) return false;
    (*q)[j] = std::clamp(v, l.lower, l.upper);
  }
  return true;
}

double RotationError(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

}  // namespace

double WrapAngle(double a) {
  // remainder() returns an angle already in (−π, π] unchanged (its quotient
  // rounds to 0, ties to even at π): skip the call, the search's hot path
  if (a > -M_PI && a <= M_PI) return a;
  a = std::remainder(a, 2 * M_PI);  // [−π, π]
  return a <= -M_PI ? a + 2 * M_PI : a;
}

models::JointVector NearestTurn(const models::ClimbotParams& params,
                                models::JointVector q,
                                const models::JointVector& near) {
  for (int j = 0; j < 5; ++j) {
    if (params.limits[j].limited) continue;
    q[j] += 2 * M_PI * std::round((near[j] - q[j]) / (2 * M_PI));
  }
  return q;
}

std::vector<IkSolution> InverseKinematics(const models::ClimbotParams& params,
                                          const Eigen::Isometry3d& X_G1G2,
                                          const IkTolerance& tolerance) {
  RequireChainStructure(params);
  const auto& dh = params.dh;
  const double d5 = dh[4].d, a2 = dh[1].a, a3 = dh[2].a;

  // frame 5 from G2's grasp frame (X_05 = X_0G2 · X_5G2⁻¹); the wrist (frame 4
  // origin) lies d5 back along the last I axis
  const Eigen::Isometry3d X_05 = X_G1G2 * models::ToolTransform().inverse();
  const Eigen::Vector3d z5 = X_05.linear().col(2);
  const Eigen::Vector3d p4 = X_05.translation() - d5 * z5;

  // i1 turns the T-plane (spanned by frame 0's z and frame 1's x) onto the
  // wrist and the last I axis; both copies of the plane (θ1, θ1 + π)
  constexpr double kSingular = 1e-9;
  double phi = 0;
  if (std::hypot(p4.x(), p4.y()) > kSingular) {
    phi = std::atan2(p4.y(), p4.x());
  } else if (std::hypot(z5.x(), z5.y()) > kSingular) {
    phi = std::atan2(z5.y(), z5.x());
  }
  std::vector<IkSolution> out;
  for (int flip = 0; flip < 2; ++flip) {
    const double theta1 = phi + flip * M_PI;
    JointVector q = JointVector::Zero();
    q[0] = theta1 - dh[0].theta_offset;
    const Eigen::Isometry3d X_01 = models::DhFrame(params, q, 1);
    // the wrist and the last I axis in the T-plane (frame 1's x-y plane)
    const Eigen::Vector3d w = X_01.inverse() * p4;
    const Eigen::Vector3d u = X_01.linear().transpose() * z5;
    const double r2 = w.x() * w.x() + w.y() * w.y();
    double c3 = (r2 - a2 * a2 - a3 * a3) / (2 * a2 * a3);
    if (c3 > 1 + 1e-9 || c3 < -1 - 1e-9) continue;  // out of reach
    c3 = std::clamp(c3, -1.0, 1.0);
    const double psi = std::atan2(u.y(), u.x());
    const double to_w = std::atan2(w.y(), w.x());
    // the elbow's two solutions ±e: sin(−e) = −sin(e), so the second's
    // shoulder angle is the first's mirrored, and the trigonometry is shared
    const double e = std::acos(c3);
    const double bend = std::atan2(a3 * std::sin(e), a2 + a3 * std::cos(e));
    for (int elbow = 0; elbow < 2; ++elbow) {
      const double sign = elbow == 0 ? 1 : -1;
      const double theta3 = sign * e;
      const double theta2 = to_w - sign * bend;
      // frame 4's z is frame 3's x turned by θ4 − 90° in the plane
      const double theta4 = psi + M_PI / 2 - theta2 - theta3;
      q[1] = theta2 - dh[1].theta_offset;
      q[2] = theta3 - dh[2].theta_offset;
      q[3] = theta4 - dh[3].theta_offset;
      q[4] = 0;
      // i2 from the remaining twist about the last axis: R_45 = Rz(θ5)
      const Eigen::Matrix3d R_45 =
          models::DhFrame(params, q, 4).linear().transpose() * X_05.linear();
      q[4] = std::atan2(R_45(1, 0), R_45(0, 0)) - dh[4].theta_offset;
      JointVector qs = q;
      if (!WithinLimits(params, &qs)) continue;
      // the chain has five joints: keep only exact solutions of the 6-DoF pose
      const Eigen::Isometry3d X_G1G2_qs = models::ForwardKinematics(params, qs);
      if ((X_G1G2_qs.translation() - X_G1G2.translation()).norm() >
              tolerance.position ||
          RotationError(X_G1G2_qs.linear(), X_G1G2.linear()) >
              tolerance.rotation) {
        continue;
      }
      const bool duplicate =
          std::any_of(out.begin(), out.end(), [&](const IkSolution& s) {
            return (s.q - qs).cwiseAbs().maxCoeff() < 1e-9;
          });
      if (!duplicate) out.push_back({qs, 2 * flip + elbow});
    }
  }
  return out;
}

Eigen::Isometry3d GripperPose(const models::Member& member, double s,
                              double angle, bool flipped) {
  Eigen::Isometry3d X_WG = models::GraspFrame(member, s, angle);
  if (flipped) {
    X_WG = X_WG *
           Eigen::Isometry3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  }
  return X_WG;
}

Eigen::Isometry3d RelativePose(int base, const Eigen::Isometry3d& X_WB,
                               const Eigen::Isometry3d& X_WS) {
  return base == 1 ? X_WB.inverse() * X_WS : X_WS.inverse() * X_WB;
}

Eigen::Isometry3d SwingPose(const models::ClimbotParams& params, int base,
                            const Eigen::Isometry3d& X_WB,
                            const models::JointVector& q) {
  const Eigen::Isometry3d X_G1G2 = models::ForwardKinematics(params, q);
  return base == 1 ? X_WB * X_G1G2 : X_WB * X_G1G2.inverse();
}

std::vector<GraspIkSolution> GraspInverseKinematics(
    const models::ClimbotParams& params, int base,
    const Eigen::Isometry3d& X_WB, const models::Member& member, double s,
    double degenerate_angle_step) {
  if (base != 1 && base != 2) {
    throw std::invalid_argument(fmt::format(
        "GraspInverseKinematics: base gripper {} is not 1 or 2", base));
  }
  std::vector<GraspIkSolution> out;
  const Eigen::Vector3d p_WS = member.PointAt(s);
  const Eigen::Vector3d p_WB = X_WB.translation();
  // quick reject: farther than the straight chain
  const double reach = params.StraightLength();
  if ((p_WS - p_WB).norm() > reach + 1e-9) return out;

  // the swing grasp's approach axis z must be normal to n = z_B × (p_S − p_B)
  // (the T-plane contains the base's I axis, the swing wrist and its I axis);
  // z = cos α e0 + sin α e1 around the member
  const Eigen::Vector3d axis = member.Direction();
  const Eigen::Vector3d e0 = models::ReferencePerpendicular(axis);
  const Eigen::Vector3d e1 = axis.cross(e0);
  const Eigen::Vector3d n = X_WB.linear().col(2).cross(p_WS - p_WB);
  const double n0 = e0.dot(n), n1 = e1.dot(n);
  std::vector<double> angles;
  if (std::hypot(n0, n1) > 1e-9) {
    const double a = std::atan2(-n0, n1);
    angles = {WrapAngle(a), WrapAngle(a + M_PI)};
  } else {
    const int k = std::max(
        1, static_cast<int>(std::lround(2 * M_PI / degenerate_angle_step)));
    for (int i = 0; i < k; ++i) angles.push_back(WrapAngle(i * 2 * M_PI / k));
  }
  for (const double angle : angles) {
    for (const bool flipped : {false, true}) {
      const Eigen::Isometry3d X_WS = GripperPose(member, s, angle, flipped);
      for (const IkSolution& sol :
           InverseKinematics(params, RelativePose(base, X_WB, X_WS))) {
        out.push_back({sol.q, sol.branch, angle, flipped, X_WS});
      }
    }
  }
  return out;
}

}  // namespace climb::planner
