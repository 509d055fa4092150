#include "sim/world.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "models/truss.h"
#include "sim/scene.h"

namespace climb::sim {
namespace {

// ----------------------------------------------- process-wide MuJoCo hooks --

std::mutex& WarningMutex() {
  static std::mutex m;
  return m;
}
std::vector<std::string>& WarningLog() {
  static std::vector<std::string> log;
  return log;
}

void ThrowingErrorHandler(const char* message) {
  throw MujocoError(fmt::format("MuJoCo error: {}", message));
}
void RecordingWarningHandler(const char* message) {
  std::lock_guard<std::mutex> lock(WarningMutex());
  WarningLog().emplace_back(message);
}

// the contact filter is a global callback: it finds the World of an mjData
std::mutex& RegistryMutex() {
  static std::mutex m;
  return m;
}
std::unordered_map<const mjData*, const World*>& Registry() {
  static std::unordered_map<const mjData*, const World*> r;
  return r;
}
// bumped (under the mutex) whenever the registry changes: a thread's last
// lookup stays good while it is unchanged (the filter runs for every geom
// pair MuJoCo considers, hundreds per collision update)
std::atomic<unsigned long> g_registry_generation{0};
void RegistryChanged() {
  g_registry_generation.fetch_add(1, std::memory_order_release);
}

void InstallHooks();

// A capsule (the segment a–b, radius r) that contains geom g in its current
// pose, or false for planes and height fields (unbounded). A cylinder or
// capsule is its own axis; a box lies within the capsule along its longest
// axis with the radius of its cross-section's diagonal; other shapes lie
// within MuJoCo's bounding sphere.
bool BoundingCapsule(const mjModel* m, const mjData* d, int g,
                     Eigen::Vector3d* a, Eigen::Vector3d* b, double* r) {
  const mjtNum* size = m->geom_size + 3 * g;
  const mjtNum* xmat = d->geom_xmat + 9 * g;  // row-major
  const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                          d->geom_xpos[3 * g + 2]);
  int axis = -1;
  double half = 0.0;
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE:
    case mjGEOM_HFIELD:
      return false;
    case mjGEOM_SPHERE:
      *r = size[0];
      break;
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER:
      axis = 2;
      half = size[1];
      *r = size[0];
      break;
    case mjGEOM_BOX:
      axis = static_cast<int>(std::max_element(size, size + 3) - size);
      half = size[axis];
      {
        const double x = size[(axis + 1) % 3], y = size[(axis + 2) % 3];
        *r = std::sqrt(x * x + y * y);
      }
      break;
    default:
      *r = m->geom_rbound[g];
      break;
  }
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  if (axis >= 0)
    u = Eigen::Vector3d(xmat[axis], xmat[3 + axis], xmat[6 + axis]);
  *a = p - half * u;
  *b = p + half * u;
  return true;
}

// True when geoms g1 and g2 cannot touch, not even within their margins
// (both are summed: MuJoCo uses the larger), because their bounding spheres
// are apart: MuJoCo's own first test, done here before anything else the
// filter does (a truss is one body, so every truss geom meets every robot
// geom here, about a thousand pairs per update on a 30-member truss)
bool BoundingSpheresApart(const mjModel* m, const mjData* d, int g1, int g2) {
  const double reach = m->geom_rbound[g1] + m->geom_rbound[g2] +
                       m->geom_margin[g1] + m->geom_margin[g2];
  return m->geom_rbound[g1] > 0 && m->geom_rbound[g2] > 0 &&
         (Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g1) -
          Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g2))
                 .squaredNorm() > reach * reach;
}

// The same for the bounding capsules. MuJoCo 2.2.2 hands every pair whose
// bounding spheres overlap to its narrow phase, and for cylinders that is
// libccd's MPR, the largest cost of a collision update; a truss member's
// bounding sphere is as wide as the member is long.
bool BoundingCapsulesApart(const mjModel* m, const mjData* d, int g1, int g2) {
  Eigen::Vector3d a1, b1, a2, b2;
  double r1 = 0, r2 = 0;
  if (!BoundingCapsule(m, d, g1, &a1, &b1, &r1) ||
      !BoundingCapsule(m, d, g2, &a2, &b2, &r2)) {
    return false;
  }
  // 1 µm of slack covers the rounding of the closest-point computation
  constexpr double kSlack = 1e-6;
  const double reach =
      r1 + r2 + m->geom_margin[g1] + m->geom_margin[g2] + kSlack;
  return models::SegmentDistance(a1, b1, a2, b2) > reach;
}

