#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/crba.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function mass_matrix(const Symbolic & sym)
  {
    ADData ad_data(sym.model);
    const int nv = sym.model.nv;
    casadi::SX cs_q = casadi::SX::sym("q", sym.model.nq);
    pinocchio::crba(sym.model, ad_data, to_eigen(cs_q));
    // CRBA fills the upper triangle only.
    ad_data.M.triangularView<Eigen::StrictlyLower>() =
      ad_data.M.transpose().triangularView<Eigen::StrictlyLower>();
    casadi::SX M(nv, nv);
    pinocchio::casadi::copy(ad_data.M, M);
    return casadi::Function("M" + sym.suffix, sym.in({cs_q}), {M}, sym.names({"q"}), {"M"});
  }
} // namespace mbp
