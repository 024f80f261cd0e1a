// The simulator's costs per view (sim/): building the paper's cuboid cell (its three board prints
// at 5 texels per mm) and ray casting one 1280x720 colour view (the geometry pass, and the
// supersampled radiance) and one depth view, at camera 0's pose of set 1. Single thread.
//   build/bin/rgbdcal_bench --benchmark_filter='BM_Sim' --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "rgbdcal/sim/renderer.h"
#include "rgbdcal/sim/scenario.h"

namespace rgbdcal::sim {
namespace {

ScenarioOptions CuboidOptions() {
  ScenarioOptions options;
  options.scenario = "paper-cuboid";
  options.sets = 1;
  return options;
}

const Scenario& Cuboid() {
  static const Scenario scenario = BuildScenario(CuboidOptions());
  return scenario;
}

void BM_SimBuildScenario(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(BuildScenario(CuboidOptions()));
}
BENCHMARK(BM_SimBuildScenario)->Unit(benchmark::kMillisecond);

void BM_SimRenderGeometryColor(benchmark::State& state) {
  const Scenario& scenario = Cuboid();
  for (auto _ : state) {
    benchmark::DoNotOptimize(RenderGeometry(scenario.scene, scenario.camera.color_intrinsics,
                                            scenario.views[0].scene_from_cam_true));
  }
}
BENCHMARK(BM_SimRenderGeometryColor)->Unit(benchmark::kMillisecond);

// As `simulate` renders: the camera's rays computed once for all views.
void BM_SimRenderGeometryColorSharedRays(benchmark::State& state) {
  const Scenario& scenario = Cuboid();
  const PixelRays rays(scenario.camera.color_intrinsics);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        RenderGeometry(scenario.scene, rays, scenario.views[0].scene_from_cam_true));
  }
}
BENCHMARK(BM_SimRenderGeometryColorSharedRays)->Unit(benchmark::kMillisecond);

void BM_SimRenderGeometryDepth(benchmark::State& state) {
  const Scenario& scenario = Cuboid();
  const Rigid3d base_from_depth =
      scenario.views[0].scene_from_cam_true * scenario.camera.color_from_depth;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        RenderGeometry(scenario.scene, scenario.camera.depth_intrinsics, base_from_depth));
  }
}
BENCHMARK(BM_SimRenderGeometryDepth)->Unit(benchmark::kMillisecond);

void BM_SimRenderRadiance(benchmark::State& state) {
  const Scenario& scenario = Cuboid();
  const Intrinsics& intrinsics = scenario.camera.color_intrinsics;
  const Rigid3d& base_from_cam = scenario.views[0].scene_from_cam_true;
  const GeometryBuffer geometry = RenderGeometry(scenario.scene, intrinsics, base_from_cam);
  for (auto _ : state) {
    benchmark::DoNotOptimize(RenderRadiance(scenario.scene, intrinsics, base_from_cam, geometry));
  }
}
BENCHMARK(BM_SimRenderRadiance)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rgbdcal::sim
