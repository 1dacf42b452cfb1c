// deltaquad._plant: the simulated world (environment models and the MuJoCo
// stepping loop, plant/). The Pythonic surface is deltaquad.sim.*.
#include "plant_bindings.hpp"

NB_MODULE(_plant, m) {
  m.doc() = "deltaquad plant (C++): environment models and the MuJoCo stepping loop. Use deltaquad.sim.";
  dqpb::bind_plant_params(m);
  dqpb::bind_plant_models(m);
  dqpb::bind_plant_sim(m);
}
