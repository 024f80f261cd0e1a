#include "rgbdcal/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "rgbdcal/target/board_pattern.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::sim {
namespace {

Eigen::Matrix3d Columns(const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                        const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m << x, y, z;
  return m;
}

// The D415 unit: factory-calibration-like values scaled to each stream's size (realsense.md F.2):
// the focal length with the width (a 4:3 size crops the 16:9 field of view), the principal point
// from the centre. The stereo matcher's noise is per pixel of the depth stream, so a smaller depth
// stream is noisier in millimetres, as on the unit.
SimCamera MakeCamera(int color_width, int color_height, int depth_width, int depth_height) {
  SimCamera camera;
  const double depth_scale = depth_width / 1280.0;
  Intrinsics& depth = camera.depth_intrinsics;
  depth.width = depth_width;
  depth.height = depth_height;
  depth.fx = depth.fy = 941.72 * depth_scale;
  depth.cx = (depth_width - 1) / 2.0 + 2.31 * depth_scale;
  depth.cy = (depth_height - 1) / 2.0 - 1.64 * depth_scale;
  depth.model = DistortionModel::kBrownConrady;
  const double color_scale = color_width / 1280.0;
  Intrinsics& color = camera.color_intrinsics;
  color.width = color_width;
  color.height = color_height;
  color.fx = 921.37 * color_scale;
  color.fy = 920.18 * color_scale;
  color.cx = (color_width - 1) / 2.0 + 3.18 * color_scale;
  color.cy = (color_height - 1) / 2.0 + 1.27 * color_scale;
  color.model = DistortionModel::kInverseBrownConrady;
  camera.color_from_depth = Rigid3d::FromTranslationEulerXyzDeg(
      Eigen::Vector3d(0.014862, 0.000091, 0.000244), 0.117, -0.206, 0.071);
  return camera;
}

// Adds a board's plate: the printed side faces -z of the board frame (board.h: z points into the
// board). Surface frame: s = x_board + margin, t = height + margin - y_board, normal = -z_board.
void AddPlate(Scene* scene, const BoardSpec& board, const Rigid3d& base_from_board,
              const std::shared_ptr<const Texture>& texture) {
  const double m = board.margin;
  Rectangle plate;
  plate.name = "board:" + board.name;
  plate.base_from_surface =
      base_from_board * Rigid3d(Eigen::Matrix3d(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())),
                                Eigen::Vector3d(-m, board.height() + m, 0));
  plate.width_m = board.width() + 2 * m;
  plate.height_m = board.height() + 2 * m;
  plate.kind = SurfaceKind::kBoard;
  plate.texture = texture;
  scene->rectangles.push_back(plate);
}

// The print of a board, shared by identical boards. 5 texels per mm (an image pixel at 1 m is about
// 1 mm, and the renderer takes 16 samples per pixel), each averaging 2x2 pattern samples.
std::shared_ptr<const Texture> BoardPrint(const BoardSpec& board) {
  constexpr double kPixelsPerMetre = 5000;
  const BoardTexture print = BoardPattern(board).RenderTexture(kPixelsPerMetre, 2);
  auto texture = std::make_shared<Texture>();
  texture->image = print.image;
  // Texel column = p * (x + m) = p * s; row = p * (y + m) = p * (height + 2m - t)
  // (board_pattern.h).
  const double p = print.pixels_per_metre;
  texture->texel_from_st << p, 0, 0, 0, -p, p * board.plate_height();
  return texture;
}

// Box of the rig's body behind its boards: the bounding box of the plates in the rig frame, pulled
// in so the plates stay in front of it. A single board gets its 3.5 mm plate behind the print.
void AddRigBody(Scene* scene, const RigSpec& rig, const Rigid3d& base_from_rig) {
  const Eigen::Vector3f aluminium(0.55f, 0.56f, 0.58f);
  if (rig.boards.size() == 1) {
    const BoardSpec& board = rig.boards[0];
    const Eigen::Vector3d low(-board.margin, -board.margin, 0.0005);
    const Eigen::Vector3d size(board.plate_width(), board.plate_height(), 0.0035);
    scene->AddBox(
        "rig-body",
        base_from_rig * board.rig_from_board * Rigid3d(Eigen::Quaterniond::Identity(), low), size,
        aluminium, SurfaceKind::kRigBody, 101);
    return;
  }
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  for (const BoardSpec& board : rig.boards) {
    for (double x : {-board.margin, board.width() + board.margin}) {
      for (double y : {-board.margin, board.height() + board.margin}) {
        const Eigen::Vector3d corner = board.rig_from_board * Eigen::Vector3d(x, y, 0);
        low = low.cwiseMin(corner);
        high = high.cwiseMax(corner);
      }
    }
  }
  // 8 mm: plates may overhang each other's planes (the paper's front plate rises 3 mm above the top
  // plate) and the build error moves each face by a millimetre or two; a box only 3 mm in covered
  // the top plate for some seeds.
  const Eigen::Vector3d extent = high - low;
  const Eigen::Vector3d inset = (0.3 * extent).cwiseMin(Eigen::Vector3d::Constant(0.008));
  scene->AddBox("rig-body", base_from_rig * Rigid3d(Eigen::Quaterniond::Identity(), low + inset),
                extent - 2 * inset, aluminium, SurfaceKind::kRigBody, 101);
}

