// mbp_bridge: build Pinocchio's dynamics of a URDF on casadi::SX and write them as
// serialized casadi::Function files that Python reads with casadi.Function.deserialize.
//
// usage: mbp_bridge --urdf FILE --out DIR [--frames a,b,...]
//                   [--planar-root hx,hy,hz,vx,vy,vz,nx,ny,nz] [--parametric 1]
//
// --planar-root gives the robot a free planar root joint (translation along h, then
// along v, then rotation about n; all unit vectors in the world frame) instead of
// welding the URDF root link to the world. --parametric 1 also writes every function
// with the link parameters as a last input `theta` (names ending in "_p"; see
// mbp::parametric_model for the layout of theta).
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody/joint.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "bridge.hpp"

namespace
{
  std::vector<std::string> split(const std::string & text, char sep)
  {
    std::vector<std::string> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, sep))
      if (!item.empty())
        out.push_back(item);
    return out;
  }

  Eigen::Vector3d unit(const std::vector<double> & values, std::size_t offset)
  {
    Eigen::Vector3d axis(values[offset], values[offset + 1], values[offset + 2]);
    if (axis.norm() < 1e-12)
      throw std::invalid_argument("--planar-root axis of zero length");
    return axis.normalized();
  }

  void write(const casadi::Function & f, const std::string & dir, std::ofstream & manifest)
  {
    std::ofstream file(dir + "/" + f.name() + ".casadi", std::ios::binary);
    if (!file)
      throw std::runtime_error("cannot write to " + dir);
    file << f.serialize();
    manifest << f.name() << "\n";
  }
} // namespace

int main(int argc, char ** argv)
{
  std::string urdf_path, out_dir, frames_arg, root_arg, parametric_arg;
  for (int i = 1; i + 1 < argc; i += 2)
  {
    const std::string key = argv[i];
    const std::string value = argv[i + 1];
    if (key == "--urdf")
      urdf_path = value;
    else if (key == "--out")
      out_dir = value;
    else if (key == "--frames")
      frames_arg = value;
    else if (key == "--planar-root")
      root_arg = value;
    else if (key == "--parametric")
      parametric_arg = value;
    else
    {
      std::cerr << "mbp_bridge: unknown option " << key << "\n";
      return 2;
    }
  }
  if (urdf_path.empty() || out_dir.empty())
  {
    std::cerr << "usage: mbp_bridge --urdf FILE --out DIR [--frames a,b] "
                 "[--planar-root hx,hy,hz,vx,vy,vz,nx,ny,nz] [--parametric 1]\n";
    return 2;
  }

  try
  {
    mbp::Model model;
    if (root_arg.empty())
    {
      pinocchio::urdf::buildModel(urdf_path, model);
    }
    else
    {
      std::vector<double> values;
      for (const std::string & s : split(root_arg, ','))
        values.push_back(std::stod(s));
      if (values.size() != 9)
        throw std::invalid_argument("--planar-root needs 9 comma-separated numbers");
      pinocchio::JointModelComposite root;
      root.addJoint(pinocchio::JointModelPrismaticUnaligned(unit(values, 0)));
      root.addJoint(pinocchio::JointModelPrismaticUnaligned(unit(values, 3)));
      root.addJoint(pinocchio::JointModelRevoluteUnaligned(unit(values, 6)));
      pinocchio::urdf::buildModel(urdf_path, root, "planar_root", model);
    }

    std::ofstream manifest(out_dir + "/manifest.txt");
    if (!manifest)
      throw std::runtime_error("cannot write to " + out_dir);
    const std::vector<std::string> frames = split(frames_arg, ',');
    std::vector<mbp::Symbolic> variants{mbp::plain_model(model)};
    if (parametric_arg == "1")
      variants.push_back(mbp::parametric_model(model, frames));
    for (const mbp::Symbolic & sym : variants)
    {
      write(mbp::mass_matrix(sym), out_dir, manifest);
      write(mbp::bias(sym), out_dir, manifest);
      write(mbp::gravity(sym), out_dir, manifest);
      write(mbp::forward_dynamics(sym), out_dir, manifest);
      for (const casadi::Function & f : mbp::frame_functions(sym, frames))
        write(f, out_dir, manifest);
    }
    manifest << "# nq " << model.nq << " nv " << model.nv << "\n";
  }
  catch (const std::exception & err)
  {
    std::cerr << "mbp_bridge: " << err.what() << "\n";
    return 1;
  }
  return 0;
}
