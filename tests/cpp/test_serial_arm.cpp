// Serial 3-DoF arm: kinematics round trips, RNEA against a closed form and
// against an independent momentum / virtual-power reference. double and float.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "dq/ee_hold.hpp"
#include "dq/serial_arm.hpp"

using namespace dq;

namespace {

constexpr bool kDouble = sizeof(real) == 8;

SerialArmParams arm() {
  SerialArmParams s{};
  s.shoulder_drop = real(0.03);
  s.upper_link = real(0.13);
  s.fore_link = real(0.13);
  const real m[3] = {real(0.077), real(0.082), real(0.040)};
  const Vec3 c[3] = {Vec3(0, 0, real(-0.03)), Vec3(real(0.1175), 0, 0), Vec3(real(0.0975), 0, 0)};
  const Vec3 I[3] = {Vec3(real(3.1e-5), real(3.1e-5), real(2.1e-5)), Vec3(real(2.2e-5), real(1.1e-4), real(1.1e-4)),
                     Vec3(real(2.0e-6), real(7.1e-5), real(7.1e-5))};
  for (int k = 0; k < 3; ++k) {
    s.link_mass[k] = m[k];
    s.link_com[k] = c[k] + Vec3(0, real(0.002) * k, real(-0.001) * k);  // off-axis CoMs exercise every term
    s.link_inertia[k] = I[k];
  }
  s.payload_mass = real(0.025);
  return s;
}

Mat3 rz(real a) {
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}
Mat3 ry(real a) {
  Mat3 R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}

// Independent reference: body kinematics by finite differences of the link
// poses, wrench = weight - momentum rate, torques by virtual power
// tau_j = sum over bodies beyond j of z_j . [(c - o_j) x m (a - g) + dH/dt].
struct Pose {
  Mat3 R[3];
  Vec3 o[3], tool;
};
Pose pose(const SerialArmParams& s, const Vec3& q) {
  Pose P;
  P.R[0] = rz(q[0]);
  P.R[1] = P.R[0] * ry(q[1]);
  P.R[2] = P.R[1] * ry(q[2]);
  P.o[0] = Vec3::Zero();
  P.o[1] = P.R[0] * Vec3(0, 0, -s.shoulder_drop);
  P.o[2] = P.o[1] + P.R[1] * Vec3(s.upper_link, 0, 0);
  P.tool = P.o[2] + P.R[2] * Vec3(s.fore_link, 0, 0);
  return P;
}

Vec3 vee(const Mat3& W) { return Vec3(W(2, 1), W(0, 2), W(1, 0)); }

void reference(const SerialArmParams& s, double t, const Vec3& gv, Vec3& tau, Vec3& F, Vec3& T, Vec3& q, Vec3& qd,
               Vec3& qdd) {
  auto qt = [](double tt) {
    return Vec3(real(0.6 * std::sin(3 * tt) + 0.2), real(0.9 + 0.5 * std::sin(5 * tt + 1)),
                real(1.1 + 0.6 * std::cos(4 * tt)));
  };
  const double h = kDouble ? 1e-4 : 1e-2;  // float: larger step against round-off
  q = qt(t);
  qd = (qt(t + h) - qt(t - h)) / real(2 * h);
  qdd = (qt(t + h) - 2 * qt(t) + qt(t - h)) / real(h * h);
  const Pose P0 = pose(s, qt(t)), Pp = pose(s, qt(t + h)), Pm = pose(s, qt(t - h));
  F.setZero();
  T.setZero();
  tau.setZero();
  const Vec3 z[3] = {P0.R[0].col(2), P0.R[0].col(1), P0.R[1].col(1)};
  for (int k = 0; k < 4; ++k) {
    const int link = k < 3 ? k : 2;
    const real mk = k < 3 ? s.link_mass[k] : s.payload_mass;
    auto com = [&](const Pose& P) { return k < 3 ? Vec3(P.o[k] + P.R[k] * s.link_com[k]) : P.tool; };
    const Vec3 c = com(P0);
    const Vec3 ac = (com(Pp) - 2 * c + com(Pm)) / real(h * h);
    Vec3 Hd = Vec3::Zero();
    if (k < 3) {
      // H = R I R^T w with w = vee(Rdot R^T); dH/dt by central differences
      auto H = [&](const Pose& Pa, const Pose& Pb, const Pose& Pc) {  // at Pb using neighbours
        const Vec3 w = vee((Pc.R[k] - Pa.R[k]) / real(2 * h) * Pb.R[k].transpose());
        return Vec3(Pb.R[k] * s.link_inertia[k].asDiagonal() * Pb.R[k].transpose() * w);
      };
      const Pose Ppp = pose(s, qt(t + 2 * h)), Pmm = pose(s, qt(t - 2 * h));
      Hd = (H(P0, Pp, Ppp) - H(Pmm, Pm, P0)) / real(2 * h);
    }
    F += mk * (gv - ac);
    T += c.cross(mk * (gv - ac)) - Hd;
    for (int j = 0; j <= link; ++j) tau[j] += z[j].dot((c - P0.o[j]).cross(mk * (ac - gv)) + Hd);
  }
}

}  // namespace

