// The realistic platform effects (issue 15): leg friction and payload in the true dynamics
// (common/plant/platform_plant.h), actuator lag, transport delay and encoder effects
// (common/plant/platform_effects.h), each against its analytic response.

#include "common/plant/platform_effects.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "common/kinematics/kinematics.h"
#include "common/math/rotation.h"
#include "common/plant/platform_plant.h"
#include "tests/unit/test_util.h"

// Every global allocation of the test binary is counted, so that a test can show that a call
// allocates nothing at all: Eigen's set_is_malloc_allowed sees only Eigen's own allocations,
// not those of std containers or of <random>.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace stewart {
namespace {

constexpr double kPi = 3.14159265358979323846;

PlantModel Model() {
  PlantModel m;
  m.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  return m;
}

bool SameBits(const Vector6d& a, const Vector6d& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 6) == 0;
}

std::string ErrorOf(const PlatformEffectsParams& p) {
  try {
    ValidatePlatformEffects(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// PlatformEffects: actuator lag, delay, encoders.

TEST(PlatformEffectsTest, AnyEffectAndValidation) {
  PlatformEffectsParams p;
  EXPECT_FALSE(AnyEffect(p));
  EXPECT_EQ(ErrorOf(p), "");
  auto with = [](auto set) {
    PlatformEffectsParams q;
    set(q);
    return q;
  };
  EXPECT_TRUE(AnyEffect(with([](auto& q) { q.actuator_bandwidth = 10.0; })));
  EXPECT_TRUE(AnyEffect(with([](auto& q) { q.delay_periods = 1; })));
  EXPECT_TRUE(AnyEffect(with([](auto& q) { q.encoder_resolution = 1e-6; })));
  EXPECT_TRUE(AnyEffect(with([](auto& q) { q.encoder_noise = 1e-6; })));
  EXPECT_TRUE(AnyEffect(with([](auto& q) { q.encoder_rate_noise = 1e-6; })));
  EXPECT_FALSE(AnyEffect(with([](auto& q) { q.noise_seed = 7; })));

  EXPECT_EQ(ErrorOf(with([](auto& q) { q.actuator_bandwidth = -1.0; })),
            "platform effects: actuator_bandwidth = -1 Hz must be finite and >= 0 (0: off)");
  EXPECT_EQ(ErrorOf(with([](auto& q) { q.delay_periods = 1001; })),
            "platform effects: delay_periods = 1001 must be in [0, 1000]");
  EXPECT_EQ(ErrorOf(with([](auto& q) { q.delay_periods = -1; })),
            "platform effects: delay_periods = -1 must be in [0, 1000]");
  EXPECT_NE(ErrorOf(with([](auto& q) {
              q.encoder_resolution = std::nan("");
            })).find("encoder_resolution = nan m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& q) { q.encoder_noise = -1e-3; })).find("encoder_noise = -0.001"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& q) {
              q.encoder_rate_noise = INFINITY;
            })).find("encoder_rate_noise = inf m/s"),
            std::string::npos);
  EXPECT_THROW(PlatformEffects(p, 0.0), std::invalid_argument);
  EXPECT_THROW(PlatformEffects(p, std::nan("")), std::invalid_argument);
  EXPECT_THROW(PlatformEffects(with([](auto& q) { q.delay_periods = 5000; }), 1e-3),
               std::invalid_argument);
}

// All effects off: Sense and Actuate return their input bit for bit, non-finite values too.
TEST(PlatformEffectsTest, IdentityPathsAreBitIdentical) {
  PlatformEffects fx(PlatformEffectsParams{}, 1e-3);
  std::mt19937 rng(150);
  for (int n = 0; n < 200; ++n) {
    LegMeasurement in;
    in.length = Vector6d::Constant(0.8) + testing::RandomVector(rng, 0.3);
    in.rate = testing::RandomVector(rng, 1.0);
    Vector6d cmd = testing::RandomVector(rng, 6000.0);
    if (n % 7 == 0) {
      in.length[n % 6] = std::nan("");
      cmd[n % 6] = -INFINITY;
      cmd[(n + 1) % 6] = std::nan("");
    }
    const LegMeasurement out = fx.Sense(in);
    EXPECT_TRUE(SameBits(out.length, in.length));
    EXPECT_TRUE(SameBits(out.rate, in.rate));
    EXPECT_TRUE(SameBits(fx.Actuate(cmd), cmd));
  }
  // Lag on but no delay and no encoder effects: Sense is still the identity; delay only: the
  // command comes back unchanged, only later.
  PlatformEffectsParams p;
  p.delay_periods = 3;
  PlatformEffects delayed(p, 1e-3);
  std::vector<Vector6d> sent;
  for (int k = 0; k < 50; ++k) {
    sent.push_back(testing::RandomVector(rng, 6000.0));
    const Vector6d out = delayed.Actuate(sent.back());
    if (k >= 3) {
      EXPECT_TRUE(SameBits(out, sent[static_cast<std::size_t>(k - 3)]));
    }
  }
}

// τ·Ḟ = F_cmd − F from rest: the k-th output (k = 1, 2, ...) is F(k·dt) = F_cmd·(1 − e^{−k·dt/τ}).
TEST(PlatformEffectsTest, FirstOrderStepResponse) {
  for (const double bandwidth : {0.5, 5.0, 40.0, 2000.0}) {
    PlatformEffectsParams p;
    p.actuator_bandwidth = bandwidth;
    const double dt = 1e-3;
    const double tau = 1.0 / (2.0 * kPi * bandwidth);
    PlatformEffects fx(p, dt);
    Vector6d step;
    step << 1000.0, -2500.0, 4999.0, 0.0, 1.0, -1.0;
    for (int k = 1; k <= 3000; ++k) {
      const Vector6d out = fx.Actuate(step);
      const double expected = 1.0 - std::exp(-k * dt / tau);
      for (int i = 0; i < 6; ++i) {
        ASSERT_NEAR(out[i], step[i] * expected, 1e-11 * std::abs(step[i]))
            << "bandwidth " << bandwidth << " Hz, k " << k << ", leg " << i;
      }
    }
  }
}

// Delay then lag: nothing for N periods, then the lag's step response.
TEST(PlatformEffectsTest, DelayThenLag) {
  PlatformEffectsParams p;
  p.actuator_bandwidth = 8.0;
  p.delay_periods = 25;
  const double dt = 1e-3, tau = 1.0 / (2.0 * kPi * p.actuator_bandwidth);
  PlatformEffects fx(p, dt);
  for (int k = 0; k < 500; ++k) {
    const Vector6d out = fx.Actuate(Vector6d::Constant(100.0));
    const double expected = k < 25 ? 0.0 : 100.0 * (1.0 - std::exp(-(k + 1 - 25) * dt / tau));
    ASSERT_NEAR(out[3], expected, 1e-11) << k;
  }
}

// The delay line returns each command exactly N periods later; before that, what Reset filled it
// with (zeros from the constructor).
TEST(PlatformEffectsTest, DelayLineReturnsTheInputNPeriodsLater) {
  std::mt19937 rng(151);
  for (const int N : {1, 2, 17, 1000}) {
    PlatformEffectsParams p;
    p.delay_periods = N;
    PlatformEffects fx(p, 1e-3);
    std::vector<Vector6d> sent;
    for (int k = 0; k < N + 300; ++k) {
      sent.push_back(testing::RandomVector(rng, 5000.0));
      const Vector6d out = fx.Actuate(sent.back());
      if (k < N) {
        ASSERT_TRUE(out.isZero(0.0)) << "N " << N << ", k " << k;
      } else {
        ASSERT_TRUE(SameBits(out, sent[static_cast<std::size_t>(k - N)])) << "N " << N;
      }
    }
    const Vector6d hold = testing::RandomVector(rng, 5000.0);
    fx.Reset(hold);
    for (int k = 0; k < N; ++k) ASSERT_TRUE(SameBits(fx.Actuate(Vector6d::Zero()), hold));
    EXPECT_TRUE(fx.Actuate(Vector6d::Zero()).isZero(0.0));
  }
}

// Reset(F) with delay and lag: a constant command F gives exactly F from the first period.
TEST(PlatformEffectsTest, ResetStartsInSteadyState) {
  PlatformEffectsParams p;
  p.actuator_bandwidth = 3.0;
  p.delay_periods = 4;
  PlatformEffects fx(p, 1e-3);
  Vector6d hold;
  hold << 700.0, 650.0, 720.0, 690.0, 710.0, 705.0;
  fx.Reset(hold);
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(SameBits(fx.Actuate(hold), hold)) << k;
}

// A non-finite command passes through (for the caller's limiter) and leaves the lag's state of
// that leg as it was; the other legs are unaffected.
TEST(PlatformEffectsTest, NonFiniteCommandsPassThroughAndNeverEnterTheLag) {
  PlatformEffectsParams p;
  p.actuator_bandwidth = 10.0;
  PlatformEffects fx(p, 1e-3), reference(p, 1e-3);
  const Vector6d cmd = Vector6d::Constant(1000.0);
  for (int k = 0; k < 20; ++k) {
    fx.Actuate(cmd);
    reference.Actuate(cmd);
  }
  Vector6d bad = cmd;
  bad[2] = std::nan("");
  bad[4] = INFINITY;
  const Vector6d out = fx.Actuate(bad);
  EXPECT_TRUE(std::isnan(out[2]));
  EXPECT_EQ(out[4], INFINITY);
  const Vector6d ref_out = reference.Actuate(cmd);
  EXPECT_EQ(out[0], ref_out[0]);
  // Leg 2 and 4 resume from the state before the bad period: one period behind the reference.
  Vector6d after = fx.Actuate(cmd);
  EXPECT_TRUE(after.allFinite());
  EXPECT_EQ(after[0], reference.Actuate(cmd)[0]);
  EXPECT_EQ(after[2], ref_out[2]);
  EXPECT_EQ(after[4], ref_out[4]);
  // Through the delay line the non-finite value comes out N periods later, same treatment.
  p.delay_periods = 2;
  PlatformEffects delayed(p, 1e-3);
  EXPECT_TRUE(delayed.Actuate(bad).isZero(0.0));  // the line's initial zeros
  EXPECT_TRUE(delayed.Actuate(cmd).isZero(0.0));
  const Vector6d late = delayed.Actuate(cmd);  // `bad` comes out
  EXPECT_TRUE(std::isnan(late[2]));
  EXPECT_EQ(late[4], INFINITY);
  EXPECT_GT(late[0], 0.0);
  const Vector6d next = delayed.Actuate(cmd);
  EXPECT_TRUE(next.allFinite());
  EXPECT_EQ(next[2], late[0]);  // legs 2 and 4 one period behind leg 0
  EXPECT_EQ(next[4], late[0]);
}

// The loop clamps before Actuate: the lagged, delayed force never exceeds the limit.
TEST(PlatformEffectsTest, LagOfTheClampedCommandStaysWithinTheLimit) {
  PlatformEffectsParams p;
  p.actuator_bandwidth = 20.0;
  p.delay_periods = 3;
  PlatformEffects fx(p, 1e-3);
  const PlantModel m = Model();
  std::mt19937 rng(152);
  for (int k = 0; k < 5000; ++k) {
    Vector6d cmd = testing::RandomVector(rng, 3.0 * m.leg_force_limit);
    if (k % 11 == 0) cmd[k % 6] = std::nan("");
    const Vector6d out = fx.Actuate(ApplyLegForceLimits(m, cmd, nullptr));
    ASSERT_TRUE(out.allFinite());
    ASSERT_LE(out.cwiseAbs().maxCoeff(), m.leg_force_limit);
  }
}

// Rounding to the nearest count: a multiple of the resolution, within half a step; the rate is
// not quantised.
TEST(PlatformEffectsTest, QuantiserRoundsToTheNearestCount) {
  std::mt19937 rng(153);
  for (const double q : {1e-6, 1e-5, 2.5e-4}) {
    PlatformEffectsParams p;
    p.encoder_resolution = q;
    PlatformEffects fx(p, 1e-3);
    for (int n = 0; n < 2000; ++n) {
      LegMeasurement in;
      in.length = Vector6d::Constant(0.9) + testing::RandomVector(rng, 0.4);
      in.rate = testing::RandomVector(rng, 1.0);
      const LegMeasurement out = fx.Sense(in);
      EXPECT_TRUE(SameBits(out.rate, in.rate));
      for (int i = 0; i < 6; ++i) {
        const double counts = out.length[i] / q;
        ASSERT_NEAR(counts, std::round(counts), 1e-6) << q;
        ASSERT_LE(std::abs(out.length[i] - in.length[i]), 0.5 * q * (1.0 + 1e-9)) << q;
      }
    }
    // Exactly on a count it stays.
    LegMeasurement on;
    on.length = Vector6d::Constant(4000.0 * q);
    on.rate.setZero();
    EXPECT_NEAR(fx.Sense(on).length[0], 4000.0 * q, 1e-15);
  }
}

// Seeded white noise: zero mean and the configured standard deviation, length and rate noise
// uncorrelated, legs uncorrelated.
TEST(PlatformEffectsTest, NoiseHasTheRightMeanAndStd) {
  PlatformEffectsParams p;
  p.encoder_noise = 2e-5;
  p.encoder_rate_noise = 3e-3;
  p.noise_seed = 42;
  PlatformEffects fx(p, 1e-3);
  LegMeasurement exact;
  exact.length = Vector6d::Constant(0.8);
  exact.rate = Vector6d::Constant(0.1);
  constexpr int kSamples = 40000;
  Vector6d sum_l = Vector6d::Zero(), sum_ll = Vector6d::Zero();
  Vector6d sum_r = Vector6d::Zero(), sum_rr = Vector6d::Zero(), sum_lr = Vector6d::Zero();
  double sum_l01 = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const LegMeasurement s = fx.Sense(exact);
    const Vector6d el = (s.length - exact.length) / p.encoder_noise;
    const Vector6d er = (s.rate - exact.rate) / p.encoder_rate_noise;
    sum_l += el;
    sum_ll += el.cwiseProduct(el);
    sum_r += er;
    sum_rr += er.cwiseProduct(er);
    sum_lr += el.cwiseProduct(er);
    sum_l01 += el[0] * el[1];
  }
  // Standard errors: mean 1/√n, variance √(2/n), correlation 1/√n; 5 of them.
  const double se = 1.0 / std::sqrt(double(kSamples));
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(sum_l[i] / kSamples, 0.0, 5.0 * se) << i;
    EXPECT_NEAR(sum_r[i] / kSamples, 0.0, 5.0 * se) << i;
    EXPECT_NEAR(std::sqrt(sum_ll[i] / kSamples), 1.0, 5.0 * se) << i;
    EXPECT_NEAR(std::sqrt(sum_rr[i] / kSamples), 1.0, 5.0 * se) << i;
    EXPECT_NEAR(sum_lr[i] / kSamples, 0.0, 5.0 * se) << i;
  }
  EXPECT_NEAR(sum_l01 / kSamples, 0.0, 5.0 * se);
}

