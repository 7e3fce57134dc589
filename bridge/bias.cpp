#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function bias(const Symbolic & sym)
  {
    ADData ad_data(sym.model);
    casadi::SX cs_q = casadi::SX::sym("q", sym.model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", sym.model.nv);
    pinocchio::nonLinearEffects(sym.model, ad_data, to_eigen(cs_q), to_eigen(cs_v));
    casadi::SX b(sym.model.nv, 1);
    pinocchio::casadi::copy(ad_data.nle, b);
    return casadi::Function(
      "b" + sym.suffix, sym.in({cs_q, cs_v}), {b}, sym.names({"q", "v"}), {"b"});
  }

  casadi::Function gravity(const Symbolic & sym)
  {
    ADData ad_data(sym.model);
    casadi::SX cs_q = casadi::SX::sym("q", sym.model.nq);
    pinocchio::computeGeneralizedGravity(sym.model, ad_data, to_eigen(cs_q));
    casadi::SX g(sym.model.nv, 1);
    pinocchio::casadi::copy(ad_data.g, g);
    return casadi::Function("g" + sym.suffix, sym.in({cs_q}), {g}, sym.names({"q"}), {"g"});
  }
} // namespace mbp
