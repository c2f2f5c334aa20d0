// The whole ProgD model on a batch of synthetic INTERACTION-style scenes (intersection map, 10 + 30 steps):
// inference (no gradient recording) and one training step's forward + backward, for the `small` and the paper's
// `interaction` presets, single thread. Counter scenes/s; the paper reports 0.032 s per INTERACTION test scene
// on a GPU. Run: ./dev build && ./build/bench/bench_progd --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <memory>

#include "dyngraph/forecast/synthetic.hpp"
#include "dyngraph/parallel.hpp"
#include "progd/progd.hpp"

namespace {

// A training loop allocates the same temporaries every step: keep freed memory instead of page-faulting it back.
[[maybe_unused]] const bool allocator_tuned = dyngraph::parallel::keep_freed_memory_in_process();

namespace syn = dyngraph::forecast::synthetic;
constexpr dyngraph::Index kScenes = 8;

progd::Config preset_of(int id) { return id == 0 ? progd::small_preset() : progd::interaction_preset(); }

progd::SceneBatch<float> scene_batch(const progd::Config& c) {
  const syn::RoadNetwork net = syn::make_map(syn::MapKind::Intersection);
  const auto cases = syn::generate_cases(net, std::make_shared<const dyngraph::forecast::LaneMap>(net.map), 11, kScenes);
  dyngraph::forecast::LaneGraphCache cache;
  std::vector<dyngraph::forecast::SceneInputs> scenes;
  for (const auto& s : cases)
    scenes.push_back(dyngraph::forecast::make_scene_inputs(s, cache, {c.observed_steps, c.future_steps, c.candidates}));
  return progd::make_scene_batch<float>(std::move(scenes), c);
}

void set_counters(benchmark::State& state, const progd::SceneBatch<float>& b) {
  state.counters["scenes/s"] = benchmark::Counter(double(kScenes), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["agents"] = double(b.num_agents());
  state.counters["targets"] = double(b.num_targets());
  state.counters["lanes"] = double(b.num_lanes());
}

void BM_ProgdPredict(benchmark::State& state) {
  const progd::Config c = preset_of(static_cast<int>(state.range(0)));
  const auto batch = scene_batch(c);
  dyngraph::ad::ParameterStore<float> store;
  const progd::Model<float> model(store, c);
  dyngraph::ad::Tape<float> tape;
  model.forward(tape, batch);  // warm-up: the first pass allocates every buffer
  for (auto _ : state) {
    tape.reset();
    dyngraph::ad::NoGradGuard<float> no_grad(tape);
    benchmark::DoNotOptimize(model.forward(tape, batch).joint.value().data());
  }
  set_counters(state, batch);
}
BENCHMARK(BM_ProgdPredict)->ArgName("interaction")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ProgdTrainStep(benchmark::State& state) {
  const progd::Config c = preset_of(static_cast<int>(state.range(0)));
  const auto batch = scene_batch(c);
  dyngraph::ad::ParameterStore<float> store;
  const progd::Model<float> model(store, c);
  dyngraph::ad::Tape<float> tape;
  tape.backward(model.loss(batch, model.forward(tape, batch)).total);  // warm-up
  for (auto _ : state) {
    tape.reset();
    store.zero_grad();
    tape.backward(model.loss(batch, model.forward(tape, batch)).total);
  }
  set_counters(state, batch);
}
BENCHMARK(BM_ProgdTrainStep)->ArgName("interaction")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