TEST(PlatformEffectsTest, NoiseIsReproduciblePerSeedAndDiffersAcrossSeeds) {
  PlatformEffectsParams p;
  p.encoder_noise = 1e-5;
  p.encoder_rate_noise = 1e-3;
  p.encoder_resolution = 1e-6;
  p.noise_seed = 7;
  PlatformEffects a(p, 1e-3), b(p, 1e-3);
  p.noise_seed = 8;
  PlatformEffects c(p, 1e-3);
  LegMeasurement exact;
  exact.length = Vector6d::Constant(0.8);
  exact.rate = Vector6d::Zero();
  int differ = 0;
  for (int n = 0; n < 1000; ++n) {
    const LegMeasurement sa = a.Sense(exact), sb = b.Sense(exact), sc = c.Sense(exact);
    ASSERT_TRUE(SameBits(sa.length, sb.length));
    ASSERT_TRUE(SameBits(sa.rate, sb.rate));
    differ += !SameBits(sa.rate, sc.rate);
  }
  EXPECT_EQ(differ, 1000);
  // Reset does not reseed: the sequence goes on.
  PlatformEffects d(p, 1e-3), e(p, 1e-3);
  d.Sense(exact);
  d.Reset(Vector6d::Zero());
  e.Sense(exact);
  EXPECT_TRUE(SameBits(d.Sense(exact).rate, e.Sense(exact).rate));
}

