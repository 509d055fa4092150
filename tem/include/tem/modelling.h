#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "models/truss.h"
#include "tem/point_cloud.h"

namespace climb::tem {

// ------------------------------------------------- initial modelling ----

/// The earlier system's method (TPEA): planes out, normals, cylinders one
/// after another, each cylinder's inliers split into runs along its axis.
struct InitialOptions {
  /// working resolution: the cloud is voxel-downsampled to this leaf (m)
  /// first (0: as given); RANSAC's cost grows with the point count
  double leaf{0.01};
  // planes: RANSAC (SACMODEL_PLANE), repeated while a plane holds at
  // least `plane_min_share` of the remaining points. A plane's inliers must
  // also fill `plane_min_fill` of the 5 cm cells within their convex hull
  // in the plane: the ground or a wall does, the coplanar front strips of
  // several members (a truss face) do not
  double plane_threshold{0.02};  // m: the ground at grazing incidence and
                                 // 4 m is noisy (Kinect σ ≈ 1 cm there)
  int plane_iterations{200};
  double plane_min_share{0.15};
  // measured on the shipped scans: the ground 0.70-0.91, the truss faces
  // behind it 0.10-0.24
  double plane_min_fill{0.5};
  int max_planes{4};
  /// smoothing: the cloud without planes is projected onto its moving
  /// least-squares surface over this radius (m; PCL MovingLeastSquares, 2nd
  /// order), which also gives the normals; 0: raw points, k-NN normals. The
  /// voxel-fused map keeps each frame's depth noise as a shell several mm
  /// thick (σ ≈ 4-5 mm at 3 m), and k-NN normals over it on a 44 mm pole
  /// face the sensor, not the axis: RANSAC then finds no cylinder there in
  /// 40000 iterations (ladder rungs, measured), where the MLS normals are
  /// radial. 20 mm spans a pole's visible half without reaching past it
  double smoothing_radius{0.02};
  // normals without smoothing: k nearest neighbours (20 at the 1 cm working
  // leaf: more smear the normals of 40 mm poles and RANSAC then
  // underestimates r)
  int normal_neighbours{20};
  // cylinders (SACSegmentationFromNormals, RANSAC), removed one by one;
  // radius limits default to the gripper's pole range (40-80 mm diameter)
  // widened by 5 mm so that ungraspable members are still found
  double cylinder_threshold{0.01};  // m, about 5 σ of Kinect noise at 2.5 m
  double cylinder_normal_weight{0.05};
  int cylinder_iterations{1000};
  /// When a RANSAC run finds no cylinder, one more run with this many
  /// iterations decides whether extraction ends: the last members are a
  /// small share of the points left, and with the sampled normals' noise few
  /// of their pairs give a good axis (a 1.2 m bottom member partly hidden by
  /// the robot was missed at 1000 and found at 5000).
  int cylinder_final_iterations{8000};
  /// When that run finds none either, each Euclidean cluster of the points
  /// left (points this close, m) is fitted on its own, largest first: a
  /// member left over is a small share of all the points left but most of
  /// its cluster's (scaffold_bay's 0.9 m transoms were 2-6% of 15k points).
  /// 0: no cluster fits.
  double cylinder_cluster_tolerance{0.02};
  /// A cluster in which RANSAC finds no cylinder is fitted by its shape:
  /// the axis along its densest line's principal direction, the radius the
  /// median of the cylinders found so far, the axis placed by the circle of
  /// that radius nearest its cross-section. For members seen from one side,
  /// whose normals are too alike for RANSAC's two-point axes and whose arc
  /// does not fix the radius (tower's far-face beams).
  bool cylinder_shape_fits{true};
  double radius_min{0.015};  // m
  double radius_max{0.045};  // m
  int min_cylinder_points{150};
  int max_cylinders{60};
  int max_rejected{5};  // stop after this many fits in a row gave no member
  // runs: the inliers' projections onto the axis are binned (run_bin); bins
  // with fewer than run_density × the median bin count are sparse (stray
  // inliers on linker faces and crossing members) and dropped; the rest is
  // split where consecutive projections are more than `run_gap` apart, and
  // shorter or sparser runs are dropped. The points of an accepted run, and
  // all pool points within 2 × cylinder_threshold of its surface, leave the
  // pool
  double run_bin{0.02};  // m
  double run_density{0.25};
  double run_gap{0.03};         // m
  double min_run_length{0.15};  // m: shorter runs are mostly junction debris
  int min_run_points{40};

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;