// MuJoCo's default rules for a geom pair: contype/conaffinity, same body,
// parent-child
bool DefaultRulesReject(const mjModel* m, int g1, int g2) {
  if (!((m->geom_contype[g1] & m->geom_conaffinity[g2]) ||
        (m->geom_contype[g2] & m->geom_conaffinity[g1]))) {
    return true;
  }
  const int w1 = m->body_weldid[m->geom_bodyid[g1]];
  const int w2 = m->body_weldid[m->geom_bodyid[g2]];
  if (w1 == w2) return true;
  if (!(m->opt.disableflags & mjDSBL_FILTERPARENT)) {
    const int p1 = m->body_weldid[m->body_parentid[w1]];
    const int p2 = m->body_weldid[m->body_parentid[w2]];
    if ((w2 != 0 && p1 == w2) || (w1 != 0 && p2 == w1)) return true;
  }
  return false;
}

}  // namespace

int ContactFilterTrampoline(const mjModel* m, mjData* d, int g1, int g2) {
  if (DefaultRulesReject(m, g1, g2)) return 1;
  if (BoundingSpheresApart(m, d, g1, g2)) return 1;
  thread_local const mjData* last_data = nullptr;
  thread_local const World* last_world = nullptr;
  thread_local unsigned long last_generation = ~0ul;
  const unsigned long generation =
      g_registry_generation.load(std::memory_order_acquire);
  if (d != last_data || generation != last_generation) {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    auto it = Registry().find(d);
    last_world = it != Registry().end() ? it->second : nullptr;
    last_data = d;
    last_generation = g_registry_generation.load(std::memory_order_relaxed);
  }
  if ((last_world == nullptr || last_world->capsule_prefilter_) &&
      BoundingCapsulesApart(m, d, g1, g2)) {
    return 1;
  }
  return last_world != nullptr && last_world->RejectPair(g1, g2) ? 1 : 0;
}

namespace {

void InstallHooks() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowingErrorHandler;
    mju_user_warning = RecordingWarningHandler;
    mjcb_contactfilter = ContactFilterTrampoline;
  });
}

std::string Name(const mjModel* m, mjtObj type, int id) {
  const char* n = mj_id2name(m, type, id);
  return n ? n : fmt::format("#{}", id);
}

bool StartsWith(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

Eigen::Isometry3d PoseFrom(const mjtNum* pos, const mjtNum* xmat) {
  // MuJoCo stores rotation matrices row-major
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = xmat[3 * r + c];
  return X;
}

}  // namespace

void World::ModelDeleter::operator()(mjModel* m) const { mj_deleteModel(m); }
void World::DataDeleter::operator()(mjData* d) const { mj_deleteData(d); }

World::World(const std::string& mjcf, const std::string& name) {
  InstallHooks();
  // compile from memory through a heap-allocated VFS (it is ~2 MB)
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string file = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(),
                          static_cast<int>(mjcf.size())) != 0) {
    throw MujocoError("cannot create a MuJoCo VFS file for " + name);
  }
  const int index = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs->filedata[index], mjcf.data(), mjcf.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m)
    throw MujocoError(
        fmt::format("{}: MuJoCo could not load it: {}", name, error));
  model_.reset(m);
  data_.reset(mj_makeData(m));
  {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    Registry()[data_.get()] = this;
    RegistryChanged();
  }
  Classify();
  mj_forward(model_.get(), data_.get());
  DetectHeldMembers();
}

World::~World() {
  if (data_) {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    Registry().erase(data_.get());
    RegistryChanged();
  }
}

World::World(World&& other) noexcept { *this = std::move(other); }

