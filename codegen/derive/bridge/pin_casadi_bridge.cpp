// Pinocchio -> CasADi bridge.
//
// Reads a URDF at run time, instantiates Pinocchio's templated algorithms on casadi::SX and
// saves each result as a serialised casadi::Function that Python loads with
// casadi.Function.load().  Built once by `make setup`; it knows nothing about any model.
//
// usage: pin_casadi_bridge URDF OUTDIR [--gravity GX GY GZ] [--frame NAME]... [--subtree JOINT]...
//                          [--no-snap] [--parametric]
//
// Files written to OUTDIR (q: nq, v and a: nv, all symbols in Pinocchio's joint order):
//   crba.casadi        q -> M (nv x nv, both triangles filled)
//   rnea.casadi        q, v, a -> tau (nv)
//   aba.casadi         q, v, tau -> a (nv)
//   com.casadi         q, v -> com (3), vcom (3), Jcom (3 x nv)         whole system
//   centroidal.casadi  q -> Ag (6 x nv)                                 centroidal map
//   frame_<NAME>.casadi q, v -> p (3), R (3 x 3), J_lwa (6 x nv), J_local (6 x nv), a_drift (6)
//                      J_lwa: LOCAL_WORLD_ALIGNED, rows [linear; angular];
//                      a_drift: classical acceleration at a = 0, LOCAL_WORLD_ALIGNED (= Jdot v)
//   subtree_<JOINT>.casadi q -> com (3), Jcom (3 x nv), mass (1)        subtree rooted at JOINT
// The URDF's round-off is snapped (snap_roundoff below) unless --no-snap is given: the
// benchmark's plain code generation takes the URDF's numbers as parsed.
// With --parametric, also:
//   aba_param.casadi   q, v, tau, pi (10 nv) -> a                        ABA on symbolic inertias
//   dynamic_parameters.casadi () -> pi (10 nv)                          the URDF's, as aba uses them
//                      pi: per joint in order, Pinocchio's dynamic parameters of its body
//                      [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] (c the centre
//                      of mass and I the rotational inertia about the joint frame's origin, in it)
// Exit status: 0 on success, 2 on a usage error, 3 on a model error (message on stderr).