  /// For a close view (a hand camera at 10–50 cm): 5 mm voxels, no plane
  /// removal (there a pole's visible half fills its bounding strip like a
  /// plane, and the ground, when in view, holds no cylinder), no smoothing
  /// (a stereo σ of ~0.4 mm at 15 cm leaves no noise shell), a 4 mm
  /// cylinder threshold and runs from 10 cm.
  static InitialOptions CloseView();
};

/// One plane removed.
struct PlaneInfo {
  Eigen::Vector4d coefficients{Eigen::Vector4d::Zero()};  // n·p + d = 0
  size_t inliers{0};
  double fill{0};  // share of the 5 cm cells in its hull holding inliers
};

/// One accepted RANSAC cylinder.
struct CylinderInfo {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()};  // on the axis
  Eigen::Vector3d direction{Eigen::Vector3d::UnitZ()};
  double radius{0};
  size_t inliers{0};
  size_t runs{0};  // members made from it
};

struct InitialResult {
  /// Members, ids "i0", "i1", ... in extraction order.
  std::vector<models::Member> members;
  /// The cloud without the removed planes, smoothed when smoothing_radius >
  /// 0: TEM crops from it.
  PointCloud cloud;
  /// Unit normals of `cloud`'s points (NaN where too few neighbours).
  std::vector<Eigen::Vector3f> normals;
  /// For each member, the indices into `cloud` of its points.
  std::vector<std::vector<int>> member_points;
  std::vector<PlaneInfo> planes;
  std::vector<CylinderInfo> cylinders;
  std::string stop_reason;  // why cylinder extraction stopped
  size_t points_in{0};
  size_t points_working{0};  // after the working-resolution voxel grid
  size_t points_after_planes{0};
  size_t points_unexplained{0};  // in no member
  double seconds_planes{0};
  double seconds_normals{0};
  double seconds_cylinders{0};
  double seconds_total{0};
};

/// Runs the initial modelling on a world cloud. An empty cloud, or one
/// without cylinders, gives no members and says why in `stop_reason`.
/// Throws std::invalid_argument for bad options.
InitialResult ModelInitial(const PointCloud& cloud,
                           const InitialOptions& options);

// ------------------------------------------------------------- TEM ------