World& World::operator=(World&& other) noexcept {
  if (this == &other) return *this;
  std::lock_guard<std::mutex> lock(RegistryMutex());
  if (data_) Registry().erase(data_.get());
  model_ = std::move(other.model_);
  data_ = std::move(other.data_);
  robot_ = other.robot_;
  geom_kind_ = std::move(other.geom_kind_);
  geom_member_ = std::move(other.geom_member_);
  geom_linker_ = std::move(other.geom_linker_);
  member_ids_ = std::move(other.member_ids_);
  member_radius_ = std::move(other.member_radius_);
  held_ = other.held_;
  ignored_ = other.ignored_;
  gravity_compensation_ = other.gravity_compensation_;
  compensation_ = other.compensation_;
  if (data_) Registry()[data_.get()] = this;
  RegistryChanged();
  return *this;
}

int World::Joint(const std::string& name) const {
  return mj_name2id(model_.get(), mjOBJ_JOINT, name.c_str());
}

void World::Classify() {
  const mjModel* m = model_.get();
  const models::ClimbotParams params;
  // the robot is present when all five joints exist
  robot_.present = true;
  for (int j = 0; j < 5; ++j) {
    const int id = Joint(params.joint_names[j]);
    const int act =
        mj_name2id(m, mjOBJ_ACTUATOR, params.joint_names[j].c_str());
    if (id < 0 || act < 0) {
      robot_.present = false;
      break;
    }
    robot_.qpos[j] = m->jnt_qposadr[id];
    robot_.dof[j] = m->jnt_dofadr[id];
    robot_.actuator[j] = act;
    robot_.chain_body[j + 1] = m->jnt_bodyid[id];
  }
  for (int g = 1; robot_.present && g <= 2; ++g) {
    robot_.gripper_body[g - 1] =
        mj_name2id(m, mjOBJ_BODY, models::GripperBodyName(g).c_str());
    robot_.grasp_site[g - 1] =
        mj_name2id(m, mjOBJ_SITE, models::GraspSiteName(g).c_str());
    robot_.weld[g - 1] =
        mj_name2id(m, mjOBJ_EQUALITY, models::WeldName(g).c_str());
    for (int f = 0; f < 2; ++f) {
      robot_.finger_actuator[g - 1][f] = mj_name2id(
          m, mjOBJ_ACTUATOR, models::FingerActuatorName(g, f).c_str());
    }
    if (robot_.gripper_body[g - 1] < 0 || robot_.grasp_site[g - 1] < 0 ||
        robot_.weld[g - 1] < 0) {
      robot_.present = false;
    }
  }
  robot_.chain_body[0] = robot_.gripper_body[0];
  robot_.chain_body[6] = robot_.gripper_body[1];
  robot_.finger_stroke = params.finger_stroke;
  robot_.root_qpos = -1;
  if (robot_.present) {
    const int body = robot_.gripper_body[0];
    if (m->body_jntnum[body] == 1 &&
        m->jnt_type[m->body_jntadr[body]] == mjJNT_FREE) {
      robot_.root_qpos = m->jnt_qposadr[m->body_jntadr[body]];
      robot_.root_dof = m->jnt_dofadr[m->body_jntadr[body]];
    }
  }
  ClassifyGeoms();
  held_ = {-1, -1};
}

