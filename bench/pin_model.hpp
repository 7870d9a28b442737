// The Pinocchio model the expert baseline runs on (bench/expert.cpp): the URDF as Pinocchio's
// parser builds it, on a joint collection of the six joint types aligned with a coordinate axis
// (revolute and prismatic, x, y, z), every revolute joint of the URDF about a negative axis
// (the parser's RevoluteUnaligned) turned into the type of its axis. Pinocchio's algorithms are
// templates on the collection; the default one holds about 25 joint types, and instantiating
// them header-only on it takes minutes and GBs of memory (bench/notes.md, "The expert baseline").
//
// The parser runs in bench/pin_model.cpp, compiled like the pin wheel's libraries; what it hands
// over is plain data (ModelDescription), and the model is built from it by axis_model() below,
// in the expert's translation unit: no Eigen object crosses between code compiled for different
// instruction sets (Eigen's alignment of fixed-size members depends on them).
#ifndef BENCH_PIN_MODEL_HPP
#define BENCH_PIN_MODEL_HPP

#include <array>
#include <string>
#include <vector>

// Pinocchio's Data constructor asks every joint whether it is a mimic joint with boost::get,
// whose strict form does not compile for a type outside the variant; the relaxed one answers
// null. Include this header before anything that includes Boost.Variant.
#ifndef BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT
#ifdef BOOST_VARIANT_GET_HPP
#error "include pin_model.hpp before boost/variant"
#endif
#define BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT
#endif

namespace bench {

// A placement: rotation (column-major) then translation.
typedef std::array<double, 12> Placement;

struct JointDescription {
    std::string name;
    int parent = 0;
    bool revolute = true;
    int axis = 0;  // 0, 1, 2: x, y, z
    Placement placement{};
    double mass = 0.0;
    std::array<double, 3> lever{};
    std::array<double, 6> rotational_inertia{};  // xx, xy, yy, xz, yz, zz (Pinocchio's Symmetric3)
};

struct FrameDescription {
    std::string name;
    int parent_joint = 0, parent_frame = 0, type = 0;  // type: pinocchio::FrameType
    Placement placement{};
};

struct ModelDescription {
    std::vector<JointDescription> joints;  // joints 1 to njoints - 1
    std::vector<FrameDescription> frames;
};

// Throws std::runtime_error when the URDF cannot be read or has a joint outside the collection.
ModelDescription describe_urdf(const std::string &urdf);

} // namespace bench

#ifdef BENCH_AXIS_MODEL
#include "pinocchio/multibody.hpp"

namespace bench {

template <typename _Scalar, int _Options>
struct AxisJointCollectionTpl {
    typedef _Scalar Scalar;
    static constexpr int Options = _Options;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
    typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
    typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
    typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
    typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY, JointModelPZ>
        JointModelVariant;
    typedef boost::variant<pinocchio::JointDataRevoluteTpl<Scalar, Options, 0>,
                           pinocchio::JointDataRevoluteTpl<Scalar, Options, 1>,
                           pinocchio::JointDataRevoluteTpl<Scalar, Options, 2>,
                           pinocchio::JointDataPrismaticTpl<Scalar, Options, 0>,
                           pinocchio::JointDataPrismaticTpl<Scalar, Options, 1>,
                           pinocchio::JointDataPrismaticTpl<Scalar, Options, 2>>
        JointDataVariant;
};

typedef pinocchio::ModelTpl<double, 0, AxisJointCollectionTpl> AxisModel;
typedef pinocchio::DataTpl<double, 0, AxisJointCollectionTpl> AxisData;

inline pinocchio::SE3 se3(const Placement &p)
{
    return pinocchio::SE3(Eigen::Map<const Eigen::Matrix3d>(p.data()), Eigen::Map<const Eigen::Vector3d>(p.data() + 9));
}

inline AxisModel::JointModel axis_joint(const JointDescription &j)
{
    typedef AxisJointCollectionTpl<double, 0> C;
    switch (j.axis + (j.revolute ? 0 : 3)) {
    case 0: return C::JointModelRX();
    case 1: return C::JointModelRY();
    case 2: return C::JointModelRZ();
    case 3: return C::JointModelPX();
    case 4: return C::JointModelPY();
    default: return C::JointModelPZ();
    }
}

inline AxisModel axis_model(const ModelDescription &d, const Eigen::Vector3d &gravity)
{
    AxisModel model;
    for (const JointDescription &j : d.joints) {
        const auto id = model.addJoint((pinocchio::JointIndex)j.parent, axis_joint(j), se3(j.placement), j.name);
        const auto &I = j.rotational_inertia;
        model.inertias[id] = pinocchio::Inertia(j.mass, Eigen::Map<const Eigen::Vector3d>(j.lever.data()),
                                                pinocchio::Symmetric3(I[0], I[1], I[2], I[3], I[4], I[5]));
    }
    model.frames.clear();
    for (const FrameDescription &f : d.frames)
        model.frames.push_back(AxisModel::Frame(f.name, (pinocchio::JointIndex)f.parent_joint,
                                                (pinocchio::FrameIndex)f.parent_frame, se3(f.placement),
                                                (pinocchio::FrameType)f.type));
    model.nframes = (int)model.frames.size();
    model.gravity.linear(gravity);
    return model;
}

} // namespace bench
#endif

#endif
