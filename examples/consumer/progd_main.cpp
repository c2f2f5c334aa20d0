// Uses the installed ProgD model (dyngraph::progd): trains the `small` preset for one step on synthetic traffic,
// then predicts a scenario. Prints "progd consumer ok" on success.
#include <cmath>
#include <iostream>
#include <memory>

#include <dyngraph/forecast/synthetic.hpp>
#include <dyngraph/optim.hpp>
#include <progd/progd.hpp>

int main() {
  namespace syn = dyngraph::forecast::synthetic;
  const progd::Config config = progd::small_preset();
  const syn::RoadNetwork net = syn::make_map(syn::MapKind::Merge);
  const auto cases = syn::generate_cases(net, std::make_shared<const dyngraph::forecast::LaneMap>(net.map), 1, 2);

  progd::Predictor predictor(config);
  std::vector<dyngraph::forecast::SceneInputs> scenes;
  for (const auto& s : cases) scenes.push_back(predictor.scene_inputs(s));
  const auto batch = progd::make_scene_batch<float>(std::move(scenes), config);
  dyngraph::ad::Tape<float> tape;
  const auto loss = predictor.model().loss(batch, predictor.model().forward(tape, batch));
  tape.backward(loss.total);
  dyngraph::optim::Adam<float> adam({.lr = config.optimizer.learning_rate});
  adam.step(predictor.parameters());

  const dyngraph::forecast::Prediction p = predictor.predict(cases[0]);
  p.validate(&cases[0]);
  if (!std::isfinite(loss.total.value()(0, 0)) || p.num_modes != config.modes) return 1;
  std::cout << "progd consumer ok: loss " << loss.total.value()(0, 0) << ", " << p.num_agents() << " agents x "
            << p.num_modes << " modes\n";
}