TEST(PlatformEffectsTest, SenseAndActuateDoNotAllocate) {
  PlatformEffectsParams p;
  p.actuator_bandwidth = 30.0;
  p.delay_periods = 1000;
  p.encoder_resolution = 1e-6;
  p.encoder_noise = 1e-5;
  p.encoder_rate_noise = 1e-3;
  PlatformEffects fx(p, 1e-3);
  LegMeasurement exact;
  exact.length = Vector6d::Constant(0.8);
  exact.rate = Vector6d::Constant(0.01);
  Vector6d sum = Vector6d::Zero();
  const long before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 3000; ++k) {
    const LegMeasurement s = fx.Sense(exact);
    sum += fx.Actuate(s.length * 1000.0);
  }
  fx.Reset(Vector6d::Constant(1.0));
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_TRUE(sum.allFinite());
}

// ---------------------------------------------------------------------------------------------
// Leg friction in the true dynamics.

TEST(LegFrictionTest, ForceValuesAndSign) {
  LegFriction f;
  f.coulomb = 200.0;
  f.viscous = 500.0;
  f.velocity_scale = 1e-3;
  EXPECT_EQ(CalcLegFrictionForce(f, 0.0), 0.0);
  EXPECT_NEAR(CalcLegFrictionForce(f, 1e-3), -(200.0 * std::tanh(1.0) + 0.5), 1e-12);
  EXPECT_NEAR(CalcLegFrictionForce(f, 0.1), -(200.0 + 50.0), 1e-9);  // tanh(100) = 1
  EXPECT_NEAR(CalcLegFrictionForce(f, -0.1), 250.0, 1e-9);
  std::mt19937 rng(154);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int n = 0; n < 1000; ++n) {
    const double v = u(rng), dv = 1e-4 * std::abs(u(rng)) + 1e-9;
    EXPECT_EQ(CalcLegFrictionForce(f, -v), -CalcLegFrictionForce(f, v));     // odd
    EXPECT_LT(CalcLegFrictionForce(f, v + dv), CalcLegFrictionForce(f, v));  // opposes motion
    if (v != 0.0) {
      EXPECT_LT(CalcLegFrictionForce(f, v) * v, 0.0);
    }
    EXPECT_LE(std::abs(CalcLegFrictionForce(f, v)), 200.0 + 500.0 * std::abs(v));
  }
  // The creep rate below breakaway: F_c·tanh(v/v_s) = F at v = v_s·atanh(F/F_c).
  LegFriction c;
  c.coulomb = 200.0;
  const double v = c.velocity_scale * std::atanh(0.5);
  EXPECT_NEAR(CalcLegFrictionForce(c, v), -100.0, 1e-10);
}

