// Copyright 2026 The Lunar Lander Service Authors.
//
// Follows gymnasium/envs/box2d/lunar_lander.py (v3) statement by statement; section numbers
// (§) refer to the project's LunarLander specification. Env-side arithmetic is in double and
// values are rounded to float only where they enter Box2D or leave as the observation (§4.11),
// which is what Python does around pybox2d's float32 API.

#include "server/sim/lunar_lander.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace lander {
namespace {

constexpr double kFps = 50.0;
constexpr double kScale = 30.0;  // px per metre
constexpr double kMainEnginePower = 13.0;
constexpr double kSideEnginePower = 0.6;
constexpr double kInitialRandom = 1000.0;
constexpr double kLegAway = 20.0;
constexpr double kLegDown = 18.0;
constexpr double kLegW = 2.0;
constexpr double kLegH = 8.0;
constexpr double kLegSpringTorque = 40.0;
constexpr double kSideEngineHeight = 14.0;
constexpr double kSideEngineAway = 12.0;
constexpr double kMainEngineYLocation = 4.0;
constexpr double kViewportW = 600.0;
constexpr double kViewportH = 400.0;
constexpr int kChunks = 11;
constexpr int kVelocityIterations = 6 * 30;
// While the lander touches (or nearly touches) the ground, 5x Gymnasium's velocity iterations.
// Box2D 2.3 solves a revolute joint at its limit as one 3x3 block (point and angle together);
// 2.4.1 solves the motor, each limit and the point as separate rows, which under the ground's
// load on the legs converge more slowly: with 180 iterations a landed lander's legs overshoot
// their limits and it bobs, so it comes to rest (sleeps, +100) later than in Gymnasium. 900
// iterations make landed episodes end as Gymnasium's do (docs/simulator.md, "Coming to rest");
// flight, with no contact, keeps Gymnasium's 180 and is unchanged.
constexpr int kContactVelocityIterations = 5 * kVelocityIterations;
constexpr int kPositionIterations = 2 * 30;

constexpr double kW = kViewportW / kScale;
constexpr double kH = kViewportH / kScale;
constexpr double kInitialY = kH;  // §3.5: the lander and its legs start at the top

constexpr std::array<std::array<double, 2>, 6> kLanderPoly = {
    {{-14, +17}, {-17, 0}, {-17, -10}, {+17, -10}, {+17, 0}, {+14, +17}}};

b2Vec2 Vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }

}  // namespace

// Gymnasium's ContactDetector (§3.10): plain flags, not counters, including the quirk that a
// leg leaving one of two touching edges reads "no contact".
class LunarLander::ContactDetector final : public b2ContactListener {
 public:
  explicit ContactDetector(LunarLander* env) : env_(env) {}

  void BeginContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    if (env_->lander_ == a || env_->lander_ == b) env_->game_over_ = true;
    for (int i = 0; i < 2; ++i) {
      if (env_->legs_[i] == a || env_->legs_[i] == b) env_->ground_contact_[i] = true;
    }
  }

  void EndContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    for (int i = 0; i < 2; ++i) {
      if (env_->legs_[i] == a || env_->legs_[i] == b) env_->ground_contact_[i] = false;
    }
  }

 private:
  LunarLander* env_;
};

LunarLander::LunarLander(const EnvOptions& options)
    : options_(options), contact_detector_(std::make_unique<ContactDetector>(this)) {}

LunarLander::~LunarLander() = default;

Status LunarLander::Create(const EnvOptions& options, std::unique_ptr<LunarLander>* out) {
  LANDER_RETURN_IF_ERROR(ValidateOptions(options));
  *out = std::make_unique<LunarLander>(options);
  return Status::Ok();
}

Observation LunarLander::Reset(std::optional<uint64_t> seed) {
  if (seed.has_value()) {
    rng_.emplace(*seed);
  } else if (!rng_.has_value()) {
    rng_.emplace(NumpyGenerator::FromEntropy());
  }
  return StartEpisode();
}

Observation LunarLander::ResetFrom(const Pcg64State& start) {
  rng_.emplace(start);
  return StartEpisode();
}