TEST(SerialArm, IkFkRoundTripAndJacobian) {
  const SerialArmParams s = arm();
  ASSERT_EQ(validate(s), Status::ok);
  const Vec3 pts[4] = {Vec3(0, real(0.08), real(-0.18)), Vec3(0, 0, real(-0.18)), Vec3(real(0.05), real(-0.07), real(-0.25)),
                       Vec3(real(-0.1), real(0.02), real(-0.1))};
  for (const Vec3& p : pts) {
    Vec3 q(real(kPi / 2), 0, 0);
    ASSERT_EQ(serial_ik(s, p, q), Status::ok);
    EXPECT_GE(q[2], 0);
    EXPECT_LT((serial_fk(s, q) - p).norm(), kDouble ? real(1e-13) : real(2e-6));
    Mat3 J;
    ASSERT_EQ(serial_jacobian(s, q, J), Status::ok);
    const real h = kDouble ? real(1e-6) : real(1e-3);
    for (int j = 0; j < 3; ++j) {
      Vec3 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Vec3 col = (serial_fk(s, qp) - serial_fk(s, qm)) / (2 * h);
      EXPECT_LT((col - J.col(j)).norm(), kDouble ? real(1e-8) : real(2e-3));
    }
  }
  Vec3 q = Vec3::Zero();
  EXPECT_EQ(serial_ik(s, Vec3(0, 0, real(-0.5)), q), Status::unreachable);
}

TEST(SerialArm, JointMotionMatchesFiniteDifferences) {
  const SerialArmParams s = arm();
  auto path = [](double t) { return Vec3(real(0.05 * std::sin(3 * t) + 0.02), real(0.06 * std::cos(2 * t)), real(-0.2 + 0.03 * std::sin(5 * t))); };
  const double h = kDouble ? 1e-5 : 2e-3;
  for (double t : {0.1, 0.4, 0.9}) {
    const Vec3 p = path(t), v = (path(t + h) - path(t - h)) / real(2 * h);
    const Vec3 a = (path(t + h) - 2 * path(t) + path(t - h)) / real(h * h);
    SerialJointMotion jm;
    jm.q.setZero();
    ASSERT_EQ(serial_joint_motion(s, p, v, a, jm), Status::ok);
    Vec3 qp = jm.q, qm = jm.q, q0 = jm.q;
    ASSERT_EQ(serial_ik(s, path(t + h), qp), Status::ok);
    ASSERT_EQ(serial_ik(s, path(t - h), qm), Status::ok);
    EXPECT_LT((jm.qd - (qp - qm) / real(2 * h)).norm(), kDouble ? real(1e-5) : real(2e-2));
    EXPECT_LT((jm.qdd - (qp - 2 * q0 + qm) / real(h * h)).norm(), kDouble ? real(1e-3) : real(0.5));
  }
  // the thesis move passes the yaw axis in the arm's plane: well defined there
  SerialJointMotion jm;
  jm.q = Vec3(real(kPi / 2), 0, 0);
  EXPECT_EQ(serial_joint_motion(s, Vec3(0, 0, real(-0.18)), Vec3(0, real(-0.1), 0), Vec3(0, real(0.5), 0), jm), Status::ok);
  EXPECT_NEAR(jm.q[0], kPi / 2, 1e-6);
  EXPECT_EQ(jm.qd[0], 0);
  EXPECT_EQ(serial_joint_motion(s, Vec3(0, 0, real(-0.18)), Vec3(real(0.1), 0, 0), Vec3::Zero(), jm), Status::singular);
}