// Floor, walls and the carcass-handling unit's frame around the rig (so clouds look like a cell and
// ICP has the surfaces it would have). The rig's stand rises from the floor at `stand_in_base`
// (x, y) to its top (z).
void AddCell(Scene* scene, const Eigen::Vector3d& stand_in_base) {
  const Eigen::Vector3d& rig_bottom_in_base = stand_in_base;
  Rectangle floor;
  floor.name = "floor";
  floor.base_from_surface = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-2.0, -4.0, 0));
  floor.width_m = 7.0;
  floor.height_m = 8.0;
  floor.albedo_rgb = Eigen::Vector3f(0.42f, 0.42f, 0.40f);
  floor.pattern_scale_m = 0.2;
  floor.pattern_seed = 11;
  scene->rectangles.push_back(floor);
  auto wall = [&](const std::string& name, const Rigid3d& pose, double width, double height,
                  const Eigen::Vector3f& albedo, uint32_t seed) {
    Rectangle rectangle;
    rectangle.name = name;
    rectangle.base_from_surface = pose;
    rectangle.width_m = width;
    rectangle.height_m = height;
    rectangle.albedo_rgb = albedo;
    rectangle.pattern_scale_m = 0.3;
    rectangle.pattern_seed = seed;
    scene->rectangles.push_back(rectangle);
  };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  // Far wall at x = 5 facing -x; side walls at y = +-4 facing inwards; a wall behind the robot.
  // Each frame is (s axis, t axis = up, normal = s x t).
  wall("wall-far", Rigid3d(Columns(-Y, Z, -X), Eigen::Vector3d(5.0, 4.0, 0)), 8, 3.5,
       Eigen::Vector3f(0.70f, 0.68f, 0.62f), 21);
  wall("wall-left", Rigid3d(Columns(-X, Z, Y), Eigen::Vector3d(5.0, -4.0, 0)), 7, 3.5,
       Eigen::Vector3f(0.62f, 0.66f, 0.70f), 22);
  wall("wall-right", Rigid3d(Columns(X, Z, -Y), Eigen::Vector3d(-2.0, 4.0, 0)), 7, 3.5,
       Eigen::Vector3f(0.66f, 0.64f, 0.70f), 23);
  wall("wall-back", Rigid3d(Columns(Y, Z, X), Eigen::Vector3d(-2.0, -4.0, 0)), 8, 3.5,
       Eigen::Vector3f(0.60f, 0.60f, 0.60f), 24);
  // The stand under the rig, and the CHU's frame: two posts and a beam beyond the rig.
  const Eigen::Vector3d stand(rig_bottom_in_base.x() - 0.03, rig_bottom_in_base.y() - 0.03, 0);
  scene->AddBox("stand", Rigid3d(Eigen::Quaterniond::Identity(), stand),
                Eigen::Vector3d(0.06, 0.06, std::max(0.05, rig_bottom_in_base.z() - 0.004)),
                Eigen::Vector3f(0.35f, 0.36f, 0.40f), SurfaceKind::kBackground, 31);
  const double frame_x = rig_bottom_in_base.x() + 0.9;
  for (double y : {-0.9, 0.9}) {
    scene->AddBox("chu-post",
                  Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(frame_x, y - 0.05, 0)),
                  Eigen::Vector3d(0.1, 0.1, 2.4), Eigen::Vector3f(0.75f, 0.75f, 0.78f),
                  SurfaceKind::kBackground, 40 + static_cast<uint32_t>(y > 0));
  }
  scene->AddBox("chu-beam",
                Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(frame_x, -0.95, 2.3)),
                Eigen::Vector3d(0.1, 1.9, 0.12), Eigen::Vector3f(0.75f, 0.75f, 0.78f),
                SurfaceKind::kBackground, 45);
}