// Friction enters the dynamics as a leg force −F_f(L̇_i) at every stage, with L̇ = J·Ṗ.
TEST(LegFrictionTest, ActsAsALegForceOnTheLegRate) {
  std::mt19937 rng(155);
  PlantModel with = Model();
  with.friction.coulomb = 150.0;
  with.friction.viscous = 800.0;
  with.friction.velocity_scale = 2e-3;
  const PlantModel without = Model();
  for (int n = 0; n < 50; ++n) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, with.geometry, 0.2, 0.1, 0.3);
    x.pose_dot = testing::RandomVector(rng, 0.05);
    const Vector6d f = testing::RandomVector(rng, 3000.0);
    LegKinematics legs;
    CalcLegKinematics(with.geometry, x.pose, &legs);
    const Vector6d rate = CalcPoseJacobian(legs) * x.pose_dot;
    Vector6d f_total = f;
    for (int i = 0; i < 6; ++i) f_total[i] += CalcLegFrictionForce(with.friction, rate[i]);
    const Vector6d a = CalcPoseAcceleration(with, x, f, ExternalWrench{});
    const Vector6d a_ref = CalcPoseAcceleration(without, x, f_total, ExternalWrench{});
    EXPECT_LT((a - a_ref).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + a_ref.cwiseAbs().maxCoeff()));
  }
  // Off (both terms 0, whatever the velocity scale): bit-identical to the model without.
  PlantModel off = Model();
  off.friction.velocity_scale = 0.5;
  PlantState x;
  x.pose = with.geometry.neutral_pose;
  x.pose_dot = testing::RandomVector(rng, 0.3);
  const Vector6d f = testing::RandomVector(rng, 3000.0);
  EXPECT_TRUE(SameBits(StepPlantRk4(off, x, f, ExternalWrench{}, 1e-3).pose,
                       StepPlantRk4(without, x, f, ExternalWrench{}, 1e-3).pose));
}

