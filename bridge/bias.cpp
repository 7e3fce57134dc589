#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function bias(const Model & model)
  {
    ADModel ad_model = model.cast<ADScalar>();
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", model.nv);
    pinocchio::nonLinearEffects(ad_model, ad_data, to_eigen(cs_q), to_eigen(cs_v));
    casadi::SX b(model.nv, 1);
    pinocchio::casadi::copy(ad_data.nle, b);
    return casadi::Function("b", {cs_q, cs_v}, {b}, {"q", "v"}, {"b"});
  }

  casadi::Function gravity(const Model & model)
  {
    ADModel ad_model = model.cast<ADScalar>();
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", model.nq);
    pinocchio::computeGeneralizedGravity(ad_model, ad_data, to_eigen(cs_q));
    casadi::SX g(model.nv, 1);
    pinocchio::casadi::copy(ad_data.g, g);
    return casadi::Function("g", {cs_q}, {g}, {"q"}, {"g"});
  }
} // namespace mbp
