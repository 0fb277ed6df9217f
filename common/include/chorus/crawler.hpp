#pragma once
#include <array>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/gaussian_policy.hpp"
#include "chorus/policy.hpp"
#include "chorus/reward_expression.hpp"

namespace chorus {

/// Every constant of the crawler, SI units (m, kg, s, rad, N·m). The defaults are the
/// documented design; crawler_parameters() lists each with its range and meaning, and
/// to_yaml() writes them all, so a configuration text fully describes an environment.
///
/// Geometry (side view, x forward, z up, hinge axes along y): a box body resting on the
/// ground; the shoulder hinge sits on the front edge of its top face; link 1 (a capsule)
/// runs from the shoulder to the elbow hinge, link 2 (a capsule) from the elbow to the tip,
/// whose end cap carries the touch sensor. Joint angles are measured from "straight ahead":
/// joint 1 is link 1's elevation relative to the body (positive = up), joint 2 is link 2's
/// angle relative to link 1 (negative = bent down, so the arm folds like an insect leg: elbow
/// high, tip down). The motion is planar: every body moves in the x-z plane and turns only
/// about y. Crawling is inchworm-like: the rubber tip grips, the body slides on its smooth
/// skids (body_friction) and pitches up when the arm presses down.
/// deploy/envs/crawler.yaml holds these defaults (a test keeps it in step). With
/// chorus-experiment --crawler-config FILE, the --features flag overrides FILE's `features`.
struct CrawlerConfig {
  std::string features = "broad";  ///< policy feature map: "broad" or "grid"

  double time_step = 1.0 / 240.0;  ///< physics step
  double solver_iterations = 20;   ///< constraint solver iterations per physics step (integer)
  double gravity = 9.81;           ///< downward acceleration
  double step_time_cap = 0.4;      ///< longest duration of one agent step
  double settle_time = 0.5;        ///< simulated time before the first step (arm holding its start pose)
  double reach_tolerance = 0.03;   ///< a joint has reached its command within this angle

  double body_length = 0.20;   ///< body box, along x
  double body_width = 0.16;    ///< body box, along y
  double body_height = 0.08;   ///< body box, along z
  double body_mass = 1.0;
  double body_friction = 0.1;  ///< body-ground friction (smooth skids; Bullet multiplies it by ground_friction)

  double link1_length = 0.12;  ///< shoulder to elbow
  double link2_length = 0.16;  ///< elbow to tip centre
  double link_radius = 0.012;  ///< capsule radius of both links (and of the tip cap)
  double link1_mass = 0.1;
  double link2_mass = 0.1;
  double link_friction = 1.0;  ///< friction of both links, tip included (rubber tip)
  double ground_friction = 1.0;

  double joint1_min = -0.52;  ///< joint 1 range, rad (about −30°…+60°)
  double joint1_max = 1.05;
  double joint2_min = -2.62;  ///< joint 2 range, rad (about −150°…0°)
  double joint2_max = 0.0;

  double servo_gain = 20.0;        ///< servo: commanded joint speed = gain × angle error, 1/s
  double servo_max_speed = 4.0;    ///< servo: joint speed bound, rad/s
  double joint1_max_torque = 1.5;  ///< servo: motor torque bound of joint 1 (impulse bound = torque × time_step)
  double joint2_max_torque = 1.0;  ///< servo: motor torque bound of joint 2

  double touch_distance = 0.002;  ///< the tip touches when a tip-ground contact point is closer than this

  /// Parses YAML text of `key: value` pairs (every key optional, unknown keys refused) and
  /// validates it; `source` names the text in errors. Throws InputError.
  static CrawlerConfig parse(const std::string& yaml_text, const std::string& source);
  /// Every field as YAML, one commented `key: value` per line (parse() reads it back exactly).
  std::string to_yaml() const;
  /// Throws InputError naming the first value out of range or an inconsistent pair.
  void validate() const;
};

/// One numeric constant of CrawlerConfig: name, accepted range and meaning.
struct CrawlerParameter {
  const char* name;               ///< YAML key
  double CrawlerConfig::*field;   ///< the field it sets
  double min;                     ///< smallest accepted value
  double max;                     ///< largest accepted value
  const char* unit_and_meaning;   ///< unit and meaning, written as the YAML comment
};

/// The numeric constants of CrawlerConfig, in to_yaml() order.
const std::vector<CrawlerParameter>& crawler_parameters();

/// Why the last agent step ended.
enum class StepEnd {
  kReached,  ///< both joints reached their commands
  kTouch,    ///< the touch sensor changed
  kTimeCap,  ///< step_time_cap passed
};

/// Body and link poses in the x-z plane: centre and the elevation angle of the long axis.
struct CrawlerPose {
  struct Planar {
    double x = 0.0;
    double z = 0.0;
    double angle = 0.0;  ///< atan2 of the local x axis' z and x components
  };
  Planar body;
  Planar link1;
  Planar link2;
  std::array<double, 2> tip{};  ///< tip centre (x, z)
};

/// The crawler's raw signals per step: dx, dz (body displacement, m), pitch (change of the
/// body's pitch, rad), joint1_before, joint2_before, joint1, joint2 (joint angles before and
/// after the step, rad), touch_before, touch (0/1), command1, command2 (commanded angles, rad),
/// effort (commanded servo motion, the sum over physics steps and joints of |speed| times the
/// time step, rad) and duration (simulated seconds of the step).
const std::vector<std::string>& crawler_signal_names();

/// The crawler's tasks as reward expressions over crawler_signal_names(): forward = dx,
/// backward = -dx.
std::vector<TaskExpression> crawler_task_expressions();

/// The two-link crawling arm on Bullet rigid-body physics (paper §4.2).
/// Observation: (φ1, φ2, φ3) = joint angles normalized to [0, 1] over their ranges, touch 0/1.
/// Action: two commanded angles in [0, 1], clipped to [0, 1] (the joint range; a NaN command
/// counts as 0). Both servos
/// drive toward the command; the step ends when both joints are within reach_tolerance of it,
/// the touch sensor changes, or step_time_cap passes. Rewards: channel `forward` = body
/// displacement along +x during the step (m), channel `backward` = its negative.
/// The seed draws the start pose (joint angles uniform over the poses that clear the
/// ground); the physics is deterministic, so one seed and one action sequence give the same
/// trajectory bit for bit.
class CrawlerEnvironment final : public Environment {
 public:
  /// Builds the world and lets it settle; throws InputError for an invalid config.
  CrawlerEnvironment(const CrawlerConfig& config, std::uint64_t seed);
  ~CrawlerEnvironment() override;
  CrawlerEnvironment(const CrawlerEnvironment&) = delete;
  CrawlerEnvironment& operator=(const CrawlerEnvironment&) = delete;