// Leg forces holding the platform's weight at pose P: Jᵀ·Γ = G, i.e. J_ωᵀ·Γ = [M·g·ẑ; h_B × g·ẑ]
// (h_B = R_BP·m_p·c: the combined body's weight acts at its CoM).
Vector6d HoldingForces(const PlantModel& m, const Vector6d& P) {
  LegKinematics legs;
  CalcLegKinematics(m.geometry, P, &legs);
  const double g = m.inertia.gravity;
  const Eigen::Vector3d up_weight(0.0, 0.0, g);
  Vector6d w;
  w.head<3>() = (m.inertia.mass + m.payload.mass) * up_weight;
  w.tail<3>() = (legs.R_BP * (m.payload.mass * m.payload.p_PoPc_P)).cross(up_weight);
  return CalcTwistJacobian(legs).transpose().partialPivLu().solve(w);
}

// Below breakaway the platform does not stay exactly still (the smooth model has no stick): it
// creeps, each leg at about v_s·atanh(δ_i/F_c); without friction the same perturbation
// accelerates it away.
TEST(LegFrictionTest, BelowBreakawayThePlatformOnlyCreeps) {
  PlantModel m = Model();
  m.friction.coulomb = 200.0;
  m.friction.velocity_scale = 1e-3;
  const PlantModel frictionless = Model();
  PlantState x0;
  x0.pose = m.geometry.neutral_pose;
  Vector6d delta;  // per leg, below F_c
  delta << 100.0, -120.0, 80.0, -60.0, 140.0, -100.0;
  const Vector6d f = HoldingForces(m, x0.pose) + delta;
  const double dt = 2e-4;
  PlantState x = x0, y = x0;
  for (int k = 0; k < 5000; ++k) x = StepPlantRk4(m, x, f, ExternalWrench{}, dt);  // 1 s
  for (int k = 0; k < 500; ++k) y = StepPlantRk4(frictionless, y, f, ExternalWrench{}, dt);
  const LegMeasurement creep = MeasureLegs(m.geometry, x);
  const double v_s = m.friction.velocity_scale;
  EXPECT_LT(creep.rate.cwiseAbs().maxCoeff(), 3.0 * v_s);
  for (int i = 0; i < 6; ++i) {
    // Quasi-static creep: F_c·tanh(L̇/v_s) balances δ_i (the weight moves little in 1 s).
    EXPECT_NEAR(creep.rate[i], v_s * std::atanh(delta[i] / m.friction.coulomb), 0.05 * v_s) << i;
  }
  EXPECT_LT((CalcLegLengths(m.geometry, x.pose) - CalcLegLengths(m.geometry, x0.pose))
                .cwiseAbs()
                .maxCoeff(),
            3.0 * v_s * 1.0);
  // Without friction: tens of v_s after a tenth of a second, and still accelerating.
  EXPECT_GT(MeasureLegs(frictionless.geometry, y).rate.cwiseAbs().maxCoeff(), 20.0 * v_s);
}

