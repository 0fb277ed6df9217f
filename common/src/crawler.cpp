#include "chorus/crawler.hpp"

#include "chorus/config_fields.hpp"

#include <btBulletDynamicsCommon.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>

#include "chorus/crawler_hooks.hpp"
#include "chorus/random.hpp"

namespace chorus {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Shortest text that reads back as exactly `value`.
std::string number_text(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

/// Collision groups: the arm and the body touch only the ground, never each other.
constexpr int kGroundGroup = 1;
constexpr int kBodyGroup = 2;
constexpr int kArmGroup = 4;

/// Rotation that turns +x toward +z by `angle` (about −y): joint angles are elevations.
btQuaternion elevation(double angle) { return btQuaternion(btVector3(0, -1, 0), static_cast<btScalar>(angle)); }

/// Hinge frame at `origin` whose z axis (Bullet's hinge axis) is +y; Bullet's hinge angle
/// then grows as the child turns from +x toward +z, the sense of elevation().
btTransform hinge_frame(const btVector3& origin) {
  return btTransform(btQuaternion(btVector3(1, 0, 0), -SIMD_HALF_PI), origin);
}

/// Joint angles of a start pose: elbow and tip at least `clearance` above the ground
/// with the body flat.
bool clears_ground(const CrawlerConfig& c, double q1, double q2, double clearance) {
  const double shoulder_z = c.body_height;
  const double elbow_z = shoulder_z + c.link1_length * std::sin(q1);
  const double tip_z = elbow_z + c.link2_length * std::sin(q1 + q2);
  return elbow_z >= clearance && tip_z >= clearance;
}

/// Planar pose (x, z, elevation of the local x axis) of a body.
CrawlerPose::Planar planar_of(const btRigidBody& body) {
  const btTransform& t = body.getCenterOfMassTransform();
  const btVector3 axis = t.getBasis().getColumn(0);
  return {t.getOrigin().x(), t.getOrigin().z(), std::atan2(axis.z(), axis.x())};
}

}  // namespace

const std::vector<CrawlerParameter>& crawler_parameters() {
  using C = CrawlerConfig;
  static const std::vector<CrawlerParameter> parameters = {
      {"time_step", &C::time_step, 1e-4, 0.05, "s, physics step"},
      {"solver_iterations", &C::solver_iterations, 1, 1000, "constraint solver iterations per physics step"},
      {"gravity", &C::gravity, 0, 100, "m/s^2, downward"},
      {"step_time_cap", &C::step_time_cap, 1e-3, 10, "s, longest agent step"},
      {"settle_time", &C::settle_time, 0, 10, "s, simulated before the first step, arm holding its start pose"},
      {"reach_tolerance", &C::reach_tolerance, 1e-4, 0.5, "rad, a joint within this of its command has reached it"},
      {"body_length", &C::body_length, 0.01, 10, "m, body box along x (forward)"},
      {"body_width", &C::body_width, 0.01, 10, "m, body box along y"},
      {"body_height", &C::body_height, 0.01, 10, "m, body box along z; the shoulder is on its top front edge"},
      {"body_mass", &C::body_mass, 1e-3, 1000, "kg"},
      {"body_friction", &C::body_friction, 0, 10, "body-ground friction (Bullet multiplies the two coefficients)"},
      {"link1_length", &C::link1_length, 0.01, 10, "m, shoulder to elbow"},
      {"link2_length", &C::link2_length, 0.01, 10, "m, elbow to tip centre"},
      {"link_radius", &C::link_radius, 1e-3, 1, "m, capsule radius of the links and the tip cap"},
      {"link1_mass", &C::link1_mass, 1e-3, 1000, "kg"},
      {"link2_mass", &C::link2_mass, 1e-3, 1000, "kg"},
      {"link_friction", &C::link_friction, 0, 10, "friction of the links and the tip"},
      {"ground_friction", &C::ground_friction, 0, 10, "friction of the ground plane"},
      {"joint1_min", &C::joint1_min, -kPi, kPi, "rad, joint 1 (link 1 elevation over the body) at phi1 = 0"},
      {"joint1_max", &C::joint1_max, -kPi, kPi, "rad, joint 1 at phi1 = 1"},
      {"joint2_min", &C::joint2_min, -kPi, kPi, "rad, joint 2 (link 2 relative to link 1, negative bends down) at phi2 = 0"},
      {"joint2_max", &C::joint2_max, -kPi, kPi, "rad, joint 2 at phi2 = 1"},
      {"servo_gain", &C::servo_gain, 0.1, 1000, "1/s, commanded joint speed per rad of error"},
      {"servo_max_speed", &C::servo_max_speed, 0.01, 100, "rad/s, joint speed bound"},
      {"joint1_max_torque", &C::joint1_max_torque, 0, 1000, "N m, motor torque bound of joint 1"},
      {"joint2_max_torque", &C::joint2_max_torque, 0, 1000, "N m, motor torque bound of joint 2"},
      {"touch_distance", &C::touch_distance, 0, 0.1, "m, tip-ground contact closer than this is a touch"},
  };
  return parameters;
}

CrawlerConfig CrawlerConfig::parse(const std::string& yaml_text, const std::string& source) {
  CrawlerConfig config;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": not valid YAML: " + e.what());
  }
  if (!root.IsNull() && !root.IsMap()) throw InputError(source + ": expected a map of `key: value` lines");
  if (root.IsMap()) {
    const auto& parameters = crawler_parameters();
    for (const auto& entry : root) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string("?");
      try {
        if (!entry.first.IsScalar()) throw InputError(source + ": keys must be plain words");
        if (key == "features") {
          config.features = entry.second.as<std::string>();
          continue;
        }
        const auto it = std::find_if(parameters.begin(), parameters.end(),
                                     [&](const CrawlerParameter& p) { return key == p.name; });
        if (it == parameters.end()) throw InputError(source + ": unknown crawler key '" + key + "'");
        config.*(it->field) = entry.second.as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(source + ": " + key + ": expected " + (key == "features" ? "broad or grid" : "a number"));
      }
    }
  }
  try {
    config.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return config;
}

