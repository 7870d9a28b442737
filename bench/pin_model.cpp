// See pin_model.hpp. A revolute joint about -e_i turns by q about +e_i in a joint frame flipped
// by a half turn F (F e_i = -e_i, F = F^T = F^-1, entries 0 and +-1): the joint placement
// becomes M F, and what the joint carries (its body's inertia, its children's placements, its
// frames) is re-expressed in the flipped frame, F X. Every body and frame keeps its world
// placement, so every result is the same, and the joint is Pinocchio's RX, RY or RZ, whose
// motion subspace is a constant unit vector (RevoluteUnaligned multiplies by its axis).
// Compiled against the pin wheel's precompiled parser: set-up, never timed.
#include "pin_model.hpp"

#include <stdexcept>

#include "pinocchio/multibody.hpp"
#include "pinocchio/parsers/urdf.hpp"

namespace bench {
namespace {

namespace pin = pinocchio;

// the index of the coordinate axis +-e_i, the sign in *negative; -1 for another direction
int axis_index(const Eigen::Vector3d &axis, bool *negative)
{
    for (int i = 0; i < 3; ++i)
        for (double sign : {1.0, -1.0})
            if (axis == sign * Eigen::Vector3d::Unit(i)) {
                *negative = sign < 0;
                return i;
            }
    return -1;
}

// the joint's type in the collection and whether its frame is flipped
JointDescription classify(const pin::JointModel &joint, const std::string &name, bool *flipped)
{
    JointDescription out;
    out.name = name;
    *flipped = false;
    const std::string type = joint.shortname();
    for (int i = 0; i < 3; ++i) {
        out.axis = i;
        if (type == std::string("JointModelR") + "XYZ"[i]) return out;
        out.revolute = false;
        if (type == std::string("JointModelP") + "XYZ"[i]) return out;
        out.revolute = true;
    }
    const auto *unaligned = boost::get<pin::JointModelRevoluteUnaligned>(&joint.toVariant());
    out.axis = unaligned ? axis_index(unaligned->axis, flipped) : -1;
    if (out.axis < 0) throw std::runtime_error("expert: joint " + name + " (" + type + ") is not about a coordinate axis");
    return out;
}

// The half turn about the next axis: F e_i = -e_i.
pin::SE3 half_turn(int axis)
{
    Eigen::Vector3d d = -Eigen::Vector3d::Ones();
    d[(axis + 1) % 3] = 1.0;
    return pin::SE3(Eigen::Matrix3d(d.asDiagonal()), Eigen::Vector3d::Zero());
}

Placement placement(const pin::SE3 &M)
{
    Placement p;
    Eigen::Map<Eigen::Matrix3d>(p.data()) = M.rotation();
    Eigen::Map<Eigen::Vector3d>(p.data() + 9) = M.translation();
    return p;
}

} // namespace

ModelDescription describe_urdf(const std::string &urdf)
{
    pin::Model parsed;
    pin::urdf::buildModel(urdf, parsed);
    ModelDescription d;
    std::vector<pin::SE3> F(parsed.njoints, pin::SE3::Identity());
    for (pin::JointIndex j = 1; j < (pin::JointIndex)parsed.njoints; ++j) {
        bool flipped = false;
        JointDescription joint = classify(parsed.joints[j], parsed.names[j], &flipped);
        if (flipped) F[j] = half_turn(joint.axis);
        joint.parent = (int)parsed.parents[j];
        joint.placement = placement(F[joint.parent] * parsed.jointPlacements[j] * F[j]);
        const pin::Inertia I = parsed.inertias[j].se3Action(F[j]);
        joint.mass = I.mass();
        Eigen::Map<Eigen::Vector3d>(joint.lever.data()) = I.lever();
        Eigen::Map<Eigen::Matrix<double, 6, 1>>(joint.rotational_inertia.data()) = I.inertia().data();
        d.joints.push_back(joint);
    }
    for (const auto &frame : parsed.frames)
        d.frames.push_back({frame.name, (int)frame.parentJoint, (int)frame.parentFrame, (int)frame.type,
                            placement(F[frame.parentJoint] * frame.placement)});
    return d;
}

} // namespace bench