// Closed form: arm straight out along +x, at rest, level: holding torques are the
// weights' moments about each joint; the base carries the whole weight.
TEST(SerialArm, StaticHorizontalClosedForm) {
  SerialArmParams s = arm();
  for (int k = 0; k < 3; ++k) s.link_com[k] = Vec3(k == 0 ? real(0) : s.link_com[k][0], 0, k == 0 ? real(-0.03) : real(0));
  const real g = real(9.81);
  SerialDynamics out;
  ASSERT_EQ(serial_inverse_dynamics(s, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, -g), out), Status::ok);
  const real a2 = s.upper_link, a3 = s.fore_link;
  const real tau2 = -g * (s.link_mass[1] * s.link_com[1][0] + s.link_mass[2] * (a2 + s.link_com[2][0]) + s.payload_mass * (a2 + a3));
  const real tau3 = -g * (s.link_mass[2] * s.link_com[2][0] + s.payload_mass * a3);
  const real tol = kDouble ? real(1e-12) : real(2e-6);
  EXPECT_NEAR(out.tau[0], 0, tol);
  EXPECT_NEAR(out.tau[1], tau2, tol);
  EXPECT_NEAR(out.tau[2], tau3, tol);
  const real M = s.link_mass[0] + s.link_mass[1] + s.link_mass[2] + s.payload_mass;
  EXPECT_NEAR(out.force_D.z(), -M * g, tol);
  // the weight pulls the arm's side down: torque about +y is -tau2-like (x_c M g)
  // the base feels the weight at +x: r x F about +y, minus the shoulder holding torque
  // (the shoulder is on the yaw axis, so the moment arms are the same)
  EXPECT_NEAR(out.torque_D.y(), -tau2, tol);
}

TEST(SerialArm, RneaMatchesMomentumReference) {
  const SerialArmParams s = arm();
  const Vec3 gv(real(0.7), real(-0.4), real(-9.75));
  for (double t : {0.05, 0.3, 0.71, 1.2}) {
    Vec3 tau, F, T, q, qd, qdd;
    reference(s, t, gv, tau, F, T, q, qd, qdd);
    SerialDynamics out;
    ASSERT_EQ(serial_inverse_dynamics(s, q, qd, qdd, gv, out), Status::ok);
    // the reference differentiates numerically (h = 1e-4): ~1e-6 relative in double
    const real tol = kDouble ? real(2e-5) : real(3e-2);
    EXPECT_LT((out.tau - tau).norm(), tol * tau.norm()) << t;
    EXPECT_LT((out.force_D - F).norm(), tol * F.norm()) << t;
    EXPECT_LT((out.torque_D - T).norm(), tol * T.norm()) << t;
  }
}