/// Truss environment modelling: sliding bounding boxes, gap endpoints,
/// merging (section III, Algorithm 1 of the paper).
struct TemOptions {
  double lambda{2.5};  // Eq. 2: each slid box reaches λ·L/2 past the end
  /// Eq. 4 threshold: a gap ends the member when G_j/G_min ≥
  /// (G_max/G_min)·ε, i.e. G_j ≥ ε·G_max. 0.5: a member's end leaves the
  /// largest gap in its box, while an occlusion or a sparse strip inside
  /// the member leaves gaps under half of it (tests/tem/gaps_test.cc).
  double epsilon{0.5};
  /// gaps shorter than this are point spacing, never an end (m): two
  /// leaves of the initial modelling's working resolution
  double min_gap{0.02};
  /// apply Eq. 4 again before the end it found (FindGapEndpoint)
  bool repeat_gap_rule{true};
  double box_margin{0.005};  // m, Θ grows by this around the member's points
  /// of the points in a slid box, those on the member's surface count:
  /// |distance from the axis − radius| ≤ surface_tolerance (m). Members
  /// meeting at a linker reach into each other's boxes; their points lie
  /// off this surface.
  double surface_tolerance{0.01};
  /// and that are no other initial member's, unless that member's axis
  /// coincides with this one's (a piece of the same member),
  /// and, when normals are given, whose normal is within this angle (rad)
  /// of the radial direction from the axis: the ends of members that meet
  /// this one at a linker, and the faces of the linker, lie near its
  /// surface but face elsewhere
  double normal_tolerance{0.35};
  /// of those, only the ones in `density_bin` stretches of the axis holding
  /// at least min_density × the member's density count (its own initial
  /// points per bin, or the box's median bin count when higher): a linker
  /// face or a crossing member leaves a few stray points on the surface, the
  /// member itself a dense band
  double density_bin{0.02};  // m
  double min_density{0.35};
  int max_slides{40};  // per end
  /// merging: two members whose axes lie within `merge_distance` of each
  /// other (every end within it of the other's axis line) and whose spans
  /// overlap or leave at most `merge_gap` between them become one. Two
  /// distinct members cannot have axes closer than the sum of their radii
  /// (≥ 40 mm for graspable poles) away from a linker, while pieces of one
  /// long member fitted separately differ by 20-30 mm at their far ends
  double merge_distance{0.04};  // m
  double merge_gap{0.08};       // m, below the narrowest linker here (0.1 m)
  /// bridging (an addition to the paper): pieces on one axis (as merging)
  /// with a longer gap, up to `bridge_gap`, become one when, of the cloud's
  /// points within the pieces' radius + `bridge_margin` of the axis, no
  /// density_bin of the gap holds min_density × the pieces' median bin
  /// count (a bin at each end of the gap aside: the fringe past the pieces'
  /// ends). Nothing was seen there: a linker, wider than its members, would
  /// have left its faces, so the gap is space the scan never saw (out of the
  /// field of view, or hidden), not the end of a member. The middle of a
  /// ladder's top rung above every view (measured: 18 cm without a dense
  /// bin) is such a gap. 0 = off
  double bridge_gap{0.4};      // m
  double bridge_margin{0.06};  // m
  /// joint pieces (an addition to the paper): a member lying wholly within
  /// `joint_reach` of one end of another member is dropped. At a joint the
  /// linker's faces and the ends of the members meeting there leave points
  /// that RANSAC or the shape fit takes for a short member across the
  /// joint; a member between two joints has points half its length from
  /// any end but its own. On the shipped trusses such pieces lay within
  /// 0.15-0.31 m of one end, and the true members are 0.9 m or longer. A
  /// true member shorter than joint_reach goes too: lower it for trusses
  /// with shorter members. 0 = off
  double joint_reach{0.4};  // m
  /// doubled members (an addition to the paper): a member lying alongside a
  /// longer one, at least half of its length within the other's span and
  /// its axis there closer to the other's than the sum of their radii, is
  /// the same member seen twice (two members cannot pass through each
  /// other) and is dropped. Refitting can leave such pairs apart by more
  /// than merge_distance
  bool drop_doubled{true};
  /// joints through a member (an addition to the paper): where another
  /// member, not parallel to this one (over 30° apart) and with its axis
  /// within the sum of their radii of this one's, ends within
  /// `split_distance` of this one's axis, in mid-span, a linker joins them
  /// there: every member ends at a linker, so this one is two members, cut
  /// at the joint with a gap as wide either side as that end lies from the
  /// axis (the linker's faces). RANSAC and merging join collinear members
  /// across a linker when a fit is wider than the member or the linker is
  /// no wider than the members. Both parts must be at least joint_reach
  /// long (or split_distance, with joint_reach off). 0 = off
  double split_distance{0.12};  // m
  /// Refit (an addition to the paper, whose merged member keeps the axes of
  /// its initial pieces): each merged member's axis and radius are fitted
  /// again by least squares (PCL's Levenberg–Marquardt cylinder
  /// optimisation) to the surface points along its whole length: those
  /// within `refit_band` of its surface, not another member's, with a radial
  /// normal. An initial piece is short and seen from few views, so its axis
  /// is tilted by ~0.5° and its radius off by up to ~9 mm, which moves the
  /// axis as far; a grasp must land within 10 mm of it. Radius and axis
  /// depth are only told apart by points that cover a wide arc of the
  /// cross-section: when they cover less than `refit_min_arc` (10° bins of
  /// at least 3 points around the axis) and the fit changes the radius by
  /// more than `refit_max_radius_change`, only the direction is refitted
  /// (the points' principal axis) and the radius kept. Iterated
  /// `refit_iterations` times with the band halved each time (0 = off). A
  /// refit that tilts the axis by more than `refit_max_tilt` or moves it
  /// more than `refit_band` is rejected (the member keeps its axis).
  int refit_iterations{2};
  double refit_band{0.02};                    // m
  double refit_max_tilt{3.0 * M_PI / 180.0};  // rad
  double refit_max_radius_change{0.003};      // m
  double refit_min_arc{M_PI};                 // rad (half the section)

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// What TEM did to one initial member.
struct CompletionInfo {
  std::string initial_id;
  int slides_a{0};  // boxes slid past a (towards n, Eq. 2) and past b
  int slides_b{0};
  double extended_a{0};  // m added at each end
  double extended_b{0};
  size_t points_collected{0};  // points in the slid boxes up to the new ends
};

struct TemResult {
  /// Completed and merged members, ids "m0", "m1", ...
  std::vector<models::Member> members;
  std::vector<CompletionInfo> completions;  // one per initial member
  /// for each member of `members`, the initial ids merged into it
  std::vector<std::vector<std::string>> merged_from;
  /// members dropped as pieces of a joint (TemOptions::joint_reach)
  std::vector<models::Member> joint_pieces;
  /// members dropped as doubles of a longer one (TemOptions::drop_doubled)
  std::vector<models::Member> doubled;
  /// members cut at joints (TemOptions::split_distance), as they were
  std::vector<models::Member> split;
  /// members whose refit was accepted, and the mean change of their axes
  /// (distance of the old midpoint from the new axis, m) and radii (m)
  int refitted{0};
  double refit_axis_shift{0};
  double refit_radius_change{0};
  double seconds_sliding{0};
  double seconds_merging{0};
  double seconds_refit{0};
};

/// Completes the initial members with sliding boxes over `cloud` (the
/// cloud without planes) and merges pieces of one member. `member_points`
/// holds each initial member's point indices into `cloud`; `normals` (one
/// per point of `cloud`, or empty for none) sharpen the surface test.
TemResult CompleteMembers(const PointCloud& cloud,
                          const std::vector<models::Member>& initial,
                          const std::vector<std::vector<int>>& member_points,
                          const TemOptions& options,
                          const std::vector<Eigen::Vector3f>& normals = {});

/// What a gripper's closed jaws tell about the member they hold: its axis
/// passes through the grasp centre along the jaws' axis, with the radius the
/// jaw opening measures. A fact, where the cloud is an estimate.
struct HeldGrasp {
  Eigen::Vector3d centre{Eigen::Vector3d::Zero()};      // on the axis (W)
  Eigen::Vector3d direction{Eigen::Vector3d::UnitX()};  // along it (unit)
  double radius{0};                                     // m
  /// the stretch of the member the jaws cover each side of the centre (m):
  /// certainly member
  double half_width{0.05};
  /// how far past the jaws the robot's own body may hide the member from the
  /// scan (m): the robot's pixels are masked out, so the member's points
  /// start only beyond its gripper and wrist
  double hidden{0.2};
};

/// A model with the held member in it (AddHeldMember).
struct HeldMemberResult {
  std::vector<models::Member> members;
  size_t held{0};                     // index of the held member in `members`
  bool added{false};                  // no modelled member lay on the held axis
  std::vector<std::string> replaced;  // modelled members it took the place of
  double offset_before{0};  // the grasp centre to the nearest modelled axis (m;
                            // infinity for a model without members)
};

/// Puts the member that `held` grasps into the model `members`: on the held
/// axis, with the held radius, spanning the jaws, the member's surface in
/// `cloud` (the cloud without planes) slid out from them as TEM's boxes do
/// (first across the stretch the robot hides, HeldGrasp::hidden), and every
/// modelled member on that axis whose span overlaps it or lies within
/// merge_gap of it; those members are replaced. A member is on the held axis
/// when both its ends lie within max(merge_distance, the sum of the radii) of
/// it: two distinct members cannot be closer. The held member keeps the id of
/// the longest member it replaces, or takes the first free "m<k>". Throws
/// std::invalid_argument for a non-finite grasp or a radius ≤ 0.
HeldMemberResult AddHeldMember(
    const PointCloud& cloud, const std::vector<models::Member>& members,
    const HeldGrasp& held, const TemOptions& options,
    const std::vector<Eigen::Vector3f>& normals = {});

/// Where a member ends inside one slid box (Eq. 3-4). `projections` are
/// the distances D_j ≥ 0 along the axis from the current end e of the
/// points in the box, in any order (sorted here); e itself is D_0 = 0.
struct GapEndpoint {
  double distance{0};           // the new end, metres past e
  bool reached_box_end{false};  // no gap found and points run to the end
  double g_max{0};              // the largest gap, metres
  double g_min{0};              // the smallest non-zero gap (0 if none)
};
/// Gaps G_j = D_j − D_{j−1}; the first j with G_j/G_min ≥ (G_max/G_min)·ε
/// (Eq. 4 with the gaps normalised by the smallest non-zero gap, so that
/// duplicate projections, G_min = 0, are harmless; it reads G_j ≥ ε·G_max)
/// and G_j ≥ min_gap puts the end at D_{j−1}. With `repeat`, the rule is
/// applied again to the projections before that end, with their own G_max,
/// until no gap qualifies (a sparse trail of other members' points before a
/// far object is then cut too). Without such a gap the end is the last
/// point, and `reached_box_end` says whether it lies within min_gap of
/// `box_length`, i.e. the member may go on in the next box.
GapEndpoint FindGapEndpoint(std::vector<double> projections, double epsilon,
                            double min_gap, double box_length,
                            bool repeat = true);

/// The projections `d` (any order) that fall in bins [k·bin, (k+1)·bin)
/// holding at least `min_count` of them, sorted.
std::vector<double> KeepDense(std::vector<double> d, double bin,
                              double min_count);

/// The paper's Euclidean criterion: p's and q's axes coincide when every
/// end of each lies within `distance` of the other's axis line.
bool AxesCoincide(const models::Member& p, const models::Member& q,
                  double distance);

/// TEM's merging rule for two members: their axes coincide (AxesCoincide), or
/// the shorter one's ends both lie within merge_distance of the longer one's
/// axis line; and their spans along it overlap or leave at most merge_gap.
bool PiecesOfOneMember(const models::Member& p, const models::Member& q,
                       const TemOptions& options);

/// Merges members whose axes coincide (TemOptions::merge_distance,
/// merge_gap) until no pair is left; the result spans the union of the
/// pieces on their length-weighted mean axis. Idempotent. `merged_from`
/// (optional) receives the input indices of each output member.
std::vector<models::Member> MergeMembers(
    const std::vector<models::Member>& members, const TemOptions& options,
    std::vector<std::vector<size_t>>* merged_from = nullptr);

/// The members that do not lie wholly within `reach` of one end of another
/// member (TemOptions::joint_reach), in their order; `kept` (optional)
/// receives their indices. Each member is tested against all the others,
/// so the order does not matter. reach 0 keeps every member.
std::vector<models::Member> DropJointPieces(
    const std::vector<models::Member>& members, double reach,
    std::vector<size_t>* kept = nullptr);

/// Whether `shorter` lies alongside `longer` (TemOptions::drop_doubled): at
/// least half of its length within longer's span, and its axis closer to
/// longer's axis line than the sum of their radii at both ends of that
/// stretch.
bool Doubles(const models::Member& shorter, const models::Member& longer);

/// `members` with each one cut where another member ends at its axis in
/// mid-span (TemOptions::split_distance), each part at least `min_part`
/// long; the parts keep their member's id and radius, in its place. `from`
/// (optional) receives each output member's input index. Each member is
/// tested against the others as given, so the order does not matter.
/// split_distance 0 cuts none.
std::vector<models::Member> SplitAtJoints(
    const std::vector<models::Member>& members, double split_distance,
    double min_part, std::vector<size_t>* from = nullptr);

/// Indices of the points inside the box [min, max] given in box frame B,
/// whose pose in W is X_WB (PCL CropBox).
std::vector<int> CropOrientedBox(const PointCloud& cloud,
                                 const Eigen::Isometry3d& X_WB,
                                 const Eigen::Vector3d& min,
                                 const Eigen::Vector3d& max);

/// Linkers inferred where modelled members meet: member ends of different
/// members closer than `join_distance` form one node, and each node of two or
/// more members becomes a spherical linker at the mean of those ends, with
/// `inflation` times the radius that reaches all of them (at least
/// `min_radius`): the ends lie on the linker's faces, its corners further. TEM
/// models members only; the nodes keep a planner's grasps and motions clear of
/// the junctions and make the model a physical truss (members meet at linkers,
/// models::ValidateTruss). Ends of members within `max_parallel_angle` of
/// parallel never join: those are pieces of one member cut by an occlusion.
/// Ids are "n0", "n1", ... in order of the first member end of each node.
std::vector<models::Linker> InferLinkers(
    const std::vector<models::Member>& members, double join_distance = 0.2,
    double min_radius = 0.03, double max_parallel_angle = 10 * M_PI / 180,
    double inflation = 1.5);

struct LinkerOptions {
  /// Grouping of member ends into nodes, as InferLinkers.
  double join_distance{0.2};                   // m
  double max_parallel_angle{10 * M_PI / 180};  // rad
  /// For a node whose linker is not seen: InferLinkers's sphere.
  double min_radius{0.03};  // m
  double inflation{1.5};
  /// The linker's points: within `search_radius` of the node's ends and
  /// farther than radius + `surface_tolerance` from every member's axis.
  double search_radius{0.15};       // m
  double surface_tolerance{0.015};  // m, ~3σ of Kinect noise at 3 m
  int min_points{15};
  /// The sphere holds this quantile of the points (the rest are noise and
  /// flying pixels), plus `margin`; at most `max_radius`.
  double quantile{0.95};
  double margin{0.01};     // m
  double max_radius{0.2};  // m

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// Linkers measured in the cloud: member ends grouped into nodes as by
/// InferLinkers (here a lone end is a node too: a truss member ends at a
/// linker; not one that faces a nearly parallel piece on its line, across
/// a gap that an occlusion left); a node with at least `min_points` points
/// around it that lie on no member becomes a sphere about those points and its
/// ends, large enough for the `quantile` of the points plus `margin` (the
/// linker's shape is not known, only where it has surface). A two-member node
/// without such points gets InferLinkers's sphere; a lone end without them,
/// nothing. Ids "n0", "n1", ... in order of the first member end of each node.
std::vector<models::Linker> ModelLinkers(
    const PointCloud& cloud, const std::vector<models::Member>& members,
    const LinkerOptions& options = {});

/// What UpdateLinkers did to the modelled linkers.
struct LinkerUpdate {
  std::vector<std::string> added;  // measured where no modelled linker was
  std::vector<std::string> grown;  // a measured sphere holding the modelled
};

/// The linkers at the ends of members `changed` (indices into `members`, as
/// a look refitted or added them) measured in `points` (ModelLinkers; the
/// points near those ends suffice) and merged into `*linkers` without ever
/// shrinking one: a measured sphere that overlaps no modelled linker is
/// added under the first free id "n<k>"; one that holds every modelled
/// linker it overlaps (their bounding spheres) replaces them under the
/// first one's id; otherwise the modelled linkers stay. A close look sees a
/// linker from one side, and a sphere about those points may lie inside
/// the real linker; a scan's larger one is the safer obstacle. Throws
/// std::invalid_argument for an index out of range.
LinkerUpdate UpdateLinkers(const PointCloud& points,
                           const std::vector<models::Member>& members,
                           const std::vector<size_t>& changed,
                           const LinkerOptions& options,
                           std::vector<models::Linker>* linkers);

/// Points of unequal precision: the scan's cloud (metres from the camera)
/// and a close look from the hand (centimetres), each with its axial σ (m).
struct WeightedPoints {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> sigma;  // one per point, > 0
};

/// What RefitMemberWeighted did.
struct WeightedRefit {
  bool accepted{false};
  std::string why;        // when not accepted
  models::Member member;  // the refitted member (the input when rejected)
  size_t points{0};       // surface points the last iteration used
  double axis_shift{0};   // the old axis at `at` to the new axis (m)
  double tilt{0};         // between the old and the new axis (rad)
};

/// Refits `member`'s axis and radius by weighted least squares to the points
/// within TemOptions::refit_band of its surface along its length (each
/// residual, the point's distance to the surface, weighted by 1/σ²): TEM's
/// refit, with points of unequal noise. Iterated refit_iterations times
/// (at least once) with the band halved each time. The ends are the old
/// ones projected onto the new axis. Rejected, the member unchanged, with
/// fewer than 20 surface points, a tilt beyond refit_max_tilt, or a move of
/// the axis at the point `at` (on the old axis) beyond refit_band. Uses
/// Eigen's Levenberg–Marquardt solver.
WeightedRefit RefitMemberWeighted(const models::Member& member,
                                  const WeightedPoints& points,
                                  const Eigen::Vector3d& at,
                                  const TemOptions& options);

/// Members that a close view shows and the model lacks: initial modelling
/// (ModelInitial with `options`) of the view's points that no modelled
/// member (within its radius + `margin` of its axis) or linker (grown by
/// `margin`) explains; of the members it finds, those that are no piece of a
/// modelled member (PiecesOfOneMember with `tem`). They take the first free
/// ids "m<k>" of the model. None when fewer than
/// options.min_cylinder_points points are unexplained.
std::vector<models::Member> FindUnmodelledMembers(
    const std::vector<Eigen::Vector3f>& view, const models::Truss& model,
    double margin, const InitialOptions& options, const TemOptions& tem);

/// The first id "m<k>" that no member of `members` has.
std::string FreeMemberId(const std::vector<models::Member>& members);

/// A right-handed frame M for a member: origin at a, z along a → b.
Eigen::Isometry3d MemberFrame(const models::Member& member);

}  // namespace climb::tem