std::string CrawlerConfig::to_yaml() const {
  std::ostringstream out;
  out << "# chorus crawler: every constant, SI units (m, kg, s, rad, N m)\n";
  out << "features: " << features << "  # policy features: broad | grid\n";
  for (const auto& p : crawler_parameters())
    out << p.name << ": " << number_text(this->*(p.field)) << "  # " << p.unit_and_meaning << " ["
        << number_text(p.min) << ", " << number_text(p.max) << "]\n";
  return out.str();
}

void CrawlerConfig::validate() const {
  parse_feature_kind(features);
  for (const auto& p : crawler_parameters()) {
    check_range(std::string("crawler ") + p.name, this->*(p.field), p.min, p.max);
  }
  if (solver_iterations != std::floor(solver_iterations))
    throw InputError("crawler solver_iterations = " + number_text(solver_iterations) + " must be an integer");
  if (!(joint1_min < joint1_max)) throw InputError("crawler joint1_min must be below joint1_max");
  if (!(joint2_min < joint2_max)) throw InputError("crawler joint2_min must be below joint2_max");
  if (step_time_cap < time_step) throw InputError("crawler step_time_cap must be at least one time_step");
}

struct CrawlerEnvironment::Physics {
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  btStaticPlaneShape ground_shape{btVector3(0, 0, 1), 0};
  btBoxShape body_shape;
  btCapsuleShapeX link1_shape;
  btCapsuleShapeX link2_shape;
  std::unique_ptr<btRigidBody> ground;
  std::unique_ptr<btRigidBody> body;
  std::unique_ptr<btRigidBody> link1;
  std::unique_ptr<btRigidBody> link2;
  std::unique_ptr<btHingeConstraint> shoulder;
  std::unique_ptr<btHingeConstraint> elbow;
  double tip_local_x;     ///< link 2 points beyond this local x are on the tip cap
  double touch_distance;  ///< contact distance of a touch
  bool touch = false;     ///< touch sensor after the last physics step