// which geoms are truss, which are each gripper, which the rest of the robot
void World::ClassifyGeoms() {
  const mjModel* m = model_.get();
  geom_kind_.assign(m->ngeom, GeomKind::kOther);
  geom_member_.assign(m->ngeom, -1);
  geom_linker_.assign(m->ngeom, -1);
  int linkers = 0;
  member_ids_.clear();
  member_radius_.clear();
  const int root = robot_.present ? m->body_rootid[robot_.gripper_body[0]] : -1;
  for (int g = 0; g < m->ngeom; ++g) {
    const std::string name = Name(m, mjOBJ_GEOM, g);
    const int body = m->geom_bodyid[g];
    if (StartsWith(name, kMemberPrefix)) {
      geom_kind_[g] = GeomKind::kMember;
      geom_member_[g] = static_cast<int>(member_ids_.size());
      member_ids_.push_back(name.substr(std::strlen(kMemberPrefix)));
      member_radius_.push_back(m->geom_size[3 * g]);
    } else if (StartsWith(name, kLinkerPrefix)) {
      geom_kind_[g] = GeomKind::kLinker;
      geom_linker_[g] = linkers++;
    } else if (name == kGroundName) {
      geom_kind_[g] = GeomKind::kGround;
    } else if (robot_.present && m->body_rootid[body] == root) {
      geom_kind_[g] = GeomKind::kRobot;
      // a gripper's geoms: its body and the finger bodies under it
      for (int k = 0; k < 2; ++k) {
        const int gb = robot_.gripper_body[k];
        if (body == gb || m->body_parentid[body] == gb) {
          geom_kind_[g] = k == 0 ? GeomKind::kGripper1 : GeomKind::kGripper2;
        }
      }
    }
  }
}

void World::DetectHeldMembers() {
  // a weld active at load holds the member whose axis runs through its
  // grasp centre (within the member's radius)
  const mjModel* m = model_.get();
  for (int k = 0; robot_.present && k < 2; ++k) {
    if (!m->eq_active[robot_.weld[k]]) continue;
    const Eigen::Vector3d p_WG = GraspPose(k + 1).translation();
    double best = std::numeric_limits<double>::infinity();
    for (int g = 0; g < m->ngeom; ++g) {
      if (geom_kind_[g] != GeomKind::kMember) continue;
      const Eigen::Isometry3d X_WM =
          PoseFrom(data_->geom_xpos + 3 * g, data_->geom_xmat + 9 * g);
      const Eigen::Vector3d p_MG = X_WM.inverse() * p_WG;
      const double half = m->geom_size[3 * g + 1];
      const double radial = p_MG.head<2>().norm();
      if (std::abs(p_MG.z()) <= half && radial <= m->geom_size[3 * g] &&
          radial < best) {
        best = radial;
        held_[k] = geom_member_[g];
      }
    }
  }
}

bool World::IsRobotKind(GeomKind k) {
  return k == GeomKind::kRobot || k == GeomKind::kGripper1 ||
         k == GeomKind::kGripper2;
}

bool World::IsTrussKind(GeomKind k) {
  return k == GeomKind::kMember || k == GeomKind::kLinker ||
         k == GeomKind::kGround;
}

World::GeomInfo World::Geom(int geom_id) const {
  GeomInfo info;
  if (geom_id < 0 || geom_id >= static_cast<int>(geom_kind_.size()))
    return info;
  info.kind = geom_kind_[geom_id];
  switch (info.kind) {
    case GeomKind::kMember:
      info.index = geom_member_[geom_id];
      break;
    case GeomKind::kLinker:
      info.index = geom_linker_[geom_id];
      break;
    case GeomKind::kRobot:
    case GeomKind::kGripper1:
    case GeomKind::kGripper2:
      info.index = model_->geom_bodyid[geom_id];
      break;
    default:
      break;
  }
  return info;
}

bool World::RejectPair(int g1, int g2) const {
  // a gripper never collides with the member it holds (or is told to
  // ignore)
  for (int k = 0; k < 2; ++k) {
    const GeomKind gk = k == 0 ? GeomKind::kGripper1 : GeomKind::kGripper2;
    for (const int member : {held_[k], ignored_[k]}) {
      if (member < 0) continue;
      if ((geom_kind_[g1] == gk && geom_member_[g2] == member) ||
          (geom_kind_[g2] == gk && geom_member_[g1] == member)) {
        return true;
      }
    }
  }
  return false;
}

double World::time() const { return data_->time; }
double World::timestep() const { return model_->opt.timestep; }

void World::Step(int n) {
  for (int i = 0; i < n; ++i) {
    if (gravity_compensation_) ApplyGravityCompensation();
    mj_step(model_.get(), data_.get());
  }
}

void World::SetGravityCompensation(bool on) {
  gravity_compensation_ = on && robot_.present;
  if (!gravity_compensation_) {
    compensation_.setZero();
    for (int j = 0; robot_.present && j < 5; ++j)
      data_->qfrc_applied[robot_.dof[j]] = 0.0;
  }
}

