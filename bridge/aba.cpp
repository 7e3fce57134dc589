#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include "bridge.hpp"

namespace mbp
{
  casadi::Function forward_dynamics(const Symbolic & sym)
  {
    ADData ad_data(sym.model);
    casadi::SX cs_q = casadi::SX::sym("q", sym.model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", sym.model.nv);
    casadi::SX cs_tau = casadi::SX::sym("tau", sym.model.nv);
    pinocchio::aba(sym.model, ad_data, to_eigen(cs_q), to_eigen(cs_v), to_eigen(cs_tau));
    casadi::SX ddq(sym.model.nv, 1);
    pinocchio::casadi::copy(ad_data.ddq, ddq);
    return casadi::Function("ddq" + sym.suffix, sym.in({cs_q, cs_v, cs_tau}), {ddq},
                            sym.names({"q", "v", "tau"}), {"ddq"});
  }
} // namespace mbp
