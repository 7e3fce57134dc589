// monkeybar_pin bridge: Pinocchio algorithms instantiated on casadi::SX.
//
// Each algorithm lives in its own translation unit so that the (heavy) template
// instantiations compile in parallel and with bounded memory.
#pragma once

#include <string>
#include <vector>

#include <casadi/casadi.hpp>
#include <pinocchio/multibody.hpp>

namespace mbp
{
  using Model = pinocchio::Model;

  // Mass matrix M(q) from CRBA, symmetrized. Inputs {q}, outputs {M}.
  casadi::Function mass_matrix(const Model & model);

  // Bias b(q, v) = C(q, v) v + g(q) from nonLinearEffects. Inputs {q, v}, outputs {b}.
  casadi::Function bias(const Model & model);

  // Generalized gravity g(q). Inputs {q}, outputs {g}.
  casadi::Function gravity(const Model & model);

  // Forward dynamics ddq(q, v, tau) from ABA. Inputs {q, v, tau}, outputs {ddq}.
  casadi::Function forward_dynamics(const Model & model);

  // For each frame: p_<name>(q) -> p, pdot_<name>(q, v) -> pdot, J_<name>(q) -> J
  // (world position, world-aligned linear velocity and linear Jacobian).
  std::vector<casadi::Function> frame_functions(
    const Model & model, const std::vector<std::string> & frames);

  // Helpers shared by the translation units.
  using ADScalar = casadi::SX;
  using ADModel = pinocchio::ModelTpl<ADScalar>;
  using ADData = pinocchio::DataTpl<ADScalar>;
  using ADVector = Eigen::Matrix<ADScalar, Eigen::Dynamic, 1>;

  // Fill an Eigen vector with the entries of a symbolic casadi column.
  ADVector to_eigen(const casadi::SX & column);
} // namespace mbp