void World::ApplyGravityCompensation() {
  // Static equilibrium with gripper B welded: the joint torques τ and the
  // weld's wrench f on B balance the bias forces, τ + Jᵀf = qfrc_bias, and
  // the free root joint has no actuator, so J_rootᵀ f = bias_root (J is B's
  // 6 × nv Jacobian; J_root, its 6 × 6 block of the root's dofs, is
  // invertible). Uses qfrc_bias and the Jacobian of the last forward pass
  // (one step old), which at a 2 ms step is indistinguishable.
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  compensation_.setZero();
  const bool w1 = m->eq_active[robot_.weld[0]] != 0;
  const bool w2 = m->eq_active[robot_.weld[1]] != 0;
  if (w1 != w2) {
    const int body = robot_.gripper_body[w1 ? 0 : 1];
    Eigen::Matrix<double, 5, 1> bias;
    for (int j = 0; j < 5; ++j) bias[j] = d->qfrc_bias[robot_.dof[j]];
    compensation_ = bias;
    if (robot_.root_dof >= 0) {
      const int nv = m->nv;
      std::vector<mjtNum> jac(6 * static_cast<size_t>(nv));
      mj_jacBody(m, d, jac.data(), jac.data() + 3 * nv, body);
      // J is row-major 6 × nv: rows 0–2 translation, 3–5 rotation
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                     Eigen::RowMajor>>
          J(jac.data(), 6, nv);
      const Eigen::Matrix<double, 6, 6> J_root =
          J.middleCols<6>(robot_.root_dof);
      Eigen::Matrix<double, 6, 1> bias_root;
      for (int i = 0; i < 6; ++i)
        bias_root[i] = d->qfrc_bias[robot_.root_dof + i];
      const Eigen::Matrix<double, 6, 1> f =
          J_root.transpose().fullPivLu().solve(bias_root);
      for (int j = 0; j < 5; ++j)
        compensation_[j] -= J.col(robot_.dof[j]).dot(f);
    }
    for (int j = 0; j < 5; ++j) {
      const int a = robot_.actuator[j];
      if (m->actuator_forcelimited[a]) {
        compensation_[j] =
            std::clamp(compensation_[j], m->actuator_forcerange[2 * a],
                       m->actuator_forcerange[2 * a + 1]);
      }
    }
  }
  for (int j = 0; j < 5; ++j) d->qfrc_applied[robot_.dof[j]] = compensation_[j];
}

void World::Forward() { mj_forward(model_.get(), data_.get()); }

models::JointVector World::JointPositions() const {
  models::JointVector q;
  for (int j = 0; j < 5; ++j) q[j] = data_->qpos[robot_.qpos[j]];
  return q;
}

void World::SetJointPositions(const models::JointVector& q) {
  for (int j = 0; j < 5; ++j) {
    data_->qpos[robot_.qpos[j]] = q[j];
    data_->qvel[robot_.dof[j]] = 0.0;
  }
}

void World::SetRootPose(const Eigen::Isometry3d& X_WG1) {
  if (robot_.root_qpos < 0) {
    throw std::invalid_argument(
        "World::SetRootPose: the scene has no robot with a free root joint");
  }
  // MuJoCo's free joint: position, then a w-first quaternion
  const Eigen::Quaterniond q(X_WG1.rotation());
  mjtNum* qpos = data_->qpos + robot_.root_qpos;
  for (int i = 0; i < 3; ++i) qpos[i] = X_WG1.translation()[i];
  qpos[3] = q.w();
  qpos[4] = q.x();
  qpos[5] = q.y();
  qpos[6] = q.z();
  const int dof =
      model_->jnt_dofadr[model_->body_jntadr[robot_.gripper_body[0]]];
  for (int i = 0; i < 6; ++i) data_->qvel[dof + i] = 0.0;
}

void World::UpdateCollisions() {
  mj_kinematics(model_.get(), data_.get());
  mj_collision(model_.get(), data_.get());
}