  Physics(const CrawlerConfig& c, double q1, double q2)
      : body_shape(btVector3(static_cast<btScalar>(c.body_length / 2), static_cast<btScalar>(c.body_width / 2),
                             static_cast<btScalar>(c.body_height / 2))),
        link1_shape(static_cast<btScalar>(c.link_radius), static_cast<btScalar>(c.link1_length)),
        link2_shape(static_cast<btScalar>(c.link_radius), static_cast<btScalar>(c.link2_length)),
        tip_local_x(c.link2_length / 2 - c.link_radius / 2),
        touch_distance(c.touch_distance) {
    world.setGravity(btVector3(0, 0, static_cast<btScalar>(-c.gravity)));
    world.getSolverInfo().m_numIterations = static_cast<int>(c.solver_iterations);

    ground = make_body(0.0, &ground_shape, btTransform::getIdentity(), c.ground_friction);
    world.addRigidBody(ground.get(), kGroundGroup, kBodyGroup | kArmGroup);

    const btVector3 body_centre(0, 0, static_cast<btScalar>(c.body_height / 2));
    body = make_body(c.body_mass, &body_shape, btTransform(btQuaternion::getIdentity(), body_centre), c.body_friction);
    const btVector3 shoulder_in_body(static_cast<btScalar>(c.body_length / 2), 0,
                                     static_cast<btScalar>(c.body_height / 2));
    const btVector3 half1(static_cast<btScalar>(c.link1_length / 2), 0, 0);
    const btVector3 half2(static_cast<btScalar>(c.link2_length / 2), 0, 0);
    const btQuaternion r1 = elevation(q1);
    const btQuaternion r2 = elevation(q1 + q2);
    const btVector3 shoulder_world = body_centre + shoulder_in_body;
    const btVector3 link1_centre = shoulder_world + quatRotate(r1, half1);
    const btVector3 elbow_world = link1_centre + quatRotate(r1, half1);
    const btVector3 link2_centre = elbow_world + quatRotate(r2, half2);
    link1 = make_body(c.link1_mass, &link1_shape, btTransform(r1, link1_centre), c.link_friction);
    link2 = make_body(c.link2_mass, &link2_shape, btTransform(r2, link2_centre), c.link_friction);
    world.addRigidBody(body.get(), kBodyGroup, kGroundGroup);
    world.addRigidBody(link1.get(), kArmGroup, kGroundGroup);
    world.addRigidBody(link2.get(), kArmGroup, kGroundGroup);

    shoulder = std::make_unique<btHingeConstraint>(*body, *link1, hinge_frame(shoulder_in_body), hinge_frame(-half1));
    elbow = std::make_unique<btHingeConstraint>(*link1, *link2, hinge_frame(half1), hinge_frame(-half2));
    shoulder->setLimit(static_cast<btScalar>(c.joint1_min), static_cast<btScalar>(c.joint1_max));
    elbow->setLimit(static_cast<btScalar>(c.joint2_min), static_cast<btScalar>(c.joint2_max));
    world.addConstraint(shoulder.get(), true);
    world.addConstraint(elbow.get(), true);
  }

  ~Physics() {
    world.removeConstraint(elbow.get());
    world.removeConstraint(shoulder.get());
    for (btRigidBody* b : {link2.get(), link1.get(), body.get(), ground.get()}) world.removeRigidBody(b);
  }

  Physics(const Physics&) = delete;
  Physics& operator=(const Physics&) = delete;

  /// A rigid body confined to the x-z plane (turning about y only), never put to sleep.
  static std::unique_ptr<btRigidBody> make_body(double mass, btCollisionShape* shape, const btTransform& start,
                                                double friction) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(static_cast<btScalar>(mass), inertia);
    btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(mass), nullptr, shape, inertia);
    info.m_startWorldTransform = start;
    info.m_friction = static_cast<btScalar>(friction);
    auto rigid = std::make_unique<btRigidBody>(info);
    if (mass > 0) {
      rigid->setLinearFactor(btVector3(1, 0, 1));
      rigid->setAngularFactor(btVector3(0, 1, 0));
      rigid->setActivationState(DISABLE_DEACTIVATION);
    }
    return rigid;
  }

  /// True when a link 2 contact point on the tip cap is within touch_distance of the ground.
  bool tip_touches_ground() {
    const int manifolds = dispatcher.getNumManifolds();
    for (int m = 0; m < manifolds; ++m) {
      const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
      const bool link_first = manifold->getBody0() == link2.get();
      const bool link_second = manifold->getBody1() == link2.get();
      const btCollisionObject* other = link_first ? manifold->getBody1() : manifold->getBody0();
      if (!(link_first || link_second) || other != ground.get()) continue;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        const btManifoldPoint& point = manifold->getContactPoint(p);
        const btVector3& local = link_first ? point.m_localPointA : point.m_localPointB;
        if (point.getDistance() <= touch_distance && local.x() >= tip_local_x) return true;
      }
    }
    return false;
  }
};

