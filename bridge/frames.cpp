#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include "bridge.hpp"

namespace mbp
{
  std::vector<casadi::Function> frame_functions(
    const Symbolic & sym, const std::vector<std::string> & frames)
  {
    const ADModel & ad_model = sym.model;
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", ad_model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", ad_model.nv);
    const ADVector q = to_eigen(cs_q);
    const ADVector v = to_eigen(cs_v);

    pinocchio::forwardKinematics(ad_model, ad_data, q, v);
    pinocchio::updateFramePlacements(ad_model, ad_data);

    std::vector<casadi::Function> out;
    for (const std::string & name : frames)
    {
      const pinocchio::FrameIndex fid = body_frame(ad_model, name);

      casadi::SX p(3, 1);
      pinocchio::casadi::copy(ad_data.oMf[fid].translation(), p);

      const auto vel = pinocchio::getFrameVelocity(
        ad_model, ad_data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
      casadi::SX pdot(3, 1);
      pinocchio::casadi::copy(vel.linear(), pdot);

      pinocchio::DataTpl<ADScalar>::Matrix6x J6(6, ad_model.nv);
      J6.setZero();
      pinocchio::computeFrameJacobian(
        ad_model, ad_data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J6);
      casadi::SX J(3, ad_model.nv);
      pinocchio::casadi::copy(J6.topRows<3>(), J);

      const std::string s = sym.suffix;
      out.emplace_back("p_" + name + s, sym.in({cs_q}), std::vector<casadi::SX>{p},
                       sym.names({"q"}), std::vector<std::string>{"p"});
      out.emplace_back("pdot_" + name + s, sym.in({cs_q, cs_v}), std::vector<casadi::SX>{pdot},
                       sym.names({"q", "v"}), std::vector<std::string>{"pdot"});
      out.emplace_back("J_" + name + s, sym.in({cs_q}), std::vector<casadi::SX>{J},
                       sym.names({"q"}), std::vector<std::string>{"J"});
    }
    return out;
  }
} // namespace mbp