void World::SetJointTargets(const models::JointVector& q) {
  for (int j = 0; j < 5; ++j) data_->ctrl[robot_.actuator[j]] = q[j];
}

models::JointVector World::JointTargets() const {
  models::JointVector q;
  for (int j = 0; j < 5; ++j) q[j] = data_->ctrl[robot_.actuator[j]];
  return q;
}

models::JointVector World::ServoTorques() const {
  models::JointVector tau;
  for (int j = 0; j < 5; ++j)
    tau[j] = data_->actuator_force[robot_.actuator[j]];
  return tau;
}

Eigen::Isometry3d World::GraspPose(int gripper) const {
  if (gripper != 1 && gripper != 2) {
    throw std::invalid_argument(
        fmt::format("World::GraspPose: gripper {} is not 1 or 2", gripper));
  }
  const int s = robot_.grasp_site[gripper - 1];
  return PoseFrom(data_->site_xpos + 3 * s, data_->site_xmat + 9 * s);
}

Eigen::Isometry3d World::SitePose(const std::string& site) const {
  const int s = mj_name2id(model_.get(), mjOBJ_SITE, site.c_str());
  if (s < 0)
    throw std::invalid_argument("World::SitePose: no site '" + site + "'");
  return PoseFrom(data_->site_xpos + 3 * s, data_->site_xmat + 9 * s);
}

void World::Grasp(int gripper, const std::string& member_id,
                  const std::optional<Eigen::Isometry3d>& X_WG) {
  if (!robot_.present || (gripper != 1 && gripper != 2)) {
    throw std::invalid_argument(fmt::format(
        "World::Grasp: gripper {} is not 1 or 2 (or the scene has no robot)",
        gripper));
  }
  int member = -1;
  for (size_t i = 0; i < member_ids_.size(); ++i) {
    if (member_ids_[i] == member_id) member = static_cast<int>(i);
  }
  if (member < 0) {
    throw std::invalid_argument(
        fmt::format("World::Grasp: the scene has no member '{}'", member_id));
  }
  const mjModel* m = model_.get();
  mj_kinematics(m, data_.get());
  // weld world → gripper body: anchor at the body origin (the grasp centre),
  // relative pose = the body's current pose in W (2.2.2 eq_data layout)
  const int k = gripper - 1;
  const int body = robot_.gripper_body[k];
  mjtNum* eq = model_->eq_data + mjNEQDATA * robot_.weld[k];
  for (int i = 0; i < 3; ++i) eq[i] = 0.0;
  if (X_WG) {
    // the gripper body's frame is its grasp frame (models::ClimbotMjcf)
    const Eigen::Quaterniond q(X_WG->rotation());
    for (int i = 0; i < 3; ++i) eq[3 + i] = X_WG->translation()[i];
    eq[6] = q.w();
    eq[7] = q.x();
    eq[8] = q.y();
    eq[9] = q.z();
  } else {
    for (int i = 0; i < 3; ++i) eq[3 + i] = data_->xpos[3 * body + i];
    for (int i = 0; i < 4; ++i) eq[6 + i] = data_->xquat[4 * body + i];
  }
  eq[10] = 1.0;
  model_->eq_active[robot_.weld[k]] = 1;
  held_[k] = member;
  // close the fingers onto the member's surface
  const double closing = std::clamp(
      robot_.finger_stroke - member_radius_[member], 0.0, robot_.finger_stroke);
  for (int f = 0; f < 2; ++f) {
    if (robot_.finger_actuator[k][f] >= 0)
      data_->ctrl[robot_.finger_actuator[k][f]] = closing;
  }
}

void World::IgnoreContacts(int gripper, const std::string& member_id) {
  if (gripper != 1 && gripper != 2) {
    throw std::invalid_argument(fmt::format(
        "World::IgnoreContacts: gripper {} is not 1 or 2", gripper));
  }
  int member = -1;
  for (size_t i = 0; i < member_ids_.size(); ++i) {
    if (member_ids_[i] == member_id) member = static_cast<int>(i);
  }
  if (member < 0 && !member_id.empty()) {
    throw std::invalid_argument(fmt::format(
        "World::IgnoreContacts: the scene has no member '{}'", member_id));
  }
  ignored_[gripper - 1] = member;
}