CrawlerEnvironment::CrawlerEnvironment(const CrawlerConfig& config, std::uint64_t seed) : config_(config) {
  config_.validate();
  config_text_ = config_.to_yaml();
  shape_.name = "crawler";
  shape_.observation_dim = kCrawlerObservationDim;
  shape_.action_dim = kCrawlerActionDim;
  shape_.reward_names = {"forward", "backward"};
  shape_.signal_names = crawler_signal_names();

  Rng rng(seed);
  const double clearance = config_.link_radius + 0.01;
  double q1 = config_.joint1_max;
  double q2 = config_.joint2_max;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const double c1 = config_.joint1_min + rng.uniform() * (config_.joint1_max - config_.joint1_min);
    const double c2 = config_.joint2_min + rng.uniform() * (config_.joint2_max - config_.joint2_min);
    if (clears_ground(config_, c1, c2, clearance)) {
      q1 = c1;
      q2 = c2;
      break;
    }
  }
  physics_ = std::make_unique<Physics>(config_, q1, q2);
  command_ = {q1, q2};
  hold(config_.settle_time);
  update_observation();
}

CrawlerEnvironment::~CrawlerEnvironment() = default;

void CrawlerEnvironment::drive_servos() {
  const double dt = config_.time_step;
  const std::array<btHingeConstraint*, 2> joints = {physics_->shoulder.get(), physics_->elbow.get()};
  const std::array<double, 2> torque = {config_.joint1_max_torque, config_.joint2_max_torque};
  for (std::size_t j = 0; j < 2; ++j) {
    const double error = command_[j] - joints[j]->getHingeAngle();
    const double speed = std::clamp(config_.servo_gain * error, -config_.servo_max_speed, config_.servo_max_speed);
    effort_ += std::abs(speed) * dt;
    joints[j]->enableAngularMotor(true, static_cast<btScalar>(speed), static_cast<btScalar>(torque[j] * dt));
  }
}

void CrawlerEnvironment::step_world() {
  const auto dt = static_cast<btScalar>(config_.time_step);
  physics_->world.stepSimulation(dt, 0, dt);
  ++physics_steps_;
}

void CrawlerEnvironment::physics_step() {
  drive_servos();
  step_world();
  physics_->touch = physics_->tip_touches_ground();
  if (pose_log_) log_pose();
}

void CrawlerEnvironment::step_physics_only(const double* action, std::uint64_t count) {
  set_command(action);
  drive_servos();
  for (std::uint64_t i = 0; i < count; ++i) step_world();
}

void CrawlerEnvironment::hold(double duration) {
  const auto count = static_cast<std::uint64_t>(std::llround(duration / config_.time_step));
  for (std::uint64_t i = 0; i < count; ++i) physics_step();
  update_observation();
}

void CrawlerEnvironment::set_command(const double* action) {
  const std::array<double, 2> low = {config_.joint1_min, config_.joint2_min};
  const std::array<double, 2> high = {config_.joint1_max, config_.joint2_max};
  for (std::size_t j = 0; j < 2; ++j) {
    double u = action[j];
    if (!(u > 0.0)) u = 0.0;  // also a NaN command
    if (u > 1.0) u = 1.0;
    command_[j] = low[j] + u * (high[j] - low[j]);
  }
}

void CrawlerEnvironment::step(const double* action, double* rewards) {
  set_command(action);
  const double start_x = physics_->body->getCenterOfMassPosition().x();
  const double start_z = physics_->body->getCenterOfMassPosition().z();
  const double start_pitch = pose().body.angle;
  const std::array<double, 2> start_q = joint_angles();
  const bool start_touch = physics_->touch;
  effort_ = 0.0;
  const auto max_steps =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(config_.step_time_cap / config_.time_step)));
  last_end_ = StepEnd::kTimeCap;
  std::uint64_t taken = 0;
  while (taken < max_steps) {
    physics_step();
    ++taken;
    if (physics_->touch != start_touch) {
      last_end_ = StepEnd::kTouch;
      break;
    }
    const std::array<double, 2> q = joint_angles();
    if (std::abs(q[0] - command_[0]) <= config_.reach_tolerance &&
        std::abs(q[1] - command_[1]) <= config_.reach_tolerance) {
      last_end_ = StepEnd::kReached;
      break;
    }
  }
  last_physics_steps_ = taken;
  ++agent_steps_;
  const double displacement = physics_->body->getCenterOfMassPosition().x() - start_x;
  rewards[0] = displacement;
  rewards[1] = -displacement;
  const std::array<double, 2> q = joint_angles();
  signals_ = {displacement,
              physics_->body->getCenterOfMassPosition().z() - start_z,
              pose().body.angle - start_pitch,
              start_q[0],
              start_q[1],
              q[0],
              q[1],
              start_touch ? 1.0 : 0.0,
              physics_->touch ? 1.0 : 0.0,
              command_[0],
              command_[1],
              effort_,
              static_cast<double>(taken) * config_.time_step};
  update_observation();
}

