#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/crba.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function mass_matrix(const Model & model)
  {
    ADModel ad_model = model.cast<ADScalar>();
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", model.nq);
    pinocchio::crba(ad_model, ad_data, to_eigen(cs_q));
    // CRBA fills the upper triangle only.
    ad_data.M.triangularView<Eigen::StrictlyLower>() =
      ad_data.M.transpose().triangularView<Eigen::StrictlyLower>();
    casadi::SX M(model.nv, model.nv);
    pinocchio::casadi::copy(ad_data.M, M);
    return casadi::Function("M", {cs_q}, {M}, {"q"}, {"M"});
  }
} // namespace mbp