// The CTF adapter: the RNEA wrench about D moved to the CoM, with a closed
// form for the static horizontal arm hanging from a mount below the CoM.
TEST(SerialArm, ReactionAdapterMovesTheWrenchToTheCoM) {
  SerialArmReactionContext ctx{arm(), Vec3(real(0.01), real(-0.02), real(-0.04))};
  const Vec3 q(real(0.3), real(0.7), real(0.4)), qd(real(0.5), real(-1.0), real(2.0)), qdd(real(3), real(-2), real(1));
  const Vec3 g_B(real(0.5), real(-0.3), real(-9.78));
  Vec3 tau;
  ASSERT_EQ(serial_arm_reaction(&ctx, q, qd, qdd, g_B, tau), Status::ok);
  SerialDynamics dyn;
  ASSERT_EQ(serial_inverse_dynamics(ctx.arm, q, qd, qdd, g_B, dyn), Status::ok);
  const Vec3 expect = dyn.torque_D + ctx.mount_B.cross(dyn.force_D);
  const real tol = kDouble ? real(1e-14) : real(1e-6);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tau[i], expect[i], tol);
  // static, horizontal, level: the weight M g at the mount's x offset adds -M g * mount_y about x
  const Vec3 z = Vec3::Zero();
  ASSERT_EQ(serial_arm_reaction(&ctx, z, z, z, Vec3(0, 0, real(-9.81)), tau), Status::ok);
  ASSERT_EQ(serial_inverse_dynamics(ctx.arm, z, z, z, Vec3(0, 0, real(-9.81)), dyn), Status::ok);
  EXPECT_NEAR(tau.x(), dyn.torque_D.x() + ctx.mount_B.y() * dyn.force_D.z(), tol);
  EXPECT_NEAR(tau.y(), dyn.torque_D.y() - ctx.mount_B.x() * dyn.force_D.z(), tol);
  EXPECT_EQ(serial_arm_reaction(nullptr, z, z, z, z, tau), Status::invalid_input);
}

// The serial arm's end-effector world hold (ee_hold.hpp): the tool point on a target in W
// under a tilted, yawed airframe; the correction authority around the nominal; a target
// out of reach holds the last command.
TEST(SerialEeHold, PutsTheToolOnTargetAndHoldsWhenOutOfReach) {
  const SerialArmParams s = arm();
  EeHoldParams p{};
  p.delta_mount_B = Vec3(0, 0, real(-0.04));
  EeHoldState st;
  const Vec3 pos(real(1.0), real(-2.0), real(1.5));
  const Mat3 R = rz(real(2.3)) * ry(real(-0.1));
  const Vec3 tool_D(real(0.07), real(0.02), real(-0.17));
  const Vec3 target = pos + R * (p.delta_mount_B + tool_D);
  const EeHoldOutput o = serial_ee_hold_update(s, p, st, EeHoldInput{target, pos, R});
  ASSERT_EQ(o.status, Status::ok);
  ASSERT_FALSE(o.held);
  const Vec3 ee_W = pos + R * (p.delta_mount_B + serial_fk(s, o.theta_cmd));
  EXPECT_LT((ee_W - target).norm(), kDouble ? 1e-10 : 2e-5);
  // with the authority: a target 60 mm off the nominal is cut to 40 mm along the same line
  p.max_correction = real(0.04);
  EeHoldInput in{pos + R * (p.delta_mount_B + tool_D + Vec3(0, real(0.06), 0)), pos, R};
  in.nominal_D = tool_D;
  const EeHoldOutput c = serial_ee_hold_update(s, p, st, in);
  EXPECT_TRUE(c.clipped);
  EXPECT_LT((c.target_D - (tool_D + Vec3(0, real(0.04), 0))).norm(), kDouble ? 1e-12 : 1e-6);
  EXPECT_LT((serial_fk(s, c.theta_cmd) - c.target_D).norm(), kDouble ? 1e-10 : 2e-5);
  // out of reach (1 m below): the last command, flagged
  p.max_correction = 0;
  const EeHoldOutput far = serial_ee_hold_update(s, p, st, EeHoldInput{pos + Vec3(0, 0, -1), pos, R});
  EXPECT_TRUE(far.held);
  EXPECT_NE(far.status, Status::ok);
  EXPECT_EQ(far.theta_cmd, c.theta_cmd);
  // non-finite input: held, invalid_input
  const EeHoldOutput bad = serial_ee_hold_update(s, p, st, EeHoldInput{Vec3::Constant(NAN), pos, R});
  EXPECT_TRUE(bad.held);
  EXPECT_EQ(bad.status, Status::invalid_input);
}