const std::vector<std::string>& crawler_signal_names() {
  static const std::vector<std::string> names{"dx",     "dz",    "pitch",    "joint1_before", "joint2_before",
                                              "joint1", "joint2", "touch_before", "touch", "command1",
                                              "command2", "effort", "duration"};
  return names;
}

std::vector<TaskExpression> crawler_task_expressions() { return {{"forward", "dx"}, {"backward", "-dx"}}; }

void CrawlerEnvironment::update_observation() {
  const std::array<double, 2> q = joint_angles();
  const std::array<double, 2> low = {config_.joint1_min, config_.joint2_min};
  const std::array<double, 2> high = {config_.joint1_max, config_.joint2_max};
  for (std::size_t j = 0; j < 2; ++j) observation_[j] = std::clamp((q[j] - low[j]) / (high[j] - low[j]), 0.0, 1.0);
  observation_[2] = physics_->touch ? 1.0 : 0.0;
}

std::array<double, 2> CrawlerEnvironment::joint_angles() const {
  return {physics_->shoulder->getHingeAngle(), physics_->elbow->getHingeAngle()};
}

bool CrawlerEnvironment::touching() const { return physics_->touch; }

double CrawlerEnvironment::sim_time() const { return static_cast<double>(physics_steps_) * config_.time_step; }

CrawlerPose CrawlerEnvironment::pose() const {
  CrawlerPose pose;
  pose.body = planar_of(*physics_->body);
  pose.link1 = planar_of(*physics_->link1);
  pose.link2 = planar_of(*physics_->link2);
  const double half2 = config_.link2_length / 2;
  pose.tip = {pose.link2.x + half2 * std::cos(pose.link2.angle), pose.link2.z + half2 * std::sin(pose.link2.angle)};
  return pose;
}

const char* CrawlerEnvironment::pose_csv_header() {
  return "time,step,body_x,body_z,body_angle,link1_x,link1_z,link1_angle,link2_x,link2_z,link2_angle,tip_x,tip_z,"
         "touch,command1,command2";
}

void CrawlerEnvironment::set_pose_log(std::ostream* out) {
  pose_log_ = out;
  if (!out) return;
  *out << "# crawler body_length=" << number_text(config_.body_length)
       << " body_height=" << number_text(config_.body_height) << " link1_length=" << number_text(config_.link1_length)
       << " link2_length=" << number_text(config_.link2_length) << " link_radius=" << number_text(config_.link_radius)
       << " time_step=" << number_text(config_.time_step) << "\n";
  *out << "# angles: rad, elevation of each part's long axis in the x-z plane; commands: joint targets, rad\n";
  *out << pose_csv_header() << "\n";
}

void CrawlerEnvironment::log_pose() {
  const CrawlerPose p = pose();
  char row[512];
  const int length = std::snprintf(
      row, sizeof row, "%.6f,%llu,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d,%.6f,%.6f\n", sim_time(),
      static_cast<unsigned long long>(agent_steps_), p.body.x, p.body.z, p.body.angle, p.link1.x, p.link1.z,
      p.link1.angle, p.link2.x, p.link2.z, p.link2.angle, p.tip[0], p.tip[1], physics_->touch ? 1 : 0, command_[0],
      command_[1]);
  pose_log_->write(row, std::min<std::streamsize>(length, static_cast<std::streamsize>(sizeof row) - 1));
}

RolloutResult crawler_rollout(const CrawlerConfig& config, const Policy& policy, const double* theta,
                              std::uint64_t steps, std::uint64_t env_seed, std::uint64_t action_seed,
                              std::ostream* pose_csv, RewardExpression* expression) {
  CrawlerEnvironment env(config, env_seed);
  Rng rng(action_seed);
  if (pose_csv) env.set_pose_log(pose_csv);
  const double start_x = env.pose().body.x;
  const double start_time = env.sim_time();
  RolloutResult result;
  result.mean_reward.assign(env.shape().reward_names.size(), 0.0);
  std::array<double, kCrawlerActionDim> action{};
  std::vector<double> rewards(result.mean_reward.size());
  for (std::uint64_t t = 0; t < steps; ++t) {
    policy.sample(theta, env.observation(), rng, action.data());
    env.step(action.data(), rewards.data());
    for (std::size_t k = 0; k < rewards.size(); ++k) result.mean_reward[k] += rewards[k];
    if (expression) result.mean_expression += expression->evaluate(env.signals());
  }
  if (steps > 0) {
    for (double& r : result.mean_reward) r /= static_cast<double>(steps);
    result.mean_expression /= static_cast<double>(steps);
  }
  result.distance = env.pose().body.x - start_x;
  result.sim_time = env.sim_time() - start_time;
  return result;
}