void World::Release(int gripper) {
  if (!robot_.present || (gripper != 1 && gripper != 2)) {
    throw std::invalid_argument(
        fmt::format("World::Release: gripper {} is not 1 or 2", gripper));
  }
  const int k = gripper - 1;
  model_->eq_active[robot_.weld[k]] = 0;
  held_[k] = -1;
  for (int f = 0; f < 2; ++f) {
    if (robot_.finger_actuator[k][f] >= 0)
      data_->ctrl[robot_.finger_actuator[k][f]] = 0.0;
  }
}

std::optional<std::string> World::HeldMember(int gripper) const {
  if (gripper != 1 && gripper != 2) return std::nullopt;
  const int h = held_[gripper - 1];
  if (h < 0) return std::nullopt;
  return member_ids_[h];
}

bool World::WeldActive(int gripper) const {
  return robot_.present && (gripper == 1 || gripper == 2) &&
         model_->eq_active[robot_.weld[gripper - 1]] != 0;
}

std::vector<RobotContact> World::RobotTrussContacts() const {
  const mjModel* m = model_.get();
  std::vector<RobotContact> out;
  auto is_robot = [&](int g) { return IsRobotKind(geom_kind_[g]); };
  auto is_truss = [&](int g) { return IsTrussKind(geom_kind_[g]); };
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    int r = c.geom1, t = c.geom2;
    if (!is_robot(r)) std::swap(r, t);
    if (!is_robot(r) || !is_truss(t)) continue;
    if (RejectPair(r, t)) continue;
    RobotContact rc;
    rc.robot_geom = Name(m, mjOBJ_GEOM, r);
    const std::string tn = Name(m, mjOBJ_GEOM, t);
    if (geom_kind_[t] == GeomKind::kMember) {
      rc.truss_object = member_ids_[geom_member_[t]];
      rc.is_member = true;
    } else if (geom_kind_[t] == GeomKind::kLinker) {
      rc.truss_object = tn.substr(std::strlen(kLinkerPrefix));
    } else {
      rc.truss_object = tn;
    }
    rc.p_W = Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
    rc.penetration = -c.dist;
    if (geom_kind_[r] == GeomKind::kGripper1) rc.gripper = 1;
    if (geom_kind_[r] == GeomKind::kGripper2) rc.gripper = 2;
    out.push_back(rc);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> World::SelfContacts() const {
  std::vector<std::pair<std::string, std::string>> out;
  auto is_robot = [&](int g) { return IsRobotKind(geom_kind_[g]); };
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    if (is_robot(c.geom1) && is_robot(c.geom2)) {
      out.emplace_back(Name(model_.get(), mjOBJ_GEOM, c.geom1),
                       Name(model_.get(), mjOBJ_GEOM, c.geom2));
    }
  }
  return out;
}

int World::ChainBody(int geom) const {
  // the geom's body or the nearest ancestor in the chain g1 … g2
  const mjModel* m = model_.get();
  for (int b = m->geom_bodyid[geom]; b > 0; b = m->body_parentid[b]) {
    for (int k = 0; k < 7; ++k)
      if (robot_.chain_body[k] == b) return k;
  }
  return -1;
}

std::vector<RobotGeomShape> World::RobotGeomShapes() const {
  const mjModel* m = model_.get();
  std::vector<RobotGeomShape> out;
  for (int g = 0; robot_.present && g < m->ngeom; ++g) {
    if (!IsRobotKind(geom_kind_[g])) continue;
    const int chain = ChainBody(g);
    if (chain < 0) continue;
    RobotGeomShape shape;
    shape.name = Name(m, mjOBJ_GEOM, g);
    shape.body = chain;
    if (geom_kind_[g] == GeomKind::kGripper1) shape.gripper = 1;
    if (geom_kind_[g] == GeomKind::kGripper2) shape.gripper = 2;
    shape.type = m->geom_type[g] == mjGEOM_CYLINDER
                     ? RobotGeomShape::Type::kCylinder
                 : m->geom_type[g] == mjGEOM_BOX ? RobotGeomShape::Type::kBox
                                                 : RobotGeomShape::Type::kOther;
    shape.size = Eigen::Vector3d(m->geom_size + 3 * g);
    const int b = robot_.chain_body[chain];
    shape.X_BG = PoseFrom(data_->xpos + 3 * b, data_->xmat + 9 * b).inverse() *
                 PoseFrom(data_->geom_xpos + 3 * g, data_->geom_xmat + 9 * g);
    out.push_back(shape);
  }
  return out;
}

