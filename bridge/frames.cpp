#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <stdexcept>

#include "bridge.hpp"

namespace mbp
{
  std::vector<casadi::Function> frame_functions(
    const Model & model, const std::vector<std::string> & frames)
  {
    ADModel ad_model = model.cast<ADScalar>();
    ADData ad_data(ad_model);
    casadi::SX cs_q = casadi::SX::sym("q", model.nq);
    casadi::SX cs_v = casadi::SX::sym("v", model.nv);
    const ADVector q = to_eigen(cs_q);
    const ADVector v = to_eigen(cs_v);

    pinocchio::forwardKinematics(ad_model, ad_data, q, v);
    pinocchio::updateFramePlacements(ad_model, ad_data);

    std::vector<casadi::Function> out;
    for (const std::string & name : frames)
    {
      // Links are BODY frames; a joint may share a link's name (CAD exports).
      if (!model.existFrame(name, pinocchio::BODY))
        throw std::invalid_argument("unknown link frame '" + name + "'");
      const pinocchio::FrameIndex fid = model.getFrameId(name, pinocchio::BODY);

      casadi::SX p(3, 1);
      pinocchio::casadi::copy(ad_data.oMf[fid].translation(), p);

      const auto vel = pinocchio::getFrameVelocity(
        ad_model, ad_data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
      casadi::SX pdot(3, 1);
      pinocchio::casadi::copy(vel.linear(), pdot);

      pinocchio::DataTpl<ADScalar>::Matrix6x J6(6, model.nv);
      J6.setZero();
      pinocchio::computeFrameJacobian(
        ad_model, ad_data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J6);
      casadi::SX J(3, model.nv);
      pinocchio::casadi::copy(J6.topRows<3>(), J);

      out.emplace_back("p_" + name, std::vector<casadi::SX>{cs_q}, std::vector<casadi::SX>{p},
                       std::vector<std::string>{"q"}, std::vector<std::string>{"p"});
      out.emplace_back("pdot_" + name, std::vector<casadi::SX>{cs_q, cs_v},
                       std::vector<casadi::SX>{pdot}, std::vector<std::string>{"q", "v"},
                       std::vector<std::string>{"pdot"});
      out.emplace_back("J_" + name, std::vector<casadi::SX>{cs_q}, std::vector<casadi::SX>{J},
                       std::vector<std::string>{"q"}, std::vector<std::string>{"J"});
    }
    return out;
  }
} // namespace mbp