RolloutResult record_crawler_rollout(const std::string& config_text, const Policy& policy, const double* theta,
                                     std::uint64_t steps, std::uint64_t seed, const std::string& csv_path) {
  const CrawlerConfig config = CrawlerConfig::parse(config_text, "crawler config");
  const std::uint64_t env_seed = mix_seed(seed ^ 0x6372617765720003ULL);
  const std::uint64_t action_seed = mix_seed(seed ^ 0x6372617765720004ULL);
  if (csv_path.empty()) return crawler_rollout(config, policy, theta, steps, env_seed, action_seed);
  std::ofstream out(csv_path);
  if (!out) throw InputError("cannot write crawler pose log '" + csv_path + "'");
  const RolloutResult result = crawler_rollout(config, policy, theta, steps, env_seed, action_seed, &out);
  out.flush();
  if (!out) throw InputError("failed writing crawler pose log '" + csv_path + "'");
  return result;
}

namespace {

/// avg_reward: mean reward per step of one task's channel (or of a reward expression) over a
/// seeded rollout of the task's policy in a fresh environment. Every evaluation uses the same
/// seeds (common random numbers), so differences between evaluations come from θ alone.
class CrawlerEvaluator final : public Evaluator {
 public:
  CrawlerEvaluator(CrawlerConfig config, const Policy& policy, const EvalOptions& options,
                   std::optional<RewardExpression> expression = std::nullopt)
      : config_(std::move(config)), policy_(policy), options_(options), expression_(std::move(expression)) {}
  const std::string& metric() const override { return metric_; }
  double evaluate(std::size_t task, const double* theta) override {
    const std::uint64_t env_seed = mix_seed(options_.seed ^ 0x6372617765720001ULL);
    const std::uint64_t action_seed = mix_seed(options_.seed ^ 0x6372617765720002ULL);
    RewardExpression* expression = expression_ ? &*expression_ : nullptr;
    const RolloutResult result =
        crawler_rollout(config_, policy_, theta, options_.rollout_steps, env_seed, action_seed, nullptr, expression);
    return expression ? result.mean_expression : result.mean_reward.at(task);
  }

 private:
  CrawlerConfig config_;
  const Policy& policy_;
  EvalOptions options_;
  std::optional<RewardExpression> expression_;
  std::string metric_ = "avg_reward";
};

}  // namespace

std::string load_crawler_config(const EnvOptions& options) {
  CrawlerConfig config;
  if (!options.crawler_file.empty()) {
    std::ifstream in(options.crawler_file);
    if (!in) throw InputError("cannot read crawler file '" + options.crawler_file + "'");
    std::ostringstream text;
    text << in.rdbuf();
    config = CrawlerConfig::parse(text.str(), options.crawler_file);
  }
  config.features = options.features;
  config.validate();
  return config.to_yaml();
}

std::unique_ptr<Environment> make_crawler_environment(const std::string& config_text, std::uint64_t seed) {
  return std::make_unique<CrawlerEnvironment>(CrawlerConfig::parse(config_text, "crawler config"), seed);
}

std::string crawler_features(const std::string& config_text) {
  return CrawlerConfig::parse(config_text, "crawler config").features;
}

std::unique_ptr<Policy> make_crawler_policy(const std::string& config_text) {
  return std::make_unique<GaussianPolicy>(parse_feature_kind(CrawlerConfig::parse(config_text, "crawler config").features));
}

std::unique_ptr<Evaluator> make_crawler_evaluator(const std::string& config_text, const Policy& policy,
                                                  const EvalOptions& options) {
  return std::make_unique<CrawlerEvaluator>(CrawlerConfig::parse(config_text, "crawler config"), policy, options);
}

std::unique_ptr<Evaluator> make_crawler_reward_evaluator(const std::string& config_text, const Policy& policy,
                                                         const EvalOptions& options, RewardExpression reward) {
  return std::make_unique<CrawlerEvaluator>(CrawlerConfig::parse(config_text, "crawler config"), policy, options,
                                            std::move(reward));
}

std::vector<TaskExpression> crawler_config_tasks(const std::string&) { return crawler_task_expressions(); }

}  // namespace chorus