// ---------------------------------------------------------------------------------------------
// Payload with its centre of mass off Po.

PlantModel WithPayload(const Eigen::Vector3d& com) {
  PlantModel m = Model();
  m.payload.mass = 80.0;
  m.payload.p_PoPc_P = com;
  m.payload.inertia_Pc = {9.0, 7.0, 5.0};
  return m;
}

// (a) At zero offset the combined body is the platform with mass m + m_p and inertia I + I_p.
TEST(PayloadTest, AtZeroOffsetEqualsAHeavierPlatform) {
  const PlantModel with = WithPayload(Eigen::Vector3d::Zero());
  PlantModel heavier = Model();
  heavier.inertia.mass += with.payload.mass;
  heavier.inertia.inertia_P += with.payload.inertia_Pc;
  std::mt19937 rng(156);
  for (int n = 0; n < 100; ++n) {
    PlantState x;
    x.pose = testing::RandomPose(rng, 0.55, 0.3, 0.25, 0.4);  // end stops too, sometimes
    x.pose_dot = testing::RandomVector(rng, 1.0);
    const Vector6d f = testing::RandomVector(rng, 5000.0);
    ExternalWrench w;
    w.force_B = PositionOf(testing::RandomVector(rng, 500.0));
    w.torque_B = AnglesOf(testing::RandomVector(rng, 200.0));
    const Vector6d a = CalcPoseAcceleration(with, x, f, w);
    const Vector6d a_ref = CalcPoseAcceleration(heavier, x, f, w);
    EXPECT_LT((a - a_ref).cwiseAbs().maxCoeff(), 1e-11 * (1.0 + a_ref.cwiseAbs().maxCoeff()));
  }
}

