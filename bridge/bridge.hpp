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
  using ADScalar = casadi::SX;
  using ADModel = pinocchio::ModelTpl<ADScalar>;
  using ADData = pinocchio::DataTpl<ADScalar>;
  using ADVector = Eigen::Matrix<ADScalar, Eigen::Dynamic, 1>;

  // The symbolic model the functions are built on, and its extra input.
  //
  // Plain: the numeric model cast to SX, no extra input, function names as is.
  // Parametric: inertias, joint placement translations and frame placement
  // translations replaced by entries of the symbol `theta` (see parametric_model);
  // every function takes `theta` as its last input and its name ends in "_p".
  struct Symbolic
  {
    ADModel model;
    casadi::SX theta; // 0 x 1 when plain
    std::string suffix;

    // `inputs` followed by theta (when parametric).
    std::vector<casadi::SX> in(std::vector<casadi::SX> inputs) const;
    // `names` followed by "theta" (when parametric).
    std::vector<std::string> names(std::vector<std::string> names) const;
  };

  // The numeric model on SX, without parameters.
  Symbolic plain_model(const Model & model);

  // The model with symbolic link parameters. theta holds, in order:
  //  - per joint i = 1 .. njoints-1 (the body it moves, fixed links merged): mass [kg],
  //    centre of mass in the joint frame (3) [m], rotational inertia about the centre
  //    of mass in the joint frame (xx, xy, yy, xz, yz, zz) [kg m^2];
  //  - per joint i = 1 .. njoints-1: translation of its placement in the parent
  //    joint frame (3) [m];
  //  - per frame of `frames` (BODY frames): translation of its placement in its
  //    parent joint frame (3) [m].
  Symbolic parametric_model(const Model & model, const std::vector<std::string> & frames);

  // Mass matrix M(q) from CRBA, symmetrized. Inputs {q}, outputs {M}.
  casadi::Function mass_matrix(const Symbolic & sym);

  // Bias b(q, v) = C(q, v) v + g(q) from nonLinearEffects. Inputs {q, v}, outputs {b}.
  casadi::Function bias(const Symbolic & sym);

  // Generalized gravity g(q). Inputs {q}, outputs {g}.
  casadi::Function gravity(const Symbolic & sym);

  // Forward dynamics ddq(q, v, tau) from ABA. Inputs {q, v, tau}, outputs {ddq}.
  casadi::Function forward_dynamics(const Symbolic & sym);

  // For each frame: p_<name>(q) -> p, pdot_<name>(q, v) -> pdot, J_<name>(q) -> J
  // (world position, world-aligned linear velocity and linear Jacobian).
  std::vector<casadi::Function> frame_functions(
    const Symbolic & sym, const std::vector<std::string> & frames);

  // Fill an Eigen vector with the entries of a symbolic casadi column.
  ADVector to_eigen(const casadi::SX & column);

  // Index of the BODY frame `name`; throws std::invalid_argument if there is none.
  pinocchio::FrameIndex body_frame(const ADModel & model, const std::string & name);
} // namespace mbp
