#include <pinocchio/autodiff/casadi.hpp>

#include <stdexcept>

#include "bridge.hpp"

namespace mbp
{
  ADVector to_eigen(const casadi::SX & column)
  {
    ADVector out(column.size1());
    for (casadi_int i = 0; i < column.size1(); ++i)
      out[i] = column(i);
    return out;
  }

  std::vector<casadi::SX> Symbolic::in(std::vector<casadi::SX> inputs) const
  {
    if (theta.size1() > 0)
      inputs.push_back(theta);
    return inputs;
  }

  std::vector<std::string> Symbolic::names(std::vector<std::string> names) const
  {
    if (theta.size1() > 0)
      names.push_back("theta");
    return names;
  }

  pinocchio::FrameIndex body_frame(const ADModel & model, const std::string & name)
  {
    // Links are BODY frames; a joint may share a link's name (CAD exports).
    if (!model.existFrame(name, pinocchio::BODY))
      throw std::invalid_argument("unknown link frame '" + name + "'");
    return model.getFrameId(name, pinocchio::BODY);
  }

  Symbolic plain_model(const Model & model)
  {
    return Symbolic{model.cast<ADScalar>(), casadi::SX(0, 1), ""};
  }

  Symbolic parametric_model(const Model & model, const std::vector<std::string> & frames)
  {
    const casadi_int bodies = model.njoints - 1;
    const casadi_int n = 13 * bodies + 3 * static_cast<casadi_int>(frames.size());
    Symbolic out{model.cast<ADScalar>(), casadi::SX::sym("theta", n), "_p"};
    const casadi::SX & th = out.theta;
    for (casadi_int i = 1; i <= bodies; ++i)
    {
      const casadi_int k = 10 * (i - 1);
      pinocchio::InertiaTpl<ADScalar>::Vector3 com(th(k + 1), th(k + 2), th(k + 3));
      pinocchio::Symmetric3Tpl<ADScalar> rot(
        th(k + 4), th(k + 5), th(k + 6), th(k + 7), th(k + 8), th(k + 9));
      out.model.inertias[i] = pinocchio::InertiaTpl<ADScalar>(th(k), com, rot);
      const casadi_int t = 10 * bodies + 3 * (i - 1);
      out.model.jointPlacements[i].translation() =
        pinocchio::InertiaTpl<ADScalar>::Vector3(th(t), th(t + 1), th(t + 2));
    }
    for (std::size_t f = 0; f < frames.size(); ++f)
    {
      const casadi_int t = 13 * bodies + 3 * static_cast<casadi_int>(f);
      out.model.frames[body_frame(out.model, frames[f])].placement.translation() =
        pinocchio::InertiaTpl<ADScalar>::Vector3(th(t), th(t + 1), th(t + 2));
    }
    return out;
  }
} // namespace mbp