Observation LunarLander::StartEpisode() {
  episode_start_ = rng_->state();
  BuildWorld();
  elapsed_steps_ = 0;
  last_outcome_ = EpisodeOutcome::kNone;

  // §3.9: one no-op step whose observation is the episode's first; its reward is discarded.
  StepResult first;
  Advance(Engines{}, &first);
  return first.observation;
}

void LunarLander::BuildWorld() {
  // §3.2: a brand-new world every episode, so the same seed always gives the same episode.
  world_.reset();
  world_ = std::make_unique<b2World>(Vec(0.0, options_.gravity));
  world_->SetContactListener(contact_detector_.get());
  game_over_ = false;
  prev_shaping_.reset();
  ground_contact_ = {false, false};

  DrawTerrain();

  // §3.4 moon. Particles fall on a copy of it in their own world (see particles()).
  CreateMoon(world_.get());
  particles_.clear();
  particle_world_.reset();
  if (options_.render) {
    particle_world_ = std::make_unique<b2World>(Vec(0.0, options_.gravity));
    CreateMoon(particle_world_.get());
  }

  CreateLander();

  // §3.6 initial push: a force, so it acts during the internal reset step only.
  const double fx = rng_->Uniform(-kInitialRandom, kInitialRandom);
  const double fy = rng_->Uniform(-kInitialRandom, kInitialRandom);
  lander_->ApplyForceToCenter(Vec(fx, fy), true);

  // §3.7 (v3): wind offsets come from the env RNG, after the push, only with wind on.
  if (options_.enable_wind) {
    wind_idx_ = rng_->Integers(-9999, 9999);
    torque_idx_ = rng_->Integers(-9999, 9999);
  }

  // §3.8 legs, i = -1 then +1; creation order fixes Box2D's solver order.
  for (int k = 0; k < 2; ++k) CreateLeg(k);
}

// §3.3 terrain heights, smoothed: the env RNG's first draws of an episode.
void LunarLander::DrawTerrain() {
  std::array<double, kChunks + 1> height{};
  for (double& h : height) h = rng_->Uniform(0.0, kH / 2);
  for (int i = kChunks / 2 - 2; i <= kChunks / 2 + 2; ++i) height[i] = kHelipadY;
  for (int i = 0; i < kChunks; ++i) {
    const double left = height[(i + kChunks) % (kChunks + 1)];  // Python's height[-1] at i = 0
    smooth_y_[i] = 0.33 * (left + height[i] + height[i + 1]);
  }
}

// §3.5 lander body, at rest at the top centre.
void LunarLander::CreateLander() {
  b2BodyDef lander_def;
  lander_def.type = b2_dynamicBody;
  lander_def.position = Vec(kW / 2, kInitialY);
  lander_def.angle = 0.0f;
  lander_ = world_->CreateBody(&lander_def);
  std::array<b2Vec2, kLanderPoly.size()> hull;
  for (size_t i = 0; i < hull.size(); ++i) {
    hull[i] = Vec(kLanderPoly[i][0] / kScale, kLanderPoly[i][1] / kScale);
  }
  b2PolygonShape lander_shape;
  lander_shape.Set(hull.data(), static_cast<int32>(hull.size()));
  b2FixtureDef lander_fixture;
  lander_fixture.shape = &lander_shape;
  lander_fixture.density = 5.0f;
  lander_fixture.friction = 0.1f;
  lander_fixture.filter.categoryBits = 0x0010;
  lander_fixture.filter.maskBits = 0x001;
  lander_fixture.restitution = 0.0f;
  lander_->CreateFixture(&lander_fixture);
}

