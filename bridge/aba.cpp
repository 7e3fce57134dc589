#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function forward_dynamics(const Model & model)
  {
    ADModel ad_model = model.cast<ADScalar>();
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", model.nv);
    casadi::SX cs_tau = casadi::SX::sym("tau", model.nv);
    pinocchio::aba(ad_model, ad_data, to_eigen(cs_q), to_eigen(cs_v), to_eigen(cs_tau));
    casadi::SX ddq(model.nv, 1);
    pinocchio::casadi::copy(ad_data.ddq, ddq);
    return casadi::Function(
      "ddq", {cs_q, cs_v, cs_tau}, {ddq}, {"q", "v", "tau"}, {"ddq"});
  }
} // namespace mbp