// A camera about `distance` from the face centre, its direction from the centre tilted from the
// face's outward normal by `lateral_deg` towards `lateral` and `elevation_deg` towards the
// in-plane axis perpendicular to it (closest to base +z); looking at the centre.
Rigid3d FaceCamera(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                   const Eigen::Vector3d& lateral_hint, double lateral_deg, double elevation_deg,
                   double distance) {
  Eigen::Vector3d lateral = lateral_hint - lateral_hint.dot(normal) * normal;
  lateral.normalize();
  Eigen::Vector3d elevation = normal.cross(lateral);
  if (elevation.z() < 0) elevation = -elevation;
  const Eigen::Vector3d direction = (normal + std::tan(DegToRad(lateral_deg)) * lateral +
                                     std::tan(DegToRad(elevation_deg)) * elevation)
                                        .normalized();
  // Up hint: base +z, unless the camera looks (nearly) straight down, then +x.
  const Eigen::Vector3d up =
      std::abs(direction.z()) > 0.95 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  return LookAt(centre + distance * direction, centre, up);
}

struct FaceShot {
  int board;
  double lateral_deg;  // towards base +x ("Front") when positive
  double elevation_deg;
  double distance_m;
};

RigSpec PerturbRig(const RigSpec& nominal, const ScenarioOptions& options, std::mt19937_64& rng) {
  RigSpec built = nominal;
  // The first board defines the rig frame; the others are glued on by hand.
  const Rigid3d& rig_from_first = nominal.boards.front().rig_from_board;
  for (size_t i = 1; i < built.boards.size(); ++i) {
    Rigid3d error = RandomPerturbation(options.rig_build_sigma_m, options.rig_build_sigma_deg, rng);
    // A print glued onto the back of the first (the double-sided board) lies flat on it, the
    // backing's thickness away: it can be shifted and turned in its plane, not tilted into or
    // lifted off the other print (a free error let the plates cross and one hide the other).
    const Rigid3d first_from_board = rig_from_first.Inverse() * nominal.boards[i].rig_from_board;
    const bool back_to_back = std::abs(first_from_board.translation.z()) < 0.005 &&
                              (first_from_board.rotation * Eigen::Vector3d::UnitZ()).z() < -0.999;
    if (back_to_back) {
      const Eigen::AngleAxisd turn(error.rotation);
      const double about_normal = (turn.angle() * turn.axis()).z();
      error = Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(about_normal, Eigen::Vector3d::UnitZ())),
                      Eigen::Vector3d(error.translation.x(), error.translation.y(), 0));
    }
    built.boards[i].rig_from_board = built.boards[i].rig_from_board * error;
  }
  return built;
}

Eigen::Vector3d FaceCentre(const BoardSpec& board, const Rigid3d& base_from_board) {
  return base_from_board * Eigen::Vector3d(board.width() / 2, board.height() / 2, 0);
}
Eigen::Vector3d FaceNormal(const Rigid3d& base_from_board) {
  return base_from_board.rotation * -Eigen::Vector3d::UnitZ();
}

// The camera a shot places at its face of `rig`, the rig standing at base_from_rig.
Rigid3d ShotCamera(const RigSpec& rig, const Rigid3d& base_from_rig, const FaceShot& shot) {
  const BoardSpec& board = rig.boards[static_cast<size_t>(shot.board)];
  const Rigid3d base_from_board = base_from_rig * board.rig_from_board;
  return FaceCamera(FaceCentre(board, base_from_board), FaceNormal(base_from_board),
                    Eigen::Vector3d::UnitX(), shot.lateral_deg, shot.elevation_deg,
                    shot.distance_m);
}

}  // namespace

Rigid3d PaperTcpFromCam() {
  return Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(-0.050, -0.04418, 0.078), 90.918,
                                             1.1774, 0.4859);
}

bool SimLens::HasDistortion() const {
  return std::any_of(coeffs.begin(), coeffs.end(), [](double c) { return c != 0; });
}

void SimLens::Check(const std::string& flag, const Intrinsics& camera) const {
  const bool rational = model == DistortionModel::kRationalPolynomial;
  const double largest = rational ? 10 : 1;
  for (size_t i = 0; i < coeffs.size(); ++i) {
    if (!(std::abs(coeffs[i]) <= largest)) {
      throw InputError(flag + " coefficients must be finite and within [-" +
                       std::to_string(static_cast<int>(largest)) + ", " +
                       std::to_string(static_cast<int>(largest)) + "]");
    }
    if (i >= 5 && !rational && coeffs[i] != 0) {
      throw InputError(flag + " K4,K5,K6 need " + flag + "-model rational_polynomial");
    }
  }
  if (rational) {
    Intrinsics lens = camera;
    lens.model = model;
    lens.coeffs = coeffs;
    std::string why;
    if (!lens.IsValid(&why)) throw InputError(flag + ": " + why);
  }
}