// §3.8 leg k (Gymnasium's i = -1 for k = 0, +1 for k = 1) and its spring-loaded joint.
void LunarLander::CreateLeg(int k) {
  const int i = k == 0 ? -1 : +1;
  b2BodyDef leg_def;
  leg_def.type = b2_dynamicBody;
  leg_def.position = Vec(kW / 2 - i * kLegAway / kScale, kInitialY);
  leg_def.angle = static_cast<float>(i * 0.05);
  b2Body* leg = world_->CreateBody(&leg_def);
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(kLegW / kScale), static_cast<float>(kLegH / kScale));
  b2FixtureDef leg_fixture;
  leg_fixture.shape = &box;
  leg_fixture.density = 1.0f;
  leg_fixture.restitution = 0.0f;
  leg_fixture.filter.categoryBits = 0x0020;
  leg_fixture.filter.maskBits = 0x001;
  leg->CreateFixture(&leg_fixture);
  legs_[k] = leg;

  b2RevoluteJointDef joint;
  joint.bodyA = lander_;
  joint.bodyB = leg;
  joint.localAnchorA = Vec(0, 0);
  joint.localAnchorB = Vec(i * kLegAway / kScale, kLegDown / kScale);
  // pybox2d fills this in from the bodies when it is not given; C++ must say it.
  joint.referenceAngle = leg->GetAngle() - lander_->GetAngle();
  joint.enableMotor = true;
  joint.enableLimit = true;
  joint.maxMotorTorque = static_cast<float>(kLegSpringTorque);
  joint.motorSpeed = static_cast<float>(+0.3 * i);
  if (i == -1) {
    joint.lowerAngle = static_cast<float>(+0.9 - 0.5);
    joint.upperAngle = static_cast<float>(+0.9);
  } else {
    joint.lowerAngle = static_cast<float>(-0.9);
    joint.upperAngle = static_cast<float>(-0.9 + 0.5);
  }
  world_->CreateJoint(&joint);
}

// §3.4: the bottom edge with default fixture values, then the terrain edges.
void LunarLander::CreateMoon(b2World* world) const {
  std::array<double, kChunks> chunk_x{};
  for (int i = 0; i < kChunks; ++i) chunk_x[i] = kW / (kChunks - 1) * i;
  b2BodyDef moon_def;
  b2Body* moon = world->CreateBody(&moon_def);
  b2EdgeShape bottom;
  bottom.SetTwoSided(Vec(0, 0), Vec(kW, 0));
  b2FixtureDef bottom_def;
  bottom_def.shape = &bottom;
  moon->CreateFixture(&bottom_def);
  for (int i = 0; i < kChunks - 1; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(Vec(chunk_x[i], smooth_y_[i]), Vec(chunk_x[i + 1], smooth_y_[i + 1]));
    b2FixtureDef def;
    def.shape = &edge;
    def.density = 0.0f;
    def.friction = 0.1f;
    moon->CreateFixture(&def);
  }
}

// Gymnasium's _create_particle: the body joins the back of the list, expired ones leave the
// front, then the particle gets its impulse (before the lander gets the opposite one).
void LunarLander::EmitParticle(double density, const b2Vec2& position, double ttl,
                               const b2Vec2& impulse) {
  b2BodyDef body_def;
  body_def.type = b2_dynamicBody;
  body_def.position = position;
  body_def.angle = 0.0f;
  b2Body* body = particle_world_->CreateBody(&body_def);
  b2CircleShape circle;
  circle.m_radius = static_cast<float>(2 / kScale);
  b2FixtureDef fixture;
  fixture.shape = &circle;
  fixture.density = static_cast<float>(density);
  fixture.friction = 0.1f;
  fixture.filter.categoryBits = 0x0100;
  fixture.filter.maskBits = 0x001;  // the ground only
  fixture.restitution = 0.3f;
  body->CreateFixture(&fixture);
  particles_.push_back(Particle{body, ttl});
  RemoveExpiredParticles();
  body->ApplyLinearImpulse(impulse, position, true);
}

void LunarLander::RemoveExpiredParticles() {
  while (!particles_.empty() && particles_.front().ttl < 0) {
    particle_world_->DestroyBody(particles_.front().body);
    particles_.pop_front();
  }
}

void LunarLander::AgeParticles() {
  for (Particle& particle : particles_) particle.ttl -= 0.15;
  RemoveExpiredParticles();
}