// Energy of platform plus payload, computed body by body (independent of the dynamics' I_o and
// h): ½·m·‖v‖² + ½·ω_bᵀ·I·ω_b + ½·m_p·‖v + ω_B × R·c‖² + ½·ω_bᵀ·I_p·ω_b, potential g·(m·z +
// m_p·(z + (R·c)_z)).
double Energy(const PlantModel& m, const PlantState& x) {
  const Eigen::Vector3d rpy = AnglesOf(x.pose), rpy_dot = AnglesOf(x.pose_dot);
  const Eigen::Matrix3d R = CalcRotation(rpy);
  const Eigen::Vector3d w_B = CalcEulerRateToBaseOmega(rpy) * rpy_dot;
  const Eigen::Vector3d w_b = R.transpose() * w_B;
  const Eigen::Vector3d v = PositionOf(x.pose_dot);
  const Eigen::Vector3d c_B = R * m.payload.p_PoPc_P;
  const Eigen::Vector3d v_c = v + w_B.cross(c_B);
  const double kinetic = 0.5 * m.inertia.mass * v.squaredNorm() +
                         0.5 * w_b.dot(m.inertia.inertia_P.cwiseProduct(w_b)) +
                         0.5 * m.payload.mass * v_c.squaredNorm() +
                         0.5 * w_b.dot(m.payload.inertia_Pc.cwiseProduct(w_b));
  const double potential =
      m.inertia.gravity * (m.inertia.mass * x.pose[kZ] + m.payload.mass * (x.pose[kZ] + c_B.z()));
  return kinetic + potential;
}

// (b) No leg forces, no end stops, gravity on: kinetic + potential energy is constant. With
// constant leg forces Γ the energy grows by exactly the legs' work Γᵀ·(L(t) − L(0)) (each acts
// along its leg at its platform joint).
TEST(PayloadTest, ConservesEnergyAndBalancesTheLegsWork) {
  PlantModel m = WithPayload({0.12, -0.07, 0.35});
  m.end_stop_stiffness = 0.0;
  m.end_stop_damping = 0.0;
  std::mt19937 rng(157);
  for (int run = 0; run < 6; ++run) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, m.geometry, 0.1, 0.05, 0.2);
    x.pose_dot = testing::RandomVector(rng, 0.5);
    const bool forced = run % 2 == 1;
    const Vector6d f = forced
                           ? Vector6d(HoldingForces(m, x.pose) + testing::RandomVector(rng, 300.0))
                           : Vector6d::Zero();
    const double e0 = Energy(m, x);
    const Vector6d L0 = CalcLegLengths(m.geometry, x.pose);
    const double dt = 2e-4;
    double drift = 0.0;
    for (int k = 1; k <= 5000; ++k) {  // 1 s
      x = StepPlantRk4(m, x, f, ExternalWrench{}, dt);
      if (k % 100 == 0) {
        const double work = f.dot(CalcLegLengths(m.geometry, x.pose) - L0);
        drift = std::max(drift, std::abs(Energy(m, x) - e0 - work));
      }
    }
    ASSERT_TRUE(x.pose.allFinite());
    EXPECT_LT(drift, 1e-7) << "run " << run << (forced ? " (forced)" : " (free)");
  }
}