void ScenarioOptions::Check() const {
  if (scenario != "paper-cuboid" && scenario != "paper-double-sided" && scenario != "handeye") {
    throw InputError("unknown scenario '" + scenario +
                     "' (paper-cuboid, paper-double-sided or handeye)");
  }
  if (configuration != "eye_in_hand" && configuration != "eye_to_hand") {
    throw InputError("--configuration must be eye_in_hand or eye_to_hand");
  }
  if (cell != "per-rig" && cell != "shared") {
    throw InputError("--cell must be per-rig or shared, not '" + cell + "'");
  }
  if (!(rig_move_deg >= 0 && rig_move_deg <= 30 && rig_move_m >= 0 && rig_move_m <= 0.2)) {
    throw InputError("--rig-move-deg must be within 0-30 and --rig-move-mm within 0-200");
  }
  if (fixed_cameras && scenario == "handeye") {
    throw InputError("--fixed-cameras applies to the paper scenarios (a hand-eye needs a robot)");
  }
  if (configuration == "eye_to_hand" && scenario != "handeye") {
    throw InputError("--configuration eye_to_hand applies to the handeye scenario only");
  }
  if (sets < 1 || sets > 1000) throw InputError("--sets must be between 1 and 1000");
  if (handeye_poses < 3 || handeye_poses > 500) {
    throw InputError("hand-eye poses must be between 3 and 500");
  }
  if (width < 160 || height < 120 || width > 4096 || height > 4096) {
    throw InputError("--size must be between 160x120 and 4096x4096");
  }
  if (depth_width < 0 || depth_height < 0 || (depth_width > 0) != (depth_height > 0) ||
      (depth_width > 0 &&
       (depth_width < 160 || depth_height < 120 || depth_width > 4096 || depth_height > 4096))) {
    throw InputError("--depth-size must be between 160x120 and 4096x4096");
  }
  if (color_lens.model != DistortionModel::kInverseBrownConrady &&
      color_lens.model != DistortionModel::kBrownConrady &&
      color_lens.model != DistortionModel::kRationalPolynomial) {
    throw InputError(
        "--color-lens-model must be inverse_brown_conrady, brown_conrady or rational_polynomial");
  }
  if (depth_lens.model != DistortionModel::kBrownConrady &&
      depth_lens.model != DistortionModel::kRationalPolynomial) {
    throw InputError("--depth-lens-model must be brown_conrady or rational_polynomial");
  }
  const SimCamera camera = MakeCamera(width, height, DepthWidth(), DepthHeight());
  color_lens.Check("--color-lens", camera.color_intrinsics);
  depth_lens.Check("--depth-lens", camera.depth_intrinsics);
  if (calibration_streams != "both" && calibration_streams != "color" &&
      calibration_streams != "depth") {
    throw InputError("--calibration-streams must be both, color or depth, not '" +
                     calibration_streams + "'");
  }
  // Written as !(x >= 0 && ...) so that NaN is rejected too; 1 (100 %) bounds the depth bias,
  // 100 px the principal point's error.
  if (!robot.Check() || !PlausibleSigmaM(rig_build_sigma_m) ||
      !PlausibleSigmaDeg(rig_build_sigma_deg) || !PlausibleSigmaM(handeye_error_sigma_m) ||
      !PlausibleSigmaDeg(handeye_error_sigma_deg) ||
      !(depth_scale_bias_sigma >= 0 && depth_scale_bias_sigma < 1) ||
      !(calibration_focal_sigma >= 0 && calibration_focal_sigma < 0.1) ||
      !(calibration_center_sigma_px >= 0 && calibration_center_sigma_px <= 100) ||
      !PlausibleSigmaM(calibration_extrinsics_sigma_m) ||
      !PlausibleSigmaDeg(calibration_extrinsics_sigma_deg)) {
    throw InputError(
        "simulation error sigmas must be >= 0 and at most 100 mm, 10 deg or 100 px (the depth "
        "bias below 1)");
  }
}