Status LunarLander::StepDiscrete(int action, StepResult* out) {
  if (!has_reset()) {
    return Status::FailedPrecondition("step before reset: call Reset() to start an episode");
  }
  if (options_.continuous) {
    return Status::InvalidArgument(
        "this env is continuous: it takes 2 floats [main, lateral], not a discrete action");
  }
  if (action < 0 || action >= kNumDiscreteActions) {
    return Status::InvalidArgument("discrete action " + std::to_string(action) +
                                   " is outside the action space 0..3 (0 noop, 1 left engine, "
                                   "2 main engine, 3 right engine)");
  }
  Engines engines;
  if (action == 2) engines.m_power = 1.0;
  if (action == 1 || action == 3) {
    engines.s_power = 1.0;
    engines.direction = action - 2;
  }
  Advance(engines, out);
  CountStep(out);
  return Status::Ok();
}

Status LunarLander::StepContinuous(double main, double lateral, StepResult* out) {
  if (!has_reset()) {
    return Status::FailedPrecondition("step before reset: call Reset() to start an episode");
  }
  if (!options_.continuous) {
    return Status::InvalidArgument(
        "this env is discrete: it takes one action in 0..3, not continuous values");
  }
  if (!std::isfinite(main) || !std::isfinite(lateral)) {
    return Status::InvalidArgument("continuous action [" + std::to_string(main) + ", " +
                                   std::to_string(lateral) +
                                   "] is not finite; send values in [-1, 1]");
  }
  main = std::clamp(main, -1.0, 1.0);
  lateral = std::clamp(lateral, -1.0, 1.0);
  Engines engines;
  if (main > 0.0) engines.m_power = (std::clamp(main, 0.0, 1.0) + 1.0) * 0.5;
  if (std::fabs(lateral) > 0.5) {
    engines.direction = lateral > 0 ? 1.0 : -1.0;
    engines.s_power = std::clamp(std::fabs(lateral), 0.5, 1.0);
  }
  Advance(engines, out);
  CountStep(out);
  return Status::Ok();
}

void LunarLander::Advance(const Engines& engines, StepResult* out) {
  ApplyWind();
  FireEngines(engines);
  StepWorlds();
  const std::array<double, kObservationSize> state = CurrentState();

  // §4.9 reward.
  const double shaping = -100 * std::sqrt(state[0] * state[0] + state[1] * state[1]) -
                         100 * std::sqrt(state[2] * state[2] + state[3] * state[3]) -
                         100 * std::fabs(state[4]) + 10 * state[6] + 10 * state[7];
  double reward = 0.0;
  if (prev_shaping_.has_value()) reward = shaping - *prev_shaping_;
  prev_shaping_ = shaping;
  reward -= engines.m_power * 0.30;
  reward -= engines.s_power * 0.03;

  // §4.10 termination; +100 for sleeping wins over the crash rule, as in Gymnasium.
  bool terminated = false;
  EpisodeOutcome outcome = EpisodeOutcome::kNone;
  if (game_over_ || std::fabs(state[0]) >= 1.0) {
    terminated = true;
    reward = -100;
    outcome = game_over_ ? EpisodeOutcome::kCrashed : EpisodeOutcome::kOutOfBounds;
  }
  if (!lander_->IsAwake()) {
    terminated = true;
    reward = +100;
    outcome = EpisodeOutcome::kLanded;
  }

  for (int i = 0; i < kObservationSize; ++i) out->observation[i] = static_cast<float>(state[i]);
  out->reward = reward;
  out->terminated = terminated;
  // TimeLimit: counts the steps after reset (not the internal one) and truncates at the limit.
  out->truncated = false;
  last_outcome_ = outcome;
}

void LunarLander::ApplyWind() {
  // §4.1 wind, gated by the contact flags the previous step left.
  if (options_.enable_wind && !(ground_contact_[0] || ground_contact_[1])) {
    const double wind_mag =
        std::tanh(std::sin(0.02 * wind_idx_) + std::sin(std::numbers::pi * 0.01 * wind_idx_)) *
        options_.wind_power;
    ++wind_idx_;
    lander_->ApplyForceToCenter(Vec(wind_mag, 0.0), true);
    const double torque_mag =
        std::tanh(std::sin(0.02 * torque_idx_) + std::sin(std::numbers::pi * 0.01 * torque_idx_)) *
        options_.turbulence_power;
    ++torque_idx_;
    lander_->ApplyTorque(static_cast<float>(torque_mag), true);
  }
}