std::vector<std::pair<int, int>> World::RobotSelfPairs() const {
  const mjModel* m = model_.get();
  std::vector<int> geoms;  // the robot geoms RobotGeomShapes() lists
  for (int g = 0; robot_.present && g < m->ngeom; ++g)
    if (IsRobotKind(geom_kind_[g]) && ChainBody(g) >= 0) geoms.push_back(g);
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < static_cast<int>(geoms.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(geoms.size()); ++j)
      if (!DefaultRulesReject(m, geoms[i], geoms[j])) out.emplace_back(i, j);
  return out;
}

bool World::ContactBufferFull() const { return data_->ncon >= model_->nconmax; }

std::vector<std::string> World::Warnings() const {
  std::vector<std::string> out;
  for (int i = 0; i < mjNWARNING; ++i) {
    if (data_->warning[i].number > 0) {
      out.push_back(
          fmt::format("MuJoCo warning kind {} raised {} times (last info {})",
                      i, data_->warning[i].number, data_->warning[i].lastinfo));
    }
  }
  std::lock_guard<std::mutex> lock(WarningMutex());
  for (const auto& w : WarningLog()) out.push_back(w);
  return out;
}

std::vector<std::string> World::MemberIds() const { return member_ids_; }

// --------------------------------------------------------- trajectories --

void JointTrajectory::Validate() const {
  if (t.empty() || t.size() != q.size()) {
    throw std::invalid_argument(fmt::format(
        "JointTrajectory: {} times and {} waypoints; expected the same number, "
        "at least one",
        t.size(), q.size()));
  }
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !q[i].allFinite()) {
      throw std::invalid_argument(
          fmt::format("JointTrajectory: waypoint {} is not finite", i));
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw std::invalid_argument(fmt::format(
          "JointTrajectory: waypoint {} has t = {} <= t[{}] = {}; times must "
          "increase strictly",
          i, t[i], i - 1, t[i - 1]));
    }
  }
}

models::JointVector JointTrajectory::Sample(double time) const {
  if (time <= t.front()) return q.front();
  if (time >= t.back()) return q.back();
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const size_t i = static_cast<size_t>(it - t.begin());
  const double u = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return (1.0 - u) * q[i - 1] + u * q[i];
}

TrackingSummary FollowTrajectory(World& world,
                                 const JointTrajectory& trajectory,
                                 const TrackingOptions& options,
                                 const TrackingMonitor& monitor) {
  trajectory.Validate();
  const auto start = std::chrono::steady_clock::now();
  TrackingSummary summary;
  const double t0 = world.time();
  const double end = trajectory.Duration() + options.settle_time;
  while (world.time() - t0 < end) {
    const double tau = trajectory.t.front() + (world.time() - t0);
    const models::JointVector ref = trajectory.Sample(tau);
    world.SetJointTargets(ref);
    world.Step();
    ++summary.steps;
    const models::JointVector now = trajectory.Sample(tau + world.timestep());
    const double err = (world.JointPositions() - now).cwiseAbs().maxCoeff();
    summary.max_error = std::max(summary.max_error, err);
    if (monitor && !monitor(now)) {
      summary.stopped = true;
      break;
    }
  }
  summary.duration = world.time() - t0;
  summary.final_error =
      (world.JointPositions() - trajectory.q.back()).cwiseAbs().maxCoeff();
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return summary;
}

std::string MujocoVersion() {
  const int v = mj_version();
  return std::to_string(v / 100) + "." + std::to_string(v / 10 % 10) + "." +
         std::to_string(v % 10);
}

}  // namespace climb::sim
