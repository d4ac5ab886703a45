#include "peic/dynamics/nominal_models.hpp"

#include "peic/core/error.hpp"

namespace peic {

std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name) {
  if (name == "furuta_n1") return std::make_unique<NominalFurutaN1>();
  if (name == "furuta_n2") return std::make_unique<NominalFurutaN2>();
  if (name == "leg_nominal") return std::make_unique<NominalLeg>();
  throw Error("unknown nominal model '" + name + "' (expected furuta_n1, furuta_n2 or leg_nominal)");
}

}  // namespace peic