Scenario BuildScenario(const ScenarioOptions& options) {
  options.Check();
  // One stream of randomness for the scenario's fixed parts; rendering seeds per view separately.
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + 17);
  Scenario scenario;
  scenario.name = options.scenario;
  scenario.camera =
      MakeCamera(options.width, options.height, options.DepthWidth(), options.DepthHeight());
  scenario.camera.depth_scale_bias =
      std::normal_distribution<double>(0.0, options.depth_scale_bias_sigma)(rng);
  // The true lenses (MakeCamera's models when none is set). An unstated lens is recorded as a
  // D415 states its streams': MakeCamera's models with zero coefficients.
  const DistortionModel d415_color_model = scenario.camera.color_intrinsics.model;
  const DistortionModel d415_depth_model = scenario.camera.depth_intrinsics.model;
  for (const auto& [lens, intrinsics] :
       {std::pair{&options.color_lens, &scenario.camera.color_intrinsics},
        std::pair{&options.depth_lens, &scenario.camera.depth_intrinsics}}) {
    if (!lens->HasDistortion()) continue;
    intrinsics->model = lens->model;
    intrinsics->coeffs = lens->coeffs;
  }
  // A unit's factory calibration: the true geometry off by the calibration sigmas.
  const auto draw_calibration = [&](std::mt19937_64& calibration_rng) {
    SimCalibration drawn;
    std::normal_distribution<double> normal(0.0, 1.0);
    auto perturb = [&](const Intrinsics& exact) {
      const double scale = exact.width / 1280.0;  // the sigma is in pixels at 1280 px width
      Intrinsics recorded = exact;
      recorded.fx *= 1 + options.calibration_focal_sigma * normal(calibration_rng);
      recorded.fy *= 1 + options.calibration_focal_sigma * normal(calibration_rng);
      recorded.cx += options.calibration_center_sigma_px * scale * normal(calibration_rng);
      recorded.cy += options.calibration_center_sigma_px * scale * normal(calibration_rng);
      return recorded;
    };
    const Intrinsics depth = perturb(scenario.camera.depth_intrinsics);
    const Intrinsics color = perturb(scenario.camera.color_intrinsics);
    const std::string& streams = options.calibration_streams;
    drawn.depth_intrinsics = streams == "color" ? scenario.camera.depth_intrinsics : depth;
    drawn.color_intrinsics = streams == "depth" ? scenario.camera.color_intrinsics : color;
    if (!options.color_lens.recorded) {
      drawn.color_intrinsics.model = d415_color_model;
      drawn.color_intrinsics.coeffs = {};
    }
    if (!options.depth_lens.recorded) {
      drawn.depth_intrinsics.model = d415_depth_model;
      drawn.depth_intrinsics.coeffs = {};
    }
    drawn.color_from_depth =
        scenario.camera.color_from_depth *
        RandomPerturbation(options.calibration_extrinsics_sigma_m,
                           options.calibration_extrinsics_sigma_deg, calibration_rng);
    return drawn;
  };
  {
    // A stream of its own, so the other draws of a seed stay what they were without it.
    std::mt19937_64 calibration_rng(options.seed * 0x9E3779B97F4A7C15ull + 29);
    scenario.calibration = draw_calibration(calibration_rng);
  }
  scenario.tcp_from_cam_true = PaperTcpFromCam();
  scenario.tcp_from_cam_estimate =
      scenario.tcp_from_cam_true *
      RandomPerturbation(options.handeye_error_sigma_m, options.handeye_error_sigma_deg, rng);

  std::vector<FaceShot> shots;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  const bool shared_cell = options.cell == "shared";
  // The cuboid's CAD faces, and the camera positions taught to look at them.
  const RigSpec cuboid = PaperCuboidRig();
  // Front face looking to -y (the robot's left), upright; a few degrees of yaw, as a real cell.
  const Rigid3d base_from_cuboid =
      Rigid3d(Eigen::Matrix3d(Eigen::AngleAxisd(DegToRad(3.0), Z)) * Columns(X, -Z, Y),
              Eigen::Vector3d(1.30, -0.14, 1.05));
  std::vector<FaceShot> cuboid_shots;
  // Paper's camera order: 0 Left/Front, 1 Left/Back, 2 Up/Back, 3 Up/Front, 4 Right/Front,
  // 5 Right/Back; boards 0 front, 1 top, 2 back. In the shared cell the upper camera 2 and the
  // right cameras sit on the other side of their faces' normals (towards the left, and below),
  // so that one tilted plane can face all six.
  // (Element-wise: GCC 12 warns falsely, -Wnonnull, on assigning an initializer list here.)
  for (const FaceShot& shot :
       {FaceShot{0, 22, 12, 1.00}, FaceShot{0, -20, 8, 0.97},
        FaceShot{1, -18, shared_cell ? -10.0 : 10.0, 1.02}, FaceShot{1, 24, -8, 0.98},
        FaceShot{2, 21, shared_cell ? -14.0 : 14.0, 1.03},
        FaceShot{2, -23, shared_cell ? -6.0 : 6.0, 0.99}}) {
    cuboid_shots.push_back(shot);
  }
  // Taught poses fixed here (the shared cell's); otherwise from the shots on this rig's faces.
  std::vector<Rigid3d> taught;
  if (options.scenario == "paper-cuboid") {
    scenario.prefix = "cuboid";
    scenario.rig_nominal = cuboid;
    scenario.base_from_rig = base_from_cuboid;
    shots = cuboid_shots;
  } else if (options.scenario == "paper-double-sided" && shared_cell) {
    scenario.prefix = "double";
    scenario.rig_nominal = PaperDoubleSidedRig();
    // The robot visits the cuboid's positions; the pair stands where the cuboid stood (its centre
    // at the cuboid's), the front side tilted 45 deg up towards the left, between the left and the
    // upper cameras; the back side faces down to the right.
    const double beta = DegToRad(45);
    const Eigen::Vector3d z_board(0, std::cos(beta), -std::sin(beta));  // into the front print
    const Eigen::Matrix3d rotation = Columns(X, z_board.cross(X), z_board);
    const BoardSpec& board = scenario.rig_nominal.boards[0];
    const Eigen::Vector3d cuboid_centre =
        0.5 * (FaceCentre(cuboid.boards[0], base_from_cuboid * cuboid.boards[0].rig_from_board) +
               FaceCentre(cuboid.boards[2], base_from_cuboid * cuboid.boards[2].rig_from_board));
    scenario.base_from_rig =
        Rigid3d(rotation, cuboid_centre -
                              rotation * Eigen::Vector3d(board.width() / 2, board.height() / 2, 0));
    for (size_t i = 0; i < cuboid_shots.size(); ++i) {
      taught.push_back(ShotCamera(cuboid, base_from_cuboid, cuboid_shots[i]));
      shots.push_back(FaceShot{i < 4 ? 0 : 1, 0, 0, 0});  // the side each one sees
    }
  } else if (options.scenario == "paper-double-sided") {
    scenario.prefix = "double";
    scenario.rig_nominal = PaperDoubleSidedRig();
    // Front side tilted 35 deg up towards the left: visible normal (0, -cos 35, sin 35).
    const double beta = DegToRad(35);
    const Eigen::Vector3d z_board(0, std::cos(beta), -std::sin(beta));  // into the front print
    const Eigen::Vector3d x_board = X;
    const Eigen::Vector3d y_board = z_board.cross(x_board);
    scenario.base_from_rig =
        Rigid3d(Columns(x_board, y_board, z_board), Eigen::Vector3d(1.30, -0.02, 1.10));
    // 0, 1 from the left; 2, 3 from above; 4, 5 from the right, onto the back side.
    // The back side faces down to the right, so its cameras look up at it from nearly the board's
    // height (up to 35 deg off its normal, as in the paper's Fig. 11).
    for (const FaceShot& shot :
         {FaceShot{0, 22, -14, 1.00}, FaceShot{0, -20, -10, 0.97}, FaceShot{0, -16, 24, 1.02},
          FaceShot{0, 18, 27, 0.98}, FaceShot{1, 14, 30, 1.03}, FaceShot{1, -15, 28, 0.99}}) {
      shots.push_back(shot);
    }
  } else {
    scenario.prefix = "handeye";
    scenario.rig_nominal = HandEyeBoardRig();
    // Board upright facing the robot (-x), its x along -y.
    scenario.base_from_rig = Rigid3d(Columns(-Y, -Z, X), Eigen::Vector3d(1.25, 0.14, 1.15));
  }
  scenario.rig_true = PerturbRig(scenario.rig_nominal, options, rng);
  const RigSpec& rig = scenario.rig_true;

  // Boards (as built), the rig body, the cell.
  std::map<std::string, std::shared_ptr<const Texture>> prints;
  double rig_bottom = INFINITY;
  Eigen::Vector3d rig_centre = Eigen::Vector3d::Zero();
  for (const BoardSpec& board : rig.boards) {
    const std::string key =
        board.dictionary + std::to_string(board.first_marker_id) + "/" +
        std::to_string(board.squares_x) + "x" + std::to_string(board.squares_y) + "/" +
        std::to_string(board.square_length) + "/" + std::to_string(board.marker_length) + "/" +
        std::to_string(board.margin);
    if (!prints.count(key)) prints[key] = BoardPrint(board);
    const Rigid3d base_from_board = scenario.base_from_rig * board.rig_from_board;
    AddPlate(&scenario.scene, board, base_from_board, prints[key]);
    for (double x : {-board.margin, board.width() + board.margin}) {
      for (double y : {-board.margin, board.height() + board.margin}) {
        rig_bottom = std::min(rig_bottom, (base_from_board * Eigen::Vector3d(x, y, 0)).z());
      }
    }
    rig_centre += FaceCentre(board, base_from_board) / static_cast<double>(rig.boards.size());
  }
  AddRigBody(&scenario.scene, rig, scenario.base_from_rig);
  // The stand meets the rig from below; under the double-sided board it sits towards the front
  // side, out of the sight lines of the cameras that look at the back from the right.
  const double stand_offset_y = options.scenario == "paper-double-sided" ? -0.12 : 0.0;
  AddCell(&scenario.scene,
          Eigen::Vector3d(rig_centre.x(), rig_centre.y() + stand_offset_y, rig_bottom));

  // Taught camera poses (nominal geometry: the robot was taught to look at the CAD faces).
  std::vector<Rigid3d> base_from_cam_nominal;
  std::vector<int> boards;
  if (options.scenario == "handeye") {
    const BoardSpec& board = scenario.rig_nominal.boards[0];
    const Rigid3d base_from_board = scenario.base_from_rig * board.rig_from_board;
    const Eigen::Vector3d centre = FaceCentre(board, base_from_board);
    const Eigen::Vector3d normal = FaceNormal(base_from_board);
    std::uniform_real_distribution<double> uniform(0, 1);
    Intrinsics color = scenario.camera.color_intrinsics;
    for (int attempt = 0;
         attempt < 200000 && static_cast<int>(base_from_cam_nominal.size()) < options.handeye_poses;
         ++attempt) {
      const double off_normal = DegToRad(8 + 32 * uniform(rng));
      const double azimuth = 2 * kPi * uniform(rng);
      const double distance = 0.55 + 0.35 * uniform(rng);
      const Eigen::Vector3d a = normal.unitOrthogonal(), b = normal.cross(a);
      const Eigen::Vector3d direction =
          std::cos(off_normal) * normal +
          std::sin(off_normal) * (std::cos(azimuth) * a + std::sin(azimuth) * b);
      // Drawn one per statement (b's first, as GCC evaluated the sum): the order of the operands'
      // evaluation is unspecified, and the seed must give the same poses whatever the compiler.
      const double along_b = 0.03 * (2 * uniform(rng) - 1);
      const double along_a = 0.03 * (2 * uniform(rng) - 1);
      const Eigen::Vector3d aim = centre + along_a * a + along_b * b;
      const double roll = DegToRad(-70 + 140 * uniform(rng));
      const Rigid3d pose =
          LookAt(centre + distance * direction, aim) *
          Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(roll, Z)), Eigen::Vector3d::Zero());
      // The whole plate must be in the image, 20 px from its edges.
      bool inside = true;
      for (double x : {-board.margin, board.width() + board.margin}) {
        for (double y : {-board.margin, board.height() + board.margin}) {
          const Eigen::Vector3d corner =
              pose.Inverse() * (base_from_board * Eigen::Vector3d(x, y, 0));
          const Eigen::Vector2d pixel = color.Project(corner);
          inside = inside && corner.z() > 0 && pixel.x() > 20 && pixel.y() > 20 &&
                   pixel.x() < color.width - 21 && pixel.y() < color.height - 21;
        }
      }
      if (!inside) continue;
      bool spread = true;
      for (const Rigid3d& other : base_from_cam_nominal) {
        spread = spread && RotationDistanceRad(other, pose) >= DegToRad(20);
      }
      if (!spread) continue;
      base_from_cam_nominal.push_back(pose);
      boards.push_back(0);
    }
    if (static_cast<int>(base_from_cam_nominal.size()) < options.handeye_poses) {
      throw InputError("could not place " + std::to_string(options.handeye_poses) +
                       " hand-eye poses at least 20 deg apart; ask for fewer");
    }
  } else {
    for (size_t i = 0; i < shots.size(); ++i) {
      base_from_cam_nominal.push_back(
          taught.empty() ? ShotCamera(scenario.rig_nominal, scenario.base_from_rig, shots[i])
                         : taught[i]);
      boards.push_back(shots[i].board);
    }
  }
  std::vector<Rigid3d> base_from_tcp_nominal;
  // Eye-to-hand: the scene holds the board still and the poses above place the camera relative to
  // it; physically the camera stands still at base_from_cam_fixed and the flange carries the
  // board (tcp_from_board), so base_from_tcp = base_from_cam * cam_from_board * board_from_tcp.
  scenario.eye_to_hand = options.configuration == "eye_to_hand";
  const Rigid3d scene_from_board =
      scenario.base_from_rig * scenario.rig_nominal.boards[0].rig_from_board;
  if (scenario.eye_to_hand) {
    scenario.base_from_cam_fixed =
        LookAt(Eigen::Vector3d(0.35, -0.85, 1.45), Eigen::Vector3d(0.95, 0.0, 0.95));
    // The board 0.12 m in front of the flange, centred, its print facing away from the flange.
    const BoardSpec& board = scenario.rig_nominal.boards[0];
    scenario.tcp_from_board_true =
        Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, X)),
                Eigen::Vector3d(-board.width() / 2, board.height() / 2, 0.12));
  }
  for (const Rigid3d& base_from_cam : base_from_cam_nominal) {
    if (scenario.eye_to_hand) {
      const Rigid3d cam_from_board = base_from_cam.Inverse() * scene_from_board;
      base_from_tcp_nominal.push_back(scenario.base_from_cam_fixed * cam_from_board *
                                      scenario.tcp_from_board_true.Inverse());
    } else {
      base_from_tcp_nominal.push_back(base_from_cam * scenario.tcp_from_cam_true.Inverse());
    }
  }

  // Visits: every set re-visits every taught pose; the hand-eye sequence visits each pose once.
  const int sets = options.scenario == "handeye" ? 1 : options.sets;
  RobotErrorOptions robot = options.robot;
  if (options.fixed_cameras) {
    // Mounted once: the pose error of each stays, none is added per set.
    robot.repeatability_sigma_m = 0;
    robot.repeatability_sigma_deg = 0;
  }
  const auto visits = SimulateVisits(base_from_tcp_nominal, sets, robot, rng);
  // Fixed cameras: the rig moved between sets, seen as every camera moved by the inverse (a stream
  // of its own, so that the rest is drawn as in the robot's cell).
  std::vector<Rigid3d> base_from_moved_base(static_cast<size_t>(sets));
  if (options.fixed_cameras) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const BoardSpec& board : scenario.rig_nominal.boards) {
      centre += scenario.base_from_rig * board.rig_from_board *
                Eigen::Vector3d(board.width() / 2, board.height() / 2, 0);
    }
    centre /= static_cast<double>(scenario.rig_nominal.boards.size());
    std::mt19937_64 move_rng(options.seed * 1000003 + 7);
    std::mt19937_64 unit_rng(options.seed * 1000033 + 11);
    std::mt19937_64 unit_calibration_rng(options.seed * 1000037 + 13);
    for (size_t pose = 1; pose < base_from_tcp_nominal.size(); ++pose) {
      scenario.depth_scale_bias_of_camera[static_cast<int>(pose)] =
          std::normal_distribution<double>(0.0, options.depth_scale_bias_sigma)(unit_rng);
      scenario.calibration_of_camera[static_cast<int>(pose)] =
          draw_calibration(unit_calibration_rng);
    }
    std::uniform_real_distribution<double> unit(-1, 1);
    for (int set = 1; set < sets; ++set) {
      // One draw per statement (the order of a product's or a constructor's operands is
      // unspecified: the moves must not depend on the compiler).
      double draws[6];
      for (double& draw : draws) draw = unit(move_rng);
      const double deg = options.rig_move_deg, m = options.rig_move_m;
      const Eigen::Matrix3d turn = (Eigen::AngleAxisd(DegToRad(deg * draws[0]), Z) *
                                    Eigen::AngleAxisd(DegToRad(deg / 3 * draws[1]), X) *
                                    Eigen::AngleAxisd(DegToRad(deg / 3 * draws[2]), Y))
                                       .toRotationMatrix();
      const Eigen::Vector3d shift(m * draws[3], m * draws[4], m / 3 * draws[5]);
      // x -> turn (x - centre) + centre + shift: the rig's move in the base frame.
      const Rigid3d rig_move(Eigen::Quaterniond(turn), centre + shift - turn * centre);
      base_from_moved_base[static_cast<size_t>(set)] = rig_move.Inverse();
    }
  }
  for (int set = 0; set < sets; ++set) {
    for (size_t pose = 0; pose < base_from_tcp_nominal.size(); ++pose) {
      ScenarioView view;
      // Hand-eye files are <prefix>_0_<k>: one camera position, one take per pose.
      view.camera = options.scenario == "handeye" ? 0 : static_cast<int>(pose);
      view.take = options.scenario == "handeye" ? static_cast<int>(pose) + 1 : set + 1;
      view.board = boards[pose];
      view.base_from_tcp_true = visits[static_cast<size_t>(set)][pose];
      view.base_from_tcp_reported = base_from_tcp_nominal[pose];
      if (scenario.eye_to_hand) {
        view.base_from_cam_true = scenario.base_from_cam_fixed;
        const Rigid3d cam_from_board = scenario.base_from_cam_fixed.Inverse() *
                                       view.base_from_tcp_true * scenario.tcp_from_board_true;
        view.scene_from_cam_true = scene_from_board * cam_from_board.Inverse();
      } else {
        view.base_from_cam_true = base_from_moved_base[static_cast<size_t>(set)] *
                                  view.base_from_tcp_true * scenario.tcp_from_cam_true;
        view.scene_from_cam_true = view.base_from_cam_true;
      }
      scenario.views.push_back(view);
    }
  }
  return scenario;
}

}  // namespace rgbdcal::sim