// (c) The leg forces that balance the weight acting at the offset CoM hold the platform still;
// the forces that would hold it with the CoM at Po do not.
TEST(PayloadTest, HoldingForcesForTheOffsetCentreOfMassGiveEquilibrium) {
  const PlantModel m = WithPayload({0.2, 0.1, 0.6});
  PlantModel centred = m;
  centred.payload.p_PoPc_P.setZero();
  std::mt19937 rng(158);
  for (int n = 0; n < 50; ++n) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, m.geometry, 0.2, 0.1, 0.3);
    const Vector6d a = CalcPoseAcceleration(m, x, HoldingForces(m, x.pose), ExternalWrench{});
    EXPECT_LT(a.cwiseAbs().maxCoeff(), 1e-10);
    const Vector6d a_wrong =
        CalcPoseAcceleration(m, x, HoldingForces(centred, x.pose), ExternalWrench{});
    EXPECT_GT(a_wrong.tail<3>().cwiseAbs().maxCoeff(), 0.1);
  }
}

// Without payload, or with mass 0 (its other fields ignored), the plant is the old model bit for
// bit.
TEST(PayloadTest, MasslessPayloadIsBitIdentical) {
  PlantModel ghost = WithPayload({0.2, 0.1, 0.6});
  ghost.payload.mass = 0.0;
  const PlantModel plain = Model();
  std::mt19937 rng(159);
  for (int n = 0; n < 20; ++n) {
    PlantState x;
    x.pose = testing::RandomPose(rng, 0.55, 0.3, 0.25, 0.4);
    x.pose_dot = testing::RandomVector(rng, 1.0);
    const Vector6d f = testing::RandomVector(rng, 5000.0);
    const PlantState a = StepPlantRk4(ghost, x, f, ExternalWrench{}, 1e-3);
    const PlantState b = StepPlantRk4(plain, x, f, ExternalWrench{}, 1e-3);
    EXPECT_TRUE(SameBits(a.pose, b.pose) && SameBits(a.pose_dot, b.pose_dot));
  }
}

TEST(PayloadTest, StepWithPayloadAndFrictionDoesNotAllocate) {
  PlantModel m = WithPayload({0.1, 0.0, 0.4});
  m.friction.coulomb = 100.0;
  m.friction.viscous = 100.0;
  PlantState x;
  x.pose = m.geometry.neutral_pose;
  const Vector6d f = HoldingForces(m, x.pose);
  const long before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  x = StepPlantRk4(m, x, f, ExternalWrench{}, 1e-3);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_TRUE(x.pose.allFinite());
}

TEST(PayloadTest, ValidationNamesTheBadValue) {
  auto error = [](const PlantModel& m) -> std::string {
    try {
      ValidatePlantModel(m);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error(WithPayload({0.1, 0.2, 0.3})), "");
  PlantModel m = WithPayload({0.1, 0.2, 0.3});
  m.payload.mass = -1.0;
  EXPECT_EQ(error(m), "plant: payload mass -1 kg must be finite and >= 0");
  m = WithPayload({0.1, std::nan(""), 0.3});
  EXPECT_NE(error(m).find("payload centre of mass"), std::string::npos);
  m = WithPayload({0.1, 0.2, 0.3});
  m.payload.inertia_Pc.y() = -2.0;
  EXPECT_NE(error(m).find("payload inertia"), std::string::npos);
  m = Model();
  m.friction.coulomb = -5.0;
  EXPECT_EQ(error(m), "plant: friction coulomb -5 N must be finite and >= 0");
  m = Model();
  m.friction.viscous = INFINITY;
  EXPECT_NE(error(m).find("friction viscous inf"), std::string::npos);
  m = Model();
  m.friction.velocity_scale = 0.0;
  EXPECT_EQ(error(m), "plant: friction velocity_scale 0 m/s must be finite and > 0");
}

}  // namespace
}  // namespace stewart