  const EnvShape& shape() const override { return shape_; }
  const std::string& config_text() const override { return config_text_; }
  const double* observation() const override { return observation_.data(); }
  void step(const double* action, double* rewards) override;
  const double* signals() const override { return signals_.data(); }

  /// The configuration.
  const CrawlerConfig& config() const { return config_; }
  /// Current poses.
  CrawlerPose pose() const;
  /// Current joint angles, rad.
  std::array<double, 2> joint_angles() const;
  /// Touch sensor now.
  bool touching() const;
  /// Why the last step ended.
  StepEnd last_step_end() const { return last_end_; }
  /// Physics steps taken by the last agent step.
  std::uint64_t last_physics_steps() const { return last_physics_steps_; }
  /// Physics steps since construction (settling included).
  std::uint64_t physics_steps() const { return physics_steps_; }
  /// Simulated time since construction, s.
  double sim_time() const;
  /// Agent steps since construction.
  std::uint64_t agent_steps() const { return agent_steps_; }

  /// Holds the joints at their current commands for `duration` seconds (no agent step).
  void hold(double duration);
  /// chorus-bench's raw-Bullet reference loop on this world: commands `action` as step() does,
  /// sets each servo's motor once from the current angle error, then steps the Bullet world
  /// `count` times with nothing else (no servo update, touch sensing, reach test, observation,
  /// reward or pose log between the physics steps).
  void step_physics_only(const double* action, std::uint64_t count);
  /// Logs every subsequent physics step as a CSV row to `out` (nullptr stops): writes the
  /// geometry as `# crawler ...` comment lines and the header first. See pose_csv_header().
  void set_pose_log(std::ostream* out);
  /// The CSV header of the pose log.
  static const char* pose_csv_header();

 private:
  struct Physics;
  void set_command(const double* action);  ///< command_ from an action in [0, 1]^2
  void drive_servos();                     ///< each joint's motor from its angle error
  void step_world();                       ///< one Bullet step, counted
  void physics_step();
  void update_observation();
  void log_pose();

  CrawlerConfig config_;
  std::string config_text_;
  EnvShape shape_;
  std::unique_ptr<Physics> physics_;
  std::array<double, 2> command_{};  ///< joint targets, rad
  std::array<double, 3> observation_{};
  std::array<double, 13> signals_{};
  double effort_ = 0.0;  ///< commanded servo motion since the step began
  std::ostream* pose_log_ = nullptr;
  StepEnd last_end_ = StepEnd::kReached;
  std::uint64_t last_physics_steps_ = 0;
  std::uint64_t physics_steps_ = 0;
  std::uint64_t agent_steps_ = 0;
};

/// Result of a policy rollout.
struct RolloutResult {
  std::vector<double> mean_reward;  ///< per reward channel, per step
  double mean_expression = 0.0;     ///< per step, of the rollout's reward expression (if one was given)
  double sim_time = 0.0;            ///< simulated seconds the rollout took
  double distance = 0.0;            ///< body displacement along +x over the rollout, m
};

/// Rolls out `policy` with parameters `theta` for `steps` agent steps in a fresh environment
/// (start pose seeded by `env_seed`, actions by `action_seed`), logging poses to `pose_csv`
/// when it is not null, and averaging `expression` over the steps' signals when it is not null.
RolloutResult crawler_rollout(const CrawlerConfig& config, const Policy& policy, const double* theta,
                              std::uint64_t steps, std::uint64_t env_seed, std::uint64_t action_seed,
                              std::ostream* pose_csv = nullptr, RewardExpression* expression = nullptr);

/// Records a `steps`-step rollout of `theta` (environment and action seeds derived from
/// `seed`) as a pose CSV at `csv_path` for tools/render-crawler, and returns its result.
/// `config_text` is the environment's configuration text. An empty `csv_path` logs nothing.
/// Throws InputError when the file cannot be written.
RolloutResult record_crawler_rollout(const std::string& config_text, const Policy& policy, const double* theta,
                                     std::uint64_t steps, std::uint64_t seed, const std::string& csv_path);

}  // namespace chorus
