#include <pinocchio/autodiff/casadi.hpp>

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
} // namespace mbp
