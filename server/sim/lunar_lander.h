// Copyright 2026 The Lunar Lander Service Authors.
//
// LunarLander is Gymnasium's LunarLander-v3 / LunarLanderContinuous-v3 (wrapped in its
// 1000-step TimeLimit) on Box2D 2.4.1, with NumPy-exact seeding: the same seed gives the same
// terrain, initial push, wind offsets and engine dispersion as Gymnasium. The physics engine is
// 2.4.1 rather than the 2.3 snapshot Gymnasium bundles, so trajectories agree closely for the
// first steps of flight and statistically after contacts (see docs/simulator.md, "Fidelity").
//
// Thread-safety: an env is used by one thread at a time. Distinct envs may be stepped in
// parallel from different threads.

#ifndef LANDER_SIM_LUNAR_LANDER_H_
#define LANDER_SIM_LUNAR_LANDER_H_

#include <array>
#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "server/sim/lunar_lander_spec.h"
#include "server/sim/numpy_random.h"
#include "server/sim/status.h"

class b2Body;
class b2World;
struct b2Vec2;

namespace lander {

class LunarLander {
 public:
  // REQUIRES: ValidateOptions(options).ok(). Create() checks it for callers.
  explicit LunarLander(const EnvOptions& options);
  static Status Create(const EnvOptions& options, std::unique_ptr<LunarLander>* out);
  ~LunarLander();

  LunarLander(const LunarLander&) = delete;
  LunarLander& operator=(const LunarLander&) = delete;

  // Starts an episode in a brand-new Box2D world and returns its first observation (after the
  // internal no-op step, as Gymnasium). With a seed the RNG restarts from it; without one the
  // stream carries on (fresh OS entropy if no seed was ever given).
  Observation Reset(std::optional<uint64_t> seed = std::nullopt);
  // Starts an episode whose random stream begins at `start` (an episode_start() of an env
  // with the same options), so that the same actions reproduce that episode bit for bit.
  Observation ResetFrom(const Pcg64State& start);
  // The RNG's state when the current episode's reset began to draw (after seeding, if the
  // reset was seeded). With the options and the actions since, it determines the episode.
  // REQUIRES: has_reset().
  const Pcg64State& episode_start() const { return episode_start_; }

  // One step. FAILED_PRECONDITION before the first Reset; INVALID_ARGUMENT for a discrete
  // action outside 0..3 (StepDiscrete), a non-finite continuous action (StepContinuous), or
  // the wrong variant for this env. Finite continuous actions are clipped to [-1, 1].
  // As in Gymnasium, stepping on after termination is allowed (it reports terminated again).
  Status StepDiscrete(int action, StepResult* out);
  Status StepContinuous(double main, double lateral, StepResult* out);

  const EnvOptions& options() const { return options_; }
  bool has_reset() const { return world_ != nullptr; }
  int elapsed_steps() const { return elapsed_steps_; }
  // Why the last step ended its episode (kNone if it did not).
  EpisodeOutcome last_outcome() const { return last_outcome_; }

  // State exposed for tests, the replay tool and rendering.
  const std::array<double, 11>& terrain_y() const { return smooth_y_; }
  static constexpr double kHelipadY = 400.0 / 30.0 / 4.0;
  int64_t wind_idx() const { return wind_idx_; }
  int64_t torque_idx() const { return torque_idx_; }
  const b2World* world() const { return world_.get(); }
  const b2Body* lander_body() const { return lander_; }
  const std::array<b2Body*, 2>& leg_bodies() const { return legs_; }
  // Engine particles (§4.4-4.6), simulated only when options().render is set: decoration for
  // frames. They never draw from the RNG and live in a Box2D world of their own (a copy of the
  // terrain), so the lander's world, and with it every trajectory, is the same bit for bit with
  // or without rendering. Oldest first.
  struct Particle {
    b2Body* body;  // owned by the particle world
    double ttl;    // Gymnasium's time to live: starts at the engine power, fades the colour
  };
  const std::deque<Particle>& particles() const { return particles_; }
  // Gymnasium's render() bookkeeping: every particle's ttl drops by 0.15, then expired ones
  // (ttl < 0) leave from the front. Called once per drawn frame (by lander_render), so, as in
  // Gymnasium's rgb_array mode, particles age with frames, not with steps.
  void AgeParticles();

  // For benchmarks: when set, the time spent inside b2World::Step is added to *accumulator,
  // which separates the physics floor from the env's own work in the same workload.
  void set_physics_timer(std::chrono::nanoseconds* accumulator) { physics_timer_ = accumulator; }

 private:
  class ContactDetector;

  // Engine power chosen by an action: m_power in {0} U (0.5, 1], s_power in {0} U (0.5, 1].
  struct Engines {
    double m_power = 0.0;
    double s_power = 0.0;
    double direction = 0.0;  // -1 left engine, +1 right engine
  };

  // The common part of Reset and ResetFrom, from the RNG as it stands.
  Observation StartEpisode();
  void BuildWorld();
  // The steps of BuildWorld, in the order their RNG draws and Box2D's creation order need.
  void DrawTerrain();
  void CreateLander();
  void CreateLeg(int k);
  void CreateMoon(b2World* world) const;
  // Gymnasium's _create_particle plus the particle's impulse, in the particle world.
  void EmitParticle(double density, const b2Vec2& position, double ttl, const b2Vec2& impulse);
  void RemoveExpiredParticles();
  // The env's step without the time limit; Reset runs it once as the internal step.
  void Advance(const Engines& engines, StepResult* out);
  // The steps of Advance: wind and turbulence (with wind on), the engines' impulses (both
  // dispersion draws whatever the action), the worlds' step, and the observation.
  void ApplyWind();
  void FireEngines(const Engines& engines);
  void StepWorlds();
  std::array<double, kObservationSize> CurrentState() const;
  void CountStep(StepResult* out);

  const EnvOptions options_;
  std::optional<NumpyGenerator> rng_;
  Pcg64State episode_start_;
  std::unique_ptr<ContactDetector> contact_detector_;
  std::unique_ptr<b2World> world_;
  b2Body* lander_ = nullptr;       // owned by world_
  std::array<b2Body*, 2> legs_{};  // legs_[0] is Gymnasium's i = -1 leg; owned by world_
  std::array<bool, 2> ground_contact_{};
  bool game_over_ = false;
  std::optional<double> prev_shaping_;
  std::array<double, 11> smooth_y_{};
  int64_t wind_idx_ = 0;
  int64_t torque_idx_ = 0;
  int elapsed_steps_ = 0;
  EpisodeOutcome last_outcome_ = EpisodeOutcome::kNone;
  std::chrono::nanoseconds* physics_timer_ = nullptr;
  std::unique_ptr<b2World> particle_world_;  // only with options_.render
  std::deque<Particle> particles_;
};

}  // namespace lander

#endif  // LANDER_SIM_LUNAR_LANDER_H_
