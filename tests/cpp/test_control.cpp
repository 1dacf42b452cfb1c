// Flight-control blocks, run for dq::real = double and = float.
#include <gtest/gtest.h>

#include <cstring>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>

#include "dq/flight_controller.hpp"

using namespace dq;

namespace {
constexpr bool kDouble = sizeof(real) == 8;
const real kNaN = std::numeric_limits<real>::quiet_NaN();

L1Design reference_l1(int axis = 0) {
  const FlightControllerParams p = reference_flight_controller_params();
  L1Design d;
  EXPECT_EQ(l1_design(p.l1, L1Plant{p.inertia_total[axis], p.quad.motor_tau}, p.attitude.axis[axis], d),
            Status::ok);
  return d;
}

// The exact discrete reference system with a matched input disturbance sigma:
// x+ = e^{A Ts} x + Phi (B_r r + B_m (u_a + sigma)).
struct RefPlant {
  Vec6 x = Vec6::Zero();
  void step(const L1Design& d, real r, real ua, real sigma) {
    x = d.eAT * x + d.PhiBr * r + d.PhiBm * (ua + sigma);
  }
  L1Input input(real r) const { return L1Input{r, x(0), x(1), x(3), x(4), x(5)}; }
};

// Runs the L1 block on the reference system; the block's motor-model state is
// set to the plant's (it is the measured tau of x).
struct L1Run {
  L1Design d = reference_l1();
  L1State s;
  RefPlant plant;
  real max_xtilde = 0;
  L1Output step(real r, real sigma, bool with_l1 = true) {
    s.tau_model = plant.x(2);
    L1Output o;
    if (with_l1) o = l1_update(d, s, plant.input(r));
    max_xtilde = std::max(max_xtilde, o.x_tilde.cwiseAbs().maxCoeff());
    plant.step(d, r, o.u_a, sigma);
    return o;
  }
};
}  // namespace

TEST(Pid, AntiWindupBoundsTheIntegrator) {
  const PidParams p{real(1), real(10), 0, real(0.01), real(0.5), real(1)};
  PidState s;
  // A large constant error saturates the output for 10 s.
  for (int k = 0; k < 5000; ++k) {
    const PidOutput o = pid_update(p, s, real(3), 0, 0, real(0.002));
    EXPECT_LE(std::abs(o.out), p.out_limit);
    EXPECT_LE(std::abs(p.ki * s.integral), p.i_limit * (1 + 10 * kEps));
  }
  // Conditional integration: saturated from the first step, so it never grew.
  EXPECT_EQ(s.integral, 0);
  // Unsaturated, the clamp binds: |ki x_I| stops at i_limit.
  PidState s2;
  for (int k = 0; k < 5000; ++k) pid_update(p, s2, real(0.2), 0, 0, real(0.002));
  EXPECT_NEAR(p.ki * s2.integral, p.i_limit, 1e-5);
  // And the error reversing unwinds it at once (no stored windup beyond i_limit).
  const PidOutput o = pid_update(p, s2, real(-0.2), 0, 0, real(0.002));
  EXPECT_NEAR(o.out, real(-0.2) + p.i_limit, 1e-4);
}

TEST(Pid, PartsAddUpAndDerivativeIsFiltered) {
  const PidParams p{real(2), real(1), real(0.5), real(0.02), real(10), real(100)};
  PidState s;
  pid_update(p, s, 0, 0, 0, real(0.002));  // primes the filter at 0
  const PidOutput o = pid_update(p, s, real(0.3), real(1), real(0.1), real(0.002));
  EXPECT_NEAR(o.out, o.p + o.i + o.d + o.ff, 1e-6);
  // a unit rate step passes the first-order filter: 1 - e^{-dt/tau_d}
  EXPECT_NEAR(o.d, -p.kd * (1 - std::exp(real(-0.1))), 1e-6);
}

TEST(L1, ReferenceModelIsHurwitzAndFilterHasUnitDcGain) {
  for (int axis = 0; axis < 2; ++axis) {
    const L1Design d = reference_l1(axis);
    EXPECT_NEAR(l1_filter_dc_gain(d), 1, kDouble ? 1e-9 : 1e-4);
    // B_um orthonormal and orthogonal to B_m
    EXPECT_NEAR((d.Bum.transpose() * d.Bum - Mat5::Identity()).cwiseAbs().maxCoeff(), 0, 1e-5);
    EXPECT_NEAR((d.Bm.transpose() * d.Bum).cwiseAbs().maxCoeff(), 0, 1e-5);
    // discrete transition stable <=> A_m Hurwitz (checked by Routh in the design)
    Mat6 P = d.eAT;
    for (int k = 0; k < 14; ++k) P = P * P;  // e^{A_m 32.8 s}
    EXPECT_LT(P.cwiseAbs().maxCoeff(), real(0.05));
  }
}