void LunarLander::FireEngines(const Engines& engines) {
  // §4.3: orientation and both dispersion draws, whatever the action.
  const double angle = lander_->GetAngle();
  const double tip[2] = {std::sin(angle), std::cos(angle)};
  const double side[2] = {-tip[1], tip[0]};
  const double dispersion0 = rng_->Uniform(-1.0, +1.0) / kScale;
  const double dispersion1 = rng_->Uniform(-1.0, +1.0) / kScale;

  if (engines.m_power > 0.0) {  // §4.4 main engine
    const double m = engines.m_power;
    const double a = kMainEngineYLocation / kScale + 2 * dispersion0;
    const double ox = tip[0] * a + side[0] * dispersion1;
    const double oy = -tip[1] * a - side[1] * dispersion1;
    const b2Vec2 pos = lander_->GetPosition();
    const b2Vec2 impulse_pos = Vec(pos.x + ox, pos.y + oy);
    if (options_.render) {
      EmitParticle(3.5, impulse_pos, m, Vec(ox * kMainEnginePower * m, oy * kMainEnginePower * m));
    }
    lander_->ApplyLinearImpulse(Vec(-ox * kMainEnginePower * m, -oy * kMainEnginePower * m),
                                impulse_pos, true);
  }
  if (engines.s_power > 0.0) {  // §4.5 side engines (the 17 vs 14 offsets are Gymnasium's)
    const double s = engines.s_power;
    const double b = 3 * dispersion1 + engines.direction * kSideEngineAway / kScale;
    const double ox = tip[0] * dispersion0 + side[0] * b;
    const double oy = -tip[1] * dispersion0 - side[1] * b;
    const b2Vec2 pos = lander_->GetPosition();
    const b2Vec2 impulse_pos =
        Vec(pos.x + ox - tip[0] * 17 / kScale, pos.y + oy + tip[1] * kSideEngineHeight / kScale);
    if (options_.render) {
      EmitParticle(0.7, impulse_pos, s, Vec(ox * kSideEnginePower * s, oy * kSideEnginePower * s));
    }
    lander_->ApplyLinearImpulse(Vec(-ox * kSideEnginePower * s, -oy * kSideEnginePower * s),
                                impulse_pos, true);
  }
}

void LunarLander::StepWorlds() {
  // Contacts exist once the fat bounding boxes overlap, so the impact step gets them too.
  const int velocity_iterations =
      world_->GetContactCount() > 0 ? kContactVelocityIterations : kVelocityIterations;
  if (physics_timer_ == nullptr) {
    world_->Step(static_cast<float>(1.0 / kFps), velocity_iterations, kPositionIterations);
  } else {
    const auto start = std::chrono::steady_clock::now();
    world_->Step(static_cast<float>(1.0 / kFps), velocity_iterations, kPositionIterations);
    *physics_timer_ += std::chrono::steady_clock::now() - start;
  }
  if (particle_world_ != nullptr) {
    particle_world_->Step(static_cast<float>(1.0 / kFps), kVelocityIterations, kPositionIterations);
  }
}

std::array<double, kObservationSize> LunarLander::CurrentState() const {
  // §4.8 observation, in double from Box2D's floats.
  const b2Vec2 pos = lander_->GetPosition();
  const b2Vec2 vel = lander_->GetLinearVelocity();
  return {
      (pos.x - kW / 2) / (kW / 2),
      (pos.y - (kHelipadY + kLegDown / kScale)) / (kH / 2),
      vel.x * (kW / 2) / kFps,
      vel.y * (kH / 2) / kFps,
      lander_->GetAngle(),
      20.0 * lander_->GetAngularVelocity() / kFps,
      ground_contact_[0] ? 1.0 : 0.0,
      ground_contact_[1] ? 1.0 : 0.0,
  };
}

void LunarLander::CountStep(StepResult* out) {
  // Gymnasium's TimeLimit: it counts the steps after reset (not the internal one, §3.9) and
  // truncates once the count reaches the limit; terminated and truncated may both be true.
  ++elapsed_steps_;
  if (elapsed_steps_ >= options_.max_episode_steps) {
    out->truncated = true;
    if (last_outcome_ == EpisodeOutcome::kNone) last_outcome_ = EpisodeOutcome::kTruncated;
  }
}

}  // namespace lander