#include <pinocchio/autodiff/casadi.hpp>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{
  typedef casadi::SX SX;
  typedef pinocchio::Model Model;
  typedef pinocchio::ModelTpl<SX> ADModel;
  typedef pinocchio::DataTpl<SX> ADData;
  typedef ADModel::ConfigVectorType ADVector;
  typedef ADData::Matrix6x ADMatrix6x;
  typedef ADData::Matrix3x ADMatrix3x;

  struct Options
  {
    std::string urdf;
    std::string outdir;
    double gravity[3] = {0.0, 0.0, -9.81};
    std::vector<std::string> frames;
    std::vector<std::string> subtrees;
    bool snap = true;
    bool parametric = false;
  };

  struct UsageError : std::runtime_error
  {
    using std::runtime_error::runtime_error;
  };

  struct ModelError : std::runtime_error
  {
    using std::runtime_error::runtime_error;
  };

  const char * const kUsage =
    "usage: pin_casadi_bridge URDF OUTDIR [--gravity GX GY GZ] [--frame NAME]... "
    "[--subtree JOINT]... [--no-snap] [--parametric]";

  double parse_number(const std::string & text)
  {
    std::size_t used = 0;
    double value = 0.0;
    try
    {
      value = std::stod(text, &used);
    }
    catch (const std::exception &)
    {
      used = 0;
    }
    if (used != text.size())
      throw UsageError("--gravity expects three numbers, got '" + text + "'");
    return value;
  }

  Options parse_args(int argc, char ** argv)
  {
    Options opt;
    std::vector<std::string> positional;
    for (int i = 1; i < argc; ++i)
    {
      const std::string arg = argv[i];
      if (arg == "--gravity")
      {
        if (i + 3 >= argc)
          throw UsageError("--gravity expects three numbers");
        for (int k = 0; k < 3; ++k)
          opt.gravity[k] = parse_number(argv[++i]);
      }
      else if (arg == "--frame" || arg == "--subtree")
      {
        if (i + 1 >= argc)
          throw UsageError(arg + " expects a name");
        (arg == "--frame" ? opt.frames : opt.subtrees).push_back(argv[++i]);
      }
      else if (arg == "--no-snap")
        opt.snap = false;
      else if (arg == "--parametric")
        opt.parametric = true;
      else if (!arg.empty() && arg[0] == '-')
        throw UsageError("unknown option '" + arg + "'");
      else
        positional.push_back(arg);
    }
    if (positional.size() != 2)
      throw UsageError("expected URDF and OUTDIR");
    opt.urdf = positional[0];
    opt.outdir = positional[1];
    return opt;
  }

  // Symbols named like CasADi's own (name_0, name_1, ...), as an SX column and an Eigen vector.
  struct SymVector
  {
    SX sx;
    ADVector eig;
    SymVector(const std::string & name, int n)
    : sx(SX::sym(name, n))
    , eig(n)
    {
      for (int i = 0; i < n; ++i)
        eig[i] = sx(i);
    }
  };

  template<typename Derived>
  SX to_sx(const Eigen::MatrixBase<Derived> & m)
  {
    SX out;
    pinocchio::casadi::copy(m.derived(), out);
    return out;
  }

  void save(
    const Options & opt,
    const std::string & name,
    const std::vector<SX> & in,
    const std::vector<std::string> & in_names,
    const std::vector<SX> & out,
    const std::vector<std::string> & out_names)
  {
    casadi::Function f(name, in, out, in_names, out_names);
    f.save(opt.outdir + "/" + name + ".casadi");
  }

  void emit_dynamics(const Options & opt, const ADModel & model)
  {
    ADData data(model);
    SymVector q("q", model.nq), v("v", model.nv), a("a", model.nv), tau("tau", model.nv);

    pinocchio::crba(model, data, q.eig, pinocchio::Convention::WORLD);
    data.M.triangularView<Eigen::StrictlyLower>() =
      data.M.transpose().triangularView<Eigen::StrictlyLower>();
    save(opt, "crba", {q.sx}, {"q"}, {to_sx(data.M)}, {"M"});

    pinocchio::rnea(model, data, q.eig, v.eig, a.eig);
    save(opt, "rnea", {q.sx, v.sx, a.sx}, {"q", "v", "a"}, {to_sx(data.tau)}, {"tau"});

    // LOCAL, not WORLD: in local frames the joints' motion subspaces are constant and sparse,
    // so on SX the generated ABA has 30 % fewer operations (jemrms_sfa 3,742 against 5,338);
    // numerically (double) WORLD is the faster one, which is what bench/baseline.cpp uses.
    pinocchio::aba(model, data, q.eig, v.eig, tau.eig, pinocchio::Convention::LOCAL);
    save(opt, "aba", {q.sx, v.sx, tau.sx}, {"q", "v", "tau"}, {to_sx(data.ddq)}, {"a"});
  }

  // ABA with every body's inertia a function of symbols (Pinocchio's FromDynamicParameters),
  // and the dynamic parameters of the URDF's bodies (after the snapping), which give back aba.
  void emit_parametric(const Options & opt, const ADModel & ad_model, const Model & numeric_model)
  {
    const int nb = static_cast<int>(ad_model.njoints) - 1;
    ADModel model = ad_model;
    SymVector q("q", model.nq), v("v", model.nv), tau("tau", model.nv), pi("pi", 10 * nb);
    Eigen::VectorXd nominal(10 * nb);
    for (int j = 0; j < nb; ++j)
    {
      model.inertias[j + 1] =
        pinocchio::InertiaTpl<SX>::FromDynamicParameters(pi.eig.segment(10 * j, 10));
      nominal.segment(10 * j, 10) = numeric_model.inertias[j + 1].toDynamicParameters();
    }
    ADData data(model);
    pinocchio::aba(model, data, q.eig, v.eig, tau.eig, pinocchio::Convention::LOCAL);
    save(
      opt, "aba_param", {q.sx, v.sx, tau.sx, pi.sx}, {"q", "v", "tau", "pi"}, {to_sx(data.ddq)},
      {"a"});
    save(opt, "dynamic_parameters", {}, {}, {to_sx(nominal.cast<SX>())}, {"pi"});
  }

  void emit_mass_distribution(const Options & opt, const ADModel & model)
  {
    ADData data(model);
    SymVector q("q", model.nq), v("v", model.nv);

    pinocchio::centerOfMass(model, data, q.eig, v.eig);
    const SX com = to_sx(data.com[0]), vcom = to_sx(data.vcom[0]);
    ADMatrix3x Jcom = pinocchio::jacobianCenterOfMass(model, data, q.eig);
    save(
      opt, "com", {q.sx, v.sx}, {"q", "v"}, {com, vcom, to_sx(Jcom)}, {"com", "vcom", "Jcom"});

    pinocchio::computeCentroidalMap(model, data, q.eig);
    save(opt, "centroidal", {q.sx}, {"q"}, {to_sx(data.Ag)}, {"Ag"});
  }

  void emit_frame(const Options & opt, const ADModel & model, const Model & numeric_model,
                  const std::string & frame_name)
  {
    if (!numeric_model.existFrame(frame_name))
      throw ModelError("unknown frame '" + frame_name + "' in " + opt.urdf);
    const pinocchio::FrameIndex fid = numeric_model.getFrameId(frame_name);

    ADData data(model);
    SymVector q("q", model.nq), v("v", model.nv);
    const ADVector a0 = ADVector::Zero(model.nv);

    pinocchio::forwardKinematics(model, data, q.eig, v.eig, a0);
    pinocchio::computeJointJacobians(model, data, q.eig);
    pinocchio::updateFramePlacements(model, data);

    ADMatrix6x J_lwa = ADMatrix6x::Zero(6, model.nv), J_local = ADMatrix6x::Zero(6, model.nv);
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J_lwa);
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL, J_local);
    const auto drift =
      pinocchio::getFrameClassicalAcceleration(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED);

    const auto & oMf = data.oMf[fid];
    save(
      opt, "frame_" + frame_name, {q.sx, v.sx}, {"q", "v"},
      {to_sx(oMf.translation()), to_sx(oMf.rotation()), to_sx(J_lwa), to_sx(J_local),
       to_sx(drift.toVector())},
      {"p", "R", "J_lwa", "J_local", "a_drift"});
  }

  void emit_subtree(const Options & opt, const ADModel & model, const Model & numeric_model,
                    const std::string & joint_name)
  {
    if (!numeric_model.existJointName(joint_name))
      throw ModelError("unknown joint '" + joint_name + "' in " + opt.urdf);
    const pinocchio::JointIndex jid = numeric_model.getJointId(joint_name);

    ADData data(model);
    SymVector q("q", model.nq);
    ADMatrix3x Jcom = ADMatrix3x::Zero(3, model.nv);
    pinocchio::jacobianSubtreeCenterOfMass(model, data, q.eig, jid, Jcom);
    save(
      opt, "subtree_" + joint_name, {q.sx}, {"q"},
      {to_sx(data.com[jid]), to_sx(Jcom), SX(data.mass[jid])}, {"com", "Jcom", "mass"});
  }

  // Round-off of the URDF's angles, set to what it stands for: cos(pi/2) = 6e-17 and the like
  // become 0 and 1 exactly, so a right angle keeps the placements and inertias sparse on SX
  // (CasADi drops products with an exact zero).  Entries within kRoundoff of 0 or +-1
  // (rotations), of 0 (translations and lever arms, m) and of 0 relative to the largest
  // entry (rotational inertias) are snapped; nothing else changes.
  constexpr double kRoundoff = 1e-14;

  double snap_zero(double x, double scale)
  {
    return std::abs(x) < kRoundoff * scale ? 0.0 : x;
  }

  double snap_rotation_entry(double x)
  {
    if (std::abs(std::abs(x) - 1.0) < kRoundoff)
      return x > 0.0 ? 1.0 : -1.0;
    return snap_zero(x, 1.0);
  }

  Eigen::Vector3d snap_length(const Eigen::Vector3d & t)
  {
    return t.unaryExpr([](double x) { return snap_zero(x, 1.0); });
  }

  void snap_placement(pinocchio::SE3 & M)
  {
    const Eigen::Matrix3d R = M.rotation().unaryExpr([](double x) { return snap_rotation_entry(x); });
    M = pinocchio::SE3(R, snap_length(M.translation()));
  }

  void snap_roundoff(Model & model)
  {
    for (auto & M : model.jointPlacements)
      snap_placement(M);
    for (auto & frame : model.frames)
      snap_placement(frame.placement);
    for (auto & I : model.inertias)
    {
      Eigen::Matrix3d J = I.inertia().matrix();
      const double scale = J.cwiseAbs().maxCoeff();
      J = J.unaryExpr([scale](double x) { return snap_zero(x, scale); });
      I = pinocchio::Inertia(I.mass(), snap_length(I.lever()), pinocchio::Symmetric3(J));
    }
  }

  Model load_model(const Options & opt)
  {
    Model model;
    try
    {
      pinocchio::urdf::buildModel(opt.urdf, model);
    }
    catch (const std::exception & e)
    {
      throw ModelError("cannot build a model from '" + opt.urdf + "': " + e.what());
    }
    model.gravity.linear(Eigen::Vector3d(opt.gravity[0], opt.gravity[1], opt.gravity[2]));
    if (opt.snap)
      snap_roundoff(model);
    return model;
  }
} // namespace

int main(int argc, char ** argv)
{
  Options opt;
  try
  {
    opt = parse_args(argc, argv);
  }
  catch (const UsageError & e)
  {
    std::cerr << "pin_casadi_bridge: " << e.what() << "\n" << kUsage << std::endl;
    return 2;
  }
  try
  {
    const Model model = load_model(opt);
    const ADModel ad_model = model.cast<SX>();
    emit_dynamics(opt, ad_model);
    if (opt.parametric)
      emit_parametric(opt, ad_model, model);
    emit_mass_distribution(opt, ad_model);
    for (const std::string & frame : opt.frames)
      emit_frame(opt, ad_model, model, frame);
    for (const std::string & joint : opt.subtrees)
      emit_subtree(opt, ad_model, model, joint);
  }
  catch (const std::exception & e)
  {
    std::cerr << "pin_casadi_bridge: " << e.what() << std::endl;
    return 3;
  }
  return 0;
}