TEST(L1, PredictorTracksThePlantExactlyWithoutUncertainty) {
  L1Run run;
  run.plant.x << real(0.05), real(-0.2), real(0.01), 0, 0, 0;  // non-zero start, x_hat(0) = x(0)
  real max_ua = 0, max_sigma = 0;
  for (int k = 0; k < 1000; ++k) {
    const real r = k > 100 ? real(0.1) : 0;
    const L1Output o = run.step(r, 0);
    max_ua = std::max(max_ua, std::abs(o.u_a));
    max_sigma = std::max(max_sigma, std::abs(o.sigma_m) + o.sigma_um.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(run.max_xtilde, kDouble ? 1e-12 : 2e-5);
  EXPECT_LT(max_ua, kDouble ? 1e-9 : 2e-3);
}

// The update's short predictor form, xh(k+1) = e^{A Ts} x + Phi B_r r + Phi B_m u_a, against
// the long one it equals, e^{A Ts} xh + Phi (B_r r + B_m (u_a + s1) + B_um s2), on a run with
// a disturbance (so that xh and x differ and the adaptation acts).
TEST(L1, ShortPredictorFormEqualsTheLongOne) {
  L1Run run;
  real worst = 0, scale = 0;
  for (int k = 0; k < 400; ++k) {
    const real r = k > 50 ? real(0.1) : 0;
    const Vec6 xh = run.s.x_hat;
    const bool primed = run.s.primed;
    run.s.tau_model = run.plant.x(2);
    const L1Input in = run.plant.input(r);
    const L1Output o = l1_update(run.d, run.s, in);
    const Vec6 x = l1_measured_state(run.s, in);
    const Vec6 xh0 = primed ? xh : x;
    const Vec6 longform = run.d.eAT * xh0 + run.d.PhiBr * in.r + run.d.PhiBm * (o.u_a + o.sigma_m) +
                          run.d.PhiBum * o.sigma_um;
    worst = std::max(worst, (run.s.x_hat - longform).cwiseAbs().maxCoeff());
    scale = std::max(scale, longform.cwiseAbs().maxCoeff());
    run.plant.step(run.d, r, o.u_a, k > 100 ? real(0.02) : real(0));
  }
  EXPECT_GT(scale, real(1e-3));
  EXPECT_LT(worst, (kDouble ? real(1e-10) : real(2e-4)) * scale);
}

TEST(L1, EstimatesAConstantMatchedDisturbanceWithinAFewSteps) {
  L1Run run;
  const real sigma = real(0.02);  // N m at the torque command
  for (int k = 0; k < 50; ++k) run.step(0, 0);
  L1Output o[5];
  for (int k = 0; k < 5; ++k) o[k] = run.step(0, sigma);
  // The disturbance first shows in x_tilde one period after it starts; from
  // then on the piecewise-constant estimate is settled (eq. 4.2 is deadbeat):
  // [B_m B_um] sigma_hat = e^{A_m Ts} B_m sigma, so the matched part is
  // e^{-Ts/motor_tau} sigma (5.6 % low at 2 ms; the rest is in the unmatched
  // components, which carry it through H1^-1 H2).
  EXPECT_EQ(o[0].sigma_m, 0);
  for (int k = 2; k < 5; ++k) EXPECT_NEAR(o[k].sigma_m, o[1].sigma_m, kDouble ? 1e-12 : 1e-5);
  EXPECT_NEAR(o[1].sigma_m, sigma, real(0.06) * sigma);
  Vec6 sig;
  sig << o[1].sigma_m, o[1].sigma_um;
  Eigen::Matrix<real, 6, 6> B;
  B.col(0) = run.d.Bm;
  B.rightCols<5>() = run.d.Bum;
  const Vec6 expect = run.d.eAT * run.d.Bm * sigma;
  EXPECT_LT((B * sig - expect).cwiseAbs().maxCoeff(), (kDouble ? 1e-9 : 1e-3) * expect.cwiseAbs().maxCoeff());
  // u_a has cancelled it 60 ms later: the total augmentation torque is -sigma within 1 %
  for (int k = 0; k < 30; ++k) o[4] = run.step(0, sigma);
  EXPECT_NEAR(o[4].u_a, -sigma, real(0.01) * sigma);
}

TEST(L1, AugmentedLoopRecoversTheReferenceResponse) {
  // Reference: the undisturbed reference system's response to a 0.1 rad step.
  const L1Design d = reference_l1();
  RefPlant ref;
  L1Run run, base;
  const real sigma = real(0.03), step = real(0.1);
  real err_l1 = 0, err_base = 0;
  for (int k = 0; k < 1500; ++k) {
    const real r = k >= 500 ? step : 0;
    const real sg = k >= 100 ? sigma : 0;
    ref.step(d, r, 0, 0);
    run.step(r, sg);
    base.step(r, sg, false);
    if (k >= 500) {  // after the disturbance estimate has settled: 0.8 s later
      err_l1 = std::max(err_l1, std::abs(run.plant.x(0) - ref.x(0)));
      err_base = std::max(err_base, std::abs(base.plant.x(0) - ref.x(0)));
    }
  }
  EXPECT_LT(err_l1, real(0.02) * step);
  EXPECT_GT(err_base, 5 * err_l1);
}

L1Design reference_l1_dense(int axis) {
  const FlightControllerParams p = reference_flight_controller_params();
  L1Design d;
  EXPECT_EQ(l1_design(p.l1, L1Plant{p.inertia_total[axis], p.quad.motor_tau}, p.attitude.axis[axis], d, false),
            Status::ok);
  return d;
}

// The filters in cascade form (the step's) against their dense observable-form ZOH
// realisation, the same transfer functions: the same outputs over a long random input.
// Tolerances relative to the largest output: the dense F's matrix exponential is exact to
// ~1e-12 in double (its trace against the cascade's exact poles), a difference the slow
// double pole e^{-leak Ts} (1 / (1 - z)^2 = 6e4 steps of gain) carries to ~3e-9 of the
// output; in float, rounding (6e-8) through the same slow pole, measured ~1e-6 (1e-5 allowed).
TEST(L1, CascadeFiltersGiveTheDenseFormsOutputs) {
  for (int axis = 0; axis < 2; ++axis) {
    const L1Design dc = reference_l1(axis), dd = reference_l1_dense(axis);
    ASSERT_TRUE(dc.cascade);
    ASSERT_FALSE(dd.cascade);
    // the cascade's poles are the dense F's eigenvalues (the double ones exactly double)
    EXPECT_EQ(dc.Fu(3, 3), dc.Fu(4, 4));
    EXPECT_EQ(dc.Fu(1, 1), dc.Fu(2, 2));
    EXPECT_NEAR(dc.Fu.trace(), dd.Fu.trace(), kDouble ? 1e-10 : 1e-5);
    EXPECT_NEAR(dc.Fc.trace(), dd.Fc.trace(), kDouble ? 1e-10 : 1e-6);
    EXPECT_NEAR(l1_filter_dc_gain(dc), 1, kDouble ? 1e-9 : 1e-4);
    L1State sc, sd;
    std::mt19937 rng(17 + axis);
    std::uniform_real_distribution<double> u(-1, 1);
    real worst_m = 0, worst_u = 0, scale_m = 0, scale_u = 0;
    for (int k = 0; k < 20000; ++k) {  // 40 s
      const L1Input in{real(0.1 * u(rng)), real(0.02 * u(rng)), real(0.2 * u(rng)), real(0.01 * u(rng)),
                       real(0.01 * u(rng)), real(0.2 * u(rng))};
      sc.tau_model = sd.tau_model = real(0.005 * u(rng));
      const L1Output oc = l1_update(dc, sc, in), od = l1_update(dd, sd, in);
      worst_m = std::max(worst_m, std::abs(oc.u_matched - od.u_matched));
      worst_u = std::max(worst_u, std::abs(oc.u_unmatched - od.u_unmatched));
      scale_m = std::max(scale_m, std::abs(od.u_matched));
      scale_u = std::max(scale_u, std::abs(od.u_unmatched));
    }
    EXPECT_GT(scale_m, real(1e-3));
    EXPECT_GT(scale_u, real(1e-3));
    EXPECT_LT(worst_m, (kDouble ? real(1e-8) : real(1e-5)) * scale_m) << worst_m / scale_m;
    EXPECT_LT(worst_u, (kDouble ? real(1e-8) : real(1e-5)) * scale_u) << worst_u / scale_u;
  }
}

// C H1^-1 H2 is biproper in phi's channel only (the other inputs do not enter phi'): the
// design's D is zero past its first entry, exactly, and the cascade form includes that. A
// design with another D (here a nonzero second entry) is not taken for the cascade form and
// runs the dense update, which reads every entry of D.
TEST(L1, OnlyPhisChannelIsBiproperAndAnotherDRunsDense) {
  for (int axis = 0; axis < 2; ++axis) {
    L1Design dc = reference_l1(axis);
    ASSERT_TRUE(dc.cascade);
    EXPECT_NE(dc.Du[0], 0);
    for (int j = 1; j < 5; ++j) EXPECT_EQ(dc.Du[j], 0) << j;
    L1Design dx = dc;
    dx.Du[1] = real(0.5);
    l1_detect_form(dx);
    EXPECT_FALSE(dx.cascade);
    // from the same state (a few steps of the design's own), one step of each: the same
    // estimates, and u_unmatched apart by exactly the extra D's share, -0.5 s2[1]
    L1State sc;
    sc.tau_model = real(0.001);
    for (int k = 0; k < 4; ++k) {
      const L1Input in{real(0.01 * k), real(0.02 - 0.01 * k), real(-0.1 + 0.03 * k), real(0.001 * k),
                       real(0.002), real(-0.05 + 0.02 * k)};
      l1_update(dc, sc, in);
    }
    L1State sx = sc;
    const L1Input in{real(0.03), real(-0.01), real(-0.02), real(0.004), real(0.002), real(0.01)};
    const L1Output oc = l1_update(dc, sc, in), ox = l1_update(dx, sx, in);
    EXPECT_EQ(ox.sigma_m, oc.sigma_m);
    EXPECT_EQ(ox.sigma_um, oc.sigma_um);
    ASSERT_GT(std::abs(ox.sigma_um[1]), real(1e-6));
    const real scale = std::abs(oc.u_unmatched) + std::abs(ox.sigma_um[1]) + std::abs(dc.Du[0] * ox.sigma_um[0]);
    EXPECT_NEAR(ox.u_unmatched - oc.u_unmatched, -real(0.5) * ox.sigma_um[1], (kDouble ? 1e-12 : 1e-6) * scale);
  }
}

// validate(L1Design) refuses a NaN or an infinity in any coefficient the update reads (the
// last of each matrix, its first and one inside), and takes the design as made.
TEST(L1, ValidateRefusesANonFiniteCoefficientOfEachMatrix) {
  const FlightControllerParams p = reference_flight_controller_params();
  const L1Design d0 = reference_l1(0);
  ASSERT_EQ(validate(d0, p.l1), Status::ok);
  auto refuses = [&](auto member, int i, real v) {
    L1Design d = d0;
    (d.*member).data()[i] = v;
    return validate(d, p.l1) == Status::invalid_input;
  };
  const real bad[] = {std::numeric_limits<real>::quiet_NaN(), std::numeric_limits<real>::infinity()};
  for (real v : bad) {
    for (int i : {0, 7, 35}) {
      EXPECT_TRUE(refuses(&L1Design::K, i, v)) << i;
      EXPECT_TRUE(refuses(&L1Design::eAT, i, v)) << i;
    }
    for (int i : {0, 5}) {
      EXPECT_TRUE(refuses(&L1Design::PhiBr, i, v)) << i;
      EXPECT_TRUE(refuses(&L1Design::PhiBm, i, v)) << i;
    }
    EXPECT_TRUE(refuses(&L1Design::PhiBum, 29, v));
    EXPECT_TRUE(refuses(&L1Design::Fc, 3, v));
    EXPECT_TRUE(refuses(&L1Design::Gc, 1, v));
    EXPECT_TRUE(refuses(&L1Design::Hc, 1, v));
    EXPECT_TRUE(refuses(&L1Design::Fu, 24, v));
    EXPECT_TRUE(refuses(&L1Design::Gu, 24, v));
    EXPECT_TRUE(refuses(&L1Design::Hu, 4, v));
    EXPECT_TRUE(refuses(&L1Design::Du, 4, v));
  }
}

// The same step response of the augmented loop (a reference step and a matched
// disturbance) with either realisation (measured: 2e-8 of u_a in double, 3e-6 in float).
TEST(L1, CascadeFiltersGiveTheDenseFormsStepResponse) {
  L1Run rc, rd;
  rd.d = reference_l1_dense(0);
  real worst_ua = 0, worst_x = 0, scale_ua = 0;
  for (int k = 0; k < 1500; ++k) {
    const real r = k >= 500 ? real(0.1) : 0;
    const real sg = k >= 100 ? real(0.03) : 0;
    const L1Output oc = rc.step(r, sg), od = rd.step(r, sg);
    worst_ua = std::max(worst_ua, std::abs(oc.u_a - od.u_a));
    scale_ua = std::max(scale_ua, std::abs(od.u_a));
    worst_x = std::max(worst_x, std::abs(rc.plant.x(0) - rd.plant.x(0)));
  }
  EXPECT_GT(scale_ua, real(0.02));
  EXPECT_LT(worst_ua, (kDouble ? real(1e-7) : real(1e-5)) * scale_ua) << worst_ua / scale_ua;
  EXPECT_LT(worst_x, kDouble ? real(1e-8) : real(1e-6)) << worst_x;  // rad, of the 0.1 rad step
}

TEST(Mixer, InverseReproducesItsInputAndSaturationKeepsAttitude) {
  const QuadParams q = reference_flight_controller_params().quad;
  const MixerParams mp{q};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mat4 A = mixer_matrix(q), Ai = mixer_inverse(q);
  EXPECT_LT((A * Ai - Mat4::Identity()).cwiseAbs().maxCoeff(), kDouble ? 1e-12 : 1e-5);
  for (int k = 0; k < 200; ++k) {
    const Vec4 w(real(10.8 + 2 * u(rng)), real(0.1 * u(rng)), real(0.1 * u(rng)), real(0.01 * u(rng)));
    const MixerOutput o = mixer_update(mp, w);
    ASSERT_FALSE(o.saturated);
    const Vec4 back = mixer_wrench(q, o.omega);
    EXPECT_LT(((back - w).array() / Vec4(10, 0.1, 0.1, 0.01).array()).abs().maxCoeff(), kDouble ? 1e-9 : 1e-4);
  }
  // Full thrust with a large roll demand: roll kept whole, thrust reduced.
  const real Tmax = 4 * q.k_F * q.omega_max * q.omega_max;
  const MixerOutput o = mixer_update(mp, Vec4(real(0.95) * Tmax, real(0.5), 0, real(0.05)));
  EXPECT_TRUE(o.thrust_limited);
  EXPECT_EQ(o.rp_scale, 1);
  EXPECT_NEAR(o.wrench_achieved[1], real(0.5), 1e-4);
  EXPECT_LT(o.wrench_achieved[0], real(0.95) * Tmax);
  EXPECT_LT(o.yaw_scale, 1);  // yaw last
  EXPECT_LE(o.omega.maxCoeff(), q.omega_max * (1 + 1e-6));
  EXPECT_GE(o.omega.minCoeff(), q.omega_min * (1 - 1e-6));
  // Non-finite wrench: idle, flagged.
  const MixerOutput bad = mixer_update(mp, Vec4(kNaN, 0, 0, 0));
  EXPECT_TRUE(bad.saturated);
  EXPECT_TRUE(bad.omega.allFinite());
}

TEST(EeHold, PutsTheEndEffectorOnTargetUnderATiltedYawedAirframe) {
  const FlightControllerParams p = reference_flight_controller_params();
  EeHoldState s;
  const Vec3 pos(real(1.0), real(-2.0), real(1.5));
  const Mat3 R = rotation_from_euler(Vec3(real(0.15), real(-0.1), real(2.3)));
  const Vec3 target = pos + R * (p.ee_hold.delta_mount_B + Vec3(real(0.03), real(-0.05), real(-0.19)));
  const EeHoldOutput o = ee_hold_update(p.ee_hold, s, EeHoldInput{target, pos, R});
  ASSERT_EQ(o.status, Status::ok);
  ASSERT_FALSE(o.held);
  Vec3 pD;
  ASSERT_EQ(delta_fk(p.ee_hold.geom, o.theta_cmd, pD), Status::ok);
  const Vec3 ee_W = pos + R * (p.ee_hold.delta_mount_B + pD);
  EXPECT_LT((ee_W - target).norm(), kDouble ? 1e-10 : 2e-5);
  // Out of the workspace: the last reachable command is held and flagged.
  const EeHoldOutput far = ee_hold_update(p.ee_hold, s, EeHoldInput{pos + Vec3(0, 0, -2), pos, R});
  EXPECT_TRUE(far.held);
  EXPECT_NE(far.status, Status::ok);
  EXPECT_EQ(far.theta_cmd, o.theta_cmd);
}

TEST(EeHold, CorrectionAuthorityClipsAroundTheNominal) {
  FlightControllerParams p = reference_flight_controller_params();
  EXPECT_EQ(p.ee_hold.max_correction, 0);  // unlimited unless a plan asks
  p.ee_hold.max_correction = real(0.04);
  const real cmax = p.ee_hold.max_correction;
  EeHoldState s;
  const Vec3 pos(0, 0, 1), n_D(0, 0, real(-0.18));
  const Mat3 R = rotation_from_euler(Vec3(real(0.1), 0, real(0.5)));
  // 30 mm off the nominal: inside the authority, eq. 3.11 in full
  const Vec3 c_in(real(0.03), 0, 0), c_out(0, real(0.09), real(-0.03));
  EeHoldInput in{pos + R * (p.ee_hold.delta_mount_B + n_D + c_in), pos, R};
  in.nominal_D = n_D;
  EeHoldOutput o = ee_hold_update(p.ee_hold, s, in);
  EXPECT_FALSE(o.clipped);
  EXPECT_LT((o.target_D - (n_D + c_in)).norm(), kDouble ? 1e-12 : 1e-6);
  // 95 mm off: cut to max_correction along the same direction
  in.target_W = pos + R * (p.ee_hold.delta_mount_B + n_D + c_out);
  o = ee_hold_update(p.ee_hold, s, in);
  EXPECT_TRUE(o.clipped);
  EXPECT_NEAR((o.target_D - n_D).norm(), cmax, kDouble ? 1e-12 : 1e-6);
  EXPECT_LT(((o.target_D - n_D).normalized() - c_out.normalized()).norm(), kDouble ? 1e-12 : 1e-5);
  // no nominal (NaN): unlimited
  in.nominal_D = Vec3::Constant(std::numeric_limits<real>::quiet_NaN());
  o = ee_hold_update(p.ee_hold, s, in);
  EXPECT_FALSE(o.clipped);
  EXPECT_LT((o.target_D - (n_D + c_out)).norm(), kDouble ? 1e-12 : 1e-6);
}

TEST(Ctf, BuiltInDeltaModelStaticsAndVariants) {
  FlightControllerParams p = reference_flight_controller_params();
  const Vec3 g_B(0, 0, real(-9.81));
  // centred and static: no torque about x or y for every variant
  Vec3 th;
  ASSERT_EQ(delta_ik(p.ctf.geom, Vec3(0, 0, real(-0.18)), th), Status::ok);
  for (DeltaModel m : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
    p.ctf.model = m;
    Vec3 T;
    ASSERT_EQ(delta_arm_reaction(&p.ctf, th, Vec3::Zero(), Vec3::Zero(), g_B, T), Status::ok);
    EXPECT_LT(T.head<2>().norm(), 1e-6);
  }
  // platform 80 mm to +y: the arm's weight pulls about -x; the full model's torque
  // is at least the platform's weight moment, m_p g y
  ASSERT_EQ(delta_ik(p.ctf.geom, Vec3(0, real(0.08), real(-0.18)), th), Status::ok);
  p.ctf.model = DeltaModel::full;
  Vec3 T;
  ASSERT_EQ(delta_arm_reaction(&p.ctf, th, Vec3::Zero(), Vec3::Zero(), g_B, T), Status::ok);
  EXPECT_LT(T.x(), -p.ctf.inertia.platform_mass * real(9.81) * real(0.08));
  EXPECT_LT(std::abs(T.y()), real(0.1) * std::abs(T.x()));
  // the platform motion used by the adapter matches the kinematics' joint motion
  Vec3 pD, vD, aD;
  const Vec3 thd(real(0.3), real(-0.2), real(0.1)), thdd(real(1), real(2), real(-1));
  ASSERT_EQ(delta_platform_motion(p.ctf.geom, th, thd, thdd, pD, vD, aD), Status::ok);
  DeltaJointMotion jm;
  ASSERT_EQ(delta_joint_motion(p.ctf.geom, pD, vD, aD, jm, false), Status::ok);
  EXPECT_LT((jm.theta_dot - thd).norm(), kDouble ? 1e-9 : 1e-3);
  EXPECT_LT((jm.theta_ddot - thdd).norm(), kDouble ? 1e-8 : 1e-2);
  // CTF output cancels it: u_ff = -T once the servo model sits at the command
  CtfState cs;
  CtfOutput o;
  for (int k = 0; k < 2000; ++k) o = ctf_update(p.ctf, cs, ArmReactionModel{}, CtfInput{th, g_B, Vec3::Zero()}, real(0.002));
  EXPECT_EQ(o.status, Status::ok);
  EXPECT_FALSE(o.external_model);
  EXPECT_LT((o.torque_ff_B + T).norm(), kDouble ? 1e-9 : 1e-4);
}

// The CTF's wrench (by momentum) is the Newton-Euler's force_D and torque_D moved to the
// CoM, every variant, at seeded random joint states; the step's own (its parameters not
// checked again) is the checked function's.
TEST(Ctf, ArmWrenchIsTheNewtonEulerWrenchAtTheCoM) {
  FlightControllerParams fp = reference_flight_controller_params();
  CtfParams& p = fp.ctf;
  const DeltaGeometry& g = p.geom;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> th01(g.theta_min, g.theta_max);
  std::normal_distribution<double> n01(0, 1);
  const real tol = kDouble ? real(1e-12) : real(1e-5);
  int n = 0;
  for (int k = 0; k < 2000 && n < 500; ++k) {
    const Vec3 th(real(th01(rng)), real(th01(rng)), real(th01(rng)));
    const Vec3 thd(real(4 * n01(rng)), real(4 * n01(rng)), real(4 * n01(rng)));
    const Vec3 thdd(real(150 * n01(rng)), real(150 * n01(rng)), real(150 * n01(rng)));
    const Vec3 g_B(real(3 * n01(rng)), real(3 * n01(rng)), real(-9.81 + 3 * n01(rng)));
    DeltaPose pose;
    if (delta_pose(g, th, pose) != Status::ok || pose.jacobian != Status::ok) continue;
    Vec3 v, a;
    if (delta_platform_motion(g, pose, thd, thdd, v, a) != Status::ok) continue;
    ++n;
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      p.model = model;
      DeltaDynamics d;
      ASSERT_EQ(delta_dynamics(g, p.inertia, pose, thd, thdd, a, g_B, model, d), Status::ok);
      Vec3 F_ref, T_ref, F, T;
      delta_wrench_to_body(d.force_D, d.torque_D, p.mount_B, F_ref, T_ref);
      ASSERT_EQ(delta_arm_wrench(p, th, thd, thdd, g_B, F, T), Status::ok);
      const real scale = F_ref.norm() + T_ref.norm() / g.lower_arm + real(0.2) * (g_B.norm() + a.norm());
      EXPECT_LT((F - F_ref).norm(), tol * scale) << k;
      EXPECT_LT((T - T_ref).norm(), tol * scale * g.lower_arm) << k;
    }
  }
  EXPECT_EQ(n, 500);
  // the step: its torque and force are delta_arm_wrench's at the predicted joint state
  p.model = DeltaModel::full;
  CtfState cs;
  CtfOutput o;
  for (int k = 0; k < 50; ++k) {
    const Vec3 cmd(real(0.3 + 0.2 * std::sin(0.3 * k)), real(0.5), real(0.4 - 0.1 * k / 50.0));
    ctf_update_into(p, cs, ArmReactionModel{}, CtfInput{cmd, Vec3(real(0.5), 0, real(-9.8)), Vec3::Zero()},
                    real(0.002), o);
    ASSERT_EQ(o.status, Status::ok);
    Vec3 F, T;
    ASSERT_EQ(delta_arm_wrench(p, o.theta, o.theta_dot, o.theta_ddot, Vec3(real(0.5), 0, real(-9.8)), F, T),
              Status::ok);
    EXPECT_TRUE(F == o.force_arm_B && T == o.torque_arm_B) << k;
  }
  // the checked function refuses an inertia validate rejects
  p.inertia.upper_arm_mass = -1;
  Vec3 F, T;
  EXPECT_EQ(delta_arm_wrench(p, o.theta, o.theta_dot, o.theta_ddot, Vec3(0, 0, real(-9.8)), F, T),
            Status::invalid_input);
}

// The in-place step writes every output: into a stale output (the last step's, or garbage)
// it gives what the value-returning step gives, on full steps and the ones between.
TEST(FlightController, InPlaceStepWritesEveryOutput) {
  FlightControllerParams p = reference_flight_controller_params();
  p.enable_ee_hold = true;
  FlightController a, b;
  ASSERT_EQ(a.init(p), Status::ok);
  ASSERT_EQ(b.init(p), Status::ok);
  FlightControllerOutput kept;
  for (int k = 0; k < 60; ++k) {
    Sensors sn;
    sn.att = Vec3(real(0.01) * std::sin(real(0.1) * k), real(-0.02), real(0.1));
    sn.rate_B = Vec3(real(0.05), real(-0.03) * std::cos(real(0.2) * k), 0);
    sn.accel_B = Vec3(0, real(0.1), real(-0.2));
    Setpoints sp;
    sp.ee_target_W = Vec3(real(0.01) * k / 60, 0, real(-0.25));
    sp.theta = Vec3::Constant(real(0.4));
    if (k == 30) std::memset(static_cast<void*>(&kept), 0xFF, sizeof kept);  // NaN everywhere
    const FlightControllerOutput o = a.step(real(0.002), sn, sp);
    b.step(real(0.002), sn, sp, kept);
    const Telemetry &t = o.telemetry, &u = kept.telemetry;
    ASSERT_EQ(o.omega, kept.omega);
    ASSERT_EQ(o.theta_cmd, kept.theta_cmd);
    ASSERT_EQ(t.flags, u.flags);
    ASSERT_EQ(t.pos_tick, u.pos_tick);
    ASSERT_EQ(t.servo_tick, u.servo_tick);
    ASSERT_EQ(t.torque_cmd_B, u.torque_cmd_B);
    ASSERT_EQ(t.ctf.torque_arm_B, u.ctf.torque_arm_B);
    ASSERT_EQ(t.ctf.platform_D, u.ctf.platform_D);
    ASSERT_EQ(t.ee.theta_cmd, u.ee.theta_cmd);
    ASSERT_EQ(t.ee.target_D, u.ee.target_D);
    ASSERT_EQ(t.l1[0].x_tilde, u.l1[0].x_tilde);
    ASSERT_EQ(t.l1[1].sigma_um, u.l1[1].sigma_um);
    ASSERT_EQ(t.mixer.wrench_achieved, u.mixer.wrench_achieved);
    ASSERT_EQ(t.position.att_cmd, u.position.att_cmd);
    ASSERT_EQ(t.attitude.torque_B, u.attitude.torque_B);
  }
}

TEST(FlightController, NonFiniteInputsNeverReachTheOutputs) {
  FlightController fc;
  ASSERT_EQ(fc.init(reference_flight_controller_params()), Status::ok);
  Sensors sn;
  Setpoints sp;
  sp.theta = Vec3::Constant(real(0.6));
  for (int k = 0; k < 100; ++k) fc.step(real(0.002), sn, sp);
  Sensors bad = sn;
  bad.rate_B[0] = kNaN;
  bad.att[1] = std::numeric_limits<real>::infinity();
  Setpoints badsp = sp;
  badsp.pos_W[2] = kNaN;
  for (int k = 0; k < 200; ++k) {
    const FlightControllerOutput o = fc.step(real(0.002), bad, badsp);
    ASSERT_TRUE(o.omega.allFinite());
    ASSERT_TRUE(o.theta_cmd.allFinite());
    ASSERT_TRUE(o.telemetry.flags & kFlagSensorHold);
    ASSERT_TRUE(o.telemetry.flags & kFlagSetpointHold);
    if (k > 60) {
      ASSERT_TRUE(o.telemetry.flags & kFlagFailsafe);  // past 0.1 s
    }
  }
  const FlightControllerOutput nan_dt = fc.step(kNaN, sn, sp);
  EXPECT_TRUE(nan_dt.omega.allFinite());
  // back to good data: no hold or failsafe flags
  const FlightControllerOutput o = fc.step(real(0.002), sn, sp);
  EXPECT_FALSE(o.telemetry.flags & (kFlagSensorHold | kFlagFailsafe | kFlagSetpointHold));
}

// The held inputs, field by field: a step with one setpoint field and one sensor field not
// finite gives what the same step gives with the last finite values of those two fields and
// the new values of every other (only the hold flags differ), and holds the two; finite
// values whose sum overflows are taken as they are.
TEST(FlightController, InputsAreHeldFieldByField) {
  FlightControllerParams p = reference_flight_controller_params();
  p.enable_ee_hold = true;
  FlightController a, b;
  ASSERT_EQ(a.init(p), Status::ok);
  ASSERT_EQ(b.init(p), Status::ok);
  const auto inputs = [](int k, Sensors& sn, Setpoints& sp) {
    const real t = real(0.002) * k;
    sn.pos_W = Vec3(real(0.01) * std::sin(3 * t), 0, real(-0.01) * t);
    sn.vel_W = Vec3(real(0.03) * std::cos(3 * t), real(0.01), 0);
    sn.att = Vec3(real(0.02) * std::sin(5 * t), real(-0.01), real(0.1));
    sn.rate_B = Vec3(real(0.1) * std::cos(5 * t), 0, 0);
    sn.accel_B = Vec3(0, real(0.1), real(-0.2));
    sp.pos_W = Vec3(real(0.05) * t, 0, 0);
    sp.acc_W = Vec3(real(0.1) * std::sin(t), 0, 0);
    sp.ee_target_W = Vec3(real(0.01), 0, real(-0.25));
    sp.theta = Vec3::Constant(real(0.4) + real(0.1) * t);
  };
  Sensors sn;
  Setpoints sp;
  for (int k = 0; k < 20; ++k) {
    inputs(k, sn, sp);
    a.step(real(0.002), sn, sp);
    b.step(real(0.002), sn, sp);
  }
  const Vec3 vel_last = sn.vel_W, acc_last = sp.acc_W;
  for (int k = 20; k < 30; ++k) {
    inputs(k, sn, sp);
    Sensors bad_sn = sn, held_sn = sn;
    Setpoints bad_sp = sp, held_sp = sp;
    bad_sn.vel_W[1] = kNaN;
    held_sn.vel_W = vel_last;
    bad_sp.acc_W[0] = std::numeric_limits<real>::infinity();
    held_sp.acc_W = acc_last;
    const FlightControllerOutput oa = a.step(real(0.002), bad_sn, bad_sp);
    const FlightControllerOutput ob = b.step(real(0.002), held_sn, held_sp);
    ASSERT_EQ(oa.telemetry.flags, ob.telemetry.flags | kFlagSensorHold | kFlagSetpointHold);
    ASSERT_FALSE(ob.telemetry.flags & (kFlagSensorHold | kFlagSetpointHold));
    ASSERT_EQ(oa.omega, ob.omega);
    ASSERT_EQ(oa.theta_cmd, ob.theta_cmd);
    ASSERT_EQ(oa.telemetry.torque_cmd_B, ob.telemetry.torque_cmd_B);
    ASSERT_EQ(oa.telemetry.position.acc_des_W, ob.telemetry.position.acc_des_W);
    ASSERT_EQ(a.state().last_sensors.vel_W, vel_last);
    ASSERT_EQ(a.state().last_sensors.att, sn.att);
    ASSERT_EQ(a.state().last_setpoints.acc_W, acc_last);
    ASSERT_EQ(a.state().last_setpoints.theta, sp.theta);
  }
  // finite, their sum not: taken, no hold
  Setpoints big = sp;
  big.pos_W = Vec3::Constant(std::numeric_limits<real>::max());
  const FlightControllerOutput o = a.step(real(0.002), sn, big);
  EXPECT_FALSE(o.telemetry.flags & kFlagSetpointHold);
  EXPECT_EQ(a.state().last_setpoints.pos_W, big.pos_W);
  EXPECT_TRUE(o.omega.allFinite());
}

TEST(ArmFeedforward, PreviewDelaysTheGoalAndLeadsTheModel) {
  // a joint reference ramp; the preview is the reference H = servo_lead + preview_lead ahead
  FlightControllerParams p = reference_flight_controller_params();
  p.enable_preview = true;
  FlightController fc, plain;
  ASSERT_EQ(fc.init(p), Status::ok);
  p.enable_preview = false;
  ASSERT_EQ(plain.init(p), Status::ok);
  const real dt = real(0.002), H = p.arm_ff.servo_lead + p.arm_ff.preview_lead;
  auto ref = [](real t) { return Vec3::Constant(real(0.5) + real(0.2) * (t > 1 ? t - 1 : 0)); };
  Sensors sn;
  FlightControllerOutput o, q;
  for (int k = 0; k < 750; ++k) {
    const real t = k * dt;
    Setpoints sp;
    sp.theta = ref(t);
    Setpoints spp = sp;
    spp.theta_ahead = ref(t + H);
    o = fc.step(dt, sn, spp);
    q = plain.step(dt, sn, sp);
    ASSERT_TRUE(o.telemetry.flags & kFlagPreview);
  }
  // at t = 1.498 s (the last servo tick at 1.49 s): the goal is the reference servo_lead ahead
  EXPECT_NEAR(o.theta_cmd[0], ref(real(1.49) + p.arm_ff.servo_lead)[0], 1e-4);
  EXPECT_NEAR(q.theta_cmd[0], ref(real(1.49))[0], 1e-4);
  // the CTF's model runs preview_lead ahead of the plain one's (same ramp, same lag)
  EXPECT_NEAR(o.telemetry.ctf.theta[0] - q.telemetry.ctf.theta[0], real(0.2) * H, 2e-3);
  // no preview in the setpoint (NaN): exactly the plain controller
  FlightController fb;
  p.enable_preview = true;
  ASSERT_EQ(fb.init(p), Status::ok);
  for (int k = 0; k < 300; ++k) {
    Setpoints sp;
    sp.theta = ref(k * dt);
    const FlightControllerOutput a = fb.step(dt, sn, sp);
    ASSERT_FALSE(a.telemetry.flags & kFlagPreview);
    if (k == 299) {
      FlightController ref_fc;
      p.enable_preview = false;
      ASSERT_EQ(ref_fc.init(p), Status::ok);
      FlightControllerOutput b;
      for (int j = 0; j < 300; ++j) {
        Setpoints s2;
        s2.theta = ref(j * dt);
        b = ref_fc.step(dt, sn, s2);
      }
      EXPECT_EQ(a.theta_cmd, b.theta_cmd);
      EXPECT_EQ(a.omega, b.omega);
    }
  }
}

// The present-load register as the plant reads it (dqp::servo_load_reading): the torque plus
// noise, its magnitude quantised to 10 bits of 2.6 N m.
Vec3 load_register(const Vec3& tau, std::mt19937& rng, real sigma) {
  std::normal_distribution<double> n01(0, 1);
  const real lsb = real(2.6 / 1023);
  Vec3 r;
  for (int i = 0; i < 3; ++i) {
    const real x = tau[i] + sigma * real(n01(rng));
    r[i] = std::copysign(std::fmin(real(1023), std::nearbyint(std::fabs(x) / lsb)) * lsb, x);
  }
  return r;
}

// The mass from the servos' load: readings of the dynamics' static torques with a 50 g
// payload (quantised, with one step of noise) give the mass within what the register
// resolves: a bias of half a step on every joint moves m by |s|_1 lsb / 2 / |s|^2; readings
// while moving, non-finite ones and one asking for more than payload_max leave it bounded.
TEST(ArmFeedforward, PayloadFromTheServoLoadMatchesTheDynamics) {
  const FlightControllerParams fp = reference_flight_controller_params();
  const ArmFeedforwardParams& p = fp.arm_ff;
  const DeltaGeometry& g = fp.ctf.geom;
  const real m_true = real(0.05), dt = real(0.01), lsb = real(2.6 / 1023);
  std::mt19937 rng(3);
  for (const Vec3& pD : {Vec3(0, 0, real(-0.18)), Vec3(real(0.03), real(-0.02), real(-0.21))}) {
    const Vec3 gv(real(0.3), real(-0.2), real(-9.8));
    Vec3 th;
    ASSERT_EQ(delta_ik(g, pD, th), Status::ok);
    DeltaInertia mi = fp.ctf.inertia;
    mi.payload_mass = m_true;
    DeltaDynamics d;
    ASSERT_EQ(delta_dynamics(g, mi, pD, Vec3::Zero(), Vec3::Zero(), gv, fp.ctf.model, d), Status::ok);
    Vec3 tau_arm, s;
    ASSERT_EQ(delta_static_load(g, fp.ctf.inertia, th, gv, fp.ctf.model, tau_arm, s), Status::ok);
    const real tol = s.cwiseAbs().sum() * lsb / 2 / s.squaredNorm();
    EXPECT_LT(tol, real(0.005));  // the register resolves the mass to a few grams
    PayloadLoadState st;
    real m = 0;
    for (int k = 0; k < 300; ++k) m = payload_load_update(p, st, load_register(d.tau, rng, lsb), tau_arm, s, true, dt);
    EXPECT_NEAR(m, m_true, tol) << pD.transpose();
    // moving (not slow), or non-finite: unchanged
    const real before = m;
    for (int k = 0; k < 50; ++k) {
      m = payload_load_update(p, st, Vec3::Constant(real(2)), tau_arm, s, false, dt);
      m = payload_load_update(p, st, Vec3::Constant(kNaN), tau_arm, s, true, dt);
    }
    EXPECT_EQ(m, before);
    // a load far beyond the rated payload: clamped
    for (int k = 0; k < 300; ++k) m = payload_load_update(p, st, tau_arm + real(2) * s, tau_arm, s, true, dt);
    EXPECT_EQ(m, p.payload_max);
    for (int k = 0; k < 300; ++k) m = payload_load_update(p, st, tau_arm - real(0.1) * s, tau_arm, s, true, dt);
    EXPECT_EQ(m, real(0));
  }
}

// Through the FlightController: the servos report the static load of the rest pose with a
// 50 g payload; the estimate in the telemetry reaches it, and the CTF model's reaction force
// carries it into the position loop (force_ff_B: the payload's weight, upward).
TEST(FlightController, PayloadEstimateFromTheServoLoad) {
  FlightControllerParams p = reference_flight_controller_params();
  p.enable_ctf = true;
  p.enable_payload_estimate = true;
  p.enable_force_ff = true;
  FlightController fc;
  ASSERT_EQ(fc.init(p), Status::ok);
  const Vec3 pD(0, 0, real(-0.18)), gv(0, 0, -p.position.gravity);
  Vec3 th;
  ASSERT_EQ(delta_ik(p.ctf.geom, pD, th), Status::ok);
  DeltaInertia mi = p.ctf.inertia;
  mi.payload_mass = real(0.05);
  DeltaDynamics d;
  ASSERT_EQ(delta_dynamics(p.ctf.geom, mi, pD, Vec3::Zero(), Vec3::Zero(), gv, p.ctf.model, d), Status::ok);
  std::mt19937 rng(5);
  Sensors sn;
  sn.theta_meas = th;
  Setpoints sp;
  sp.theta = th;
  FlightControllerOutput o;
  for (int k = 0; k < 2500; ++k) {  // 5 s
    if (k % 5 == 0) sn.tau_load = load_register(d.tau, rng, real(2.6 / 1023));
    o = fc.step(real(0.002), sn, sp);
  }
  EXPECT_NEAR(o.telemetry.payload.mass, real(0.05), real(0.003));
  EXPECT_EQ(o.telemetry.payload.offset_D, Vec3(Vec3::Zero()));
  EXPECT_NEAR(o.telemetry.force_ff_B.z(), o.telemetry.payload.mass * p.position.gravity, real(0.01));
  // no readings: the residual-torque estimator (the path without loads) is not mixed in
  sn.tau_load.setConstant(kNaN);
  for (int k = 0; k < 500; ++k) o = fc.step(real(0.002), sn, sp);
  EXPECT_NEAR(o.telemetry.payload.mass, real(0.05), real(0.003));
}

TEST(ArmFeedforward, PayloadEstimateCovarianceMadeSymmetric) {
  // a covariance off symmetry by 1e-6 (rounding of the updates) comes out of a quasi-static
  // update exactly symmetric: each mirrored pair set to its mean
  ArmFeedforwardParams p = reference_flight_controller_params().arm_ff;
  p.payload_sigma_mc = real(1e-3);
  PayloadEstimatorState s;
  payload_estimate_reset(p, s);
  s.static_time = 10 * p.payload_tau;  // past the filters' settling: the update runs
  s.samples = 1;
  s.P(0, 1) += real(1e-6);
  s.P(2, 0) -= real(2e-6);
  const Vec3 g(0, 0, real(-9.81)), r(0, real(0.08), real(-0.22));
  const PayloadEstimate e = payload_estimate_update(p, s, Vec3(real(0.01), real(0.002), 0), Vec3::Zero(), r, g,
                                                    true, real(0.002));
  ASSERT_TRUE(std::isfinite(e.mass));
  EXPECT_TRUE(s.P == s.P.transpose()) << s.P;
}

TEST(ArmFeedforward, PayloadEstimateConvergesAndStaysBounded) {
  ArmFeedforwardParams p = reference_flight_controller_params().arm_ff;
  p.payload_sigma_mc = real(1e-3);  // the offset estimated: two poses make it observable
  const Vec3 g(0, 0, real(-9.81));
  const real m = real(0.025), dt = real(0.002);
  const Vec3 c(real(0.004), real(-0.006), 0);  // payload offset in D
  PayloadEstimatorState s;
  payload_estimate_reset(p, s);
  PayloadEstimate e;
  // two static poses (platform 80 mm to +y, then centred), 4 s each; residual = the true static torque
  for (int k = 0; k < 4000; ++k) {
    const Vec3 r = Vec3(0, k < 2000 ? real(0.08) : real(0.0), real(-0.22));
    const Vec3 tau = m * (r + c).cross(g);
    const Vec3 model = e.mass * (r + e.offset_D).cross(g);
    e = payload_estimate_update(p, s, Vec3(tau.x() - model.x(), tau.y() - model.y(), 0), model, r, g, true, dt);
    ASSERT_TRUE(std::isfinite(e.mass) && e.mass >= 0 && e.offset_D.allFinite());
    if (k == 1999) {
      EXPECT_NEAR(e.mass * (real(0.08) + e.offset_D.y()), m * (real(0.08) + c.y()), real(2e-4));
    }
  }
  EXPECT_NEAR(e.mass, m, real(1.5e-3));
  EXPECT_NEAR(e.offset_D.y(), c.y(), real(2e-3));
  EXPECT_NEAR(e.offset_D.x(), c.x(), real(2e-3));
  // a residual that asks for negative mass, and non-finite inputs: bounded, finite
  for (int k = 0; k < 3000; ++k) {
    const Vec3 r(0, real(0.08), real(-0.22));
    const Vec3 bad = k % 7 == 0 ? Vec3::Constant(kNaN) : Vec3(real(0.5), 0, 0);
    e = payload_estimate_update(p, s, bad, Vec3::Zero(), r, g, true, dt);
    ASSERT_TRUE(std::isfinite(e.mass) && e.mass >= 0 && e.mass <= p.payload_max && e.offset_D.allFinite());
  }
  EXPECT_EQ(e.mass, real(0));
}
