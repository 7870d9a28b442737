// The Pinocchio baseline (see baseline.hpp): what a Pinocchio user would write for the same
// computations as the generated C, with the double instantiations precompiled in the pin wheel's
// libpinocchio_default.so (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION) where the argument types
// match them.
#include "baseline.hpp"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/center-of-mass.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/parsers/urdf.hpp"

extern "C" {
#include "fbm_model.h"
}

namespace bench {
namespace pin_baseline {
namespace {

namespace pin = pinocchio;

constexpr int NV = FBM_NV, NB = FBM_NB, NA = FBM_NA, NT = FBM_NT, NM = FBM_NMOM;

using VecV = Eigen::Matrix<double, NV, 1>;
using VecB = Eigen::Matrix<double, NB, 1>;
using VecA = Eigen::Matrix<double, NA, 1>;
using VecT = Eigen::Matrix<double, NT, 1>;
using VecM = Eigen::Matrix<double, NM, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using MatBB = Eigen::Matrix<double, NB, NB>;
using MatBA = Eigen::Matrix<double, NB, NA>;
using MatAA = Eigen::Matrix<double, NA, NA>;
using MatAB = Eigen::Matrix<double, NA, NB>;
using MatTA = Eigen::Matrix<double, NT, NA>;
using MatTB = Eigen::Matrix<double, NT, NB>;
using MatMA = Eigen::Matrix<double, NM, NA>;
using Mat3A = Eigen::Matrix<double, 3, NA>;
// The MC system [J_e(kept rows); H_mom]: at most NA rows, no heap.
using MatXA = Eigen::Matrix<double, Eigen::Dynamic, NA, 0, NA, NA>;
using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, NA, 1>;
using MatXB = Eigen::Matrix<double, Eigen::Dynamic, NB, 0, NA, NB>;
using CRef = Eigen::Ref<const Eigen::VectorXd>;
using Map = Eigen::Map<const Eigen::VectorXd>;

// Minimum-norm solutions x = J^+ b of a full-row-rank J (rows <= NA), from a Householder QR of
// J^T: x = Q [R^-T b; 0] (the same factorisation family as the generated code's Givens QR).
struct MinNorm {
    Eigen::HouseholderQR<Eigen::Matrix<double, NA, Eigen::Dynamic, 0, NA, NA>> qr;
    int m = 0;
    void compute(const MatXA &J)
    {
        m = (int)J.rows();
        qr.compute(J.transpose());
    }
    template <class B>
    Eigen::Matrix<double, NA, B::ColsAtCompileTime> solve(const Eigen::MatrixBase<B> &b) const
    {
        Eigen::Matrix<double, NA, B::ColsAtCompileTime> z;
        z.setZero(NA, b.cols());
        z.topRows(m) = qr.matrixQR().topLeftCorner(m, m).template triangularView<Eigen::Upper>()
                           .transpose().solve(b);
        qr.householderQ().applyThisOnTheLeft(z);
        return z;
    }
};

template <class M>
double determinant(const Eigen::MatrixBase<M> &A)
{
    return Eigen::PartialPivLU<Eigen::Matrix<double, M::RowsAtCompileTime, M::ColsAtCompileTime>>(A)
        .determinant();
}

// det A when A = [J_e; H_bm] is square, det(A A^T) otherwise (eq. 8).
double det_measure(const Eigen::Matrix<double, NT + NB, NA> &A)
{
    if constexpr (NT + NB == NA) return determinant(A);
    else return determinant((A * A.transpose()).eval());
}

template <class T>
Eigen::Map<T> mapped(double *p)
{
    return Eigen::Map<T>(p);
}

struct State {
    pin::Model model;
    std::unique_ptr<pin::Data> data;
    pin::FrameIndex ee = 0, base = 0;
    pin::JointIndex subtree = 0, base_joint = 0;
    std::vector<int> rows, keep, mom_axes;
    bool coupling = true;
    std::string base_acceleration;
    VecB Kb, Db, qrest_b;
    VecA Dm;
    Eigen::VectorXd zero_v, tau_all, qd, vd;
    pin::Data::Matrix6x Jw;
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jsub;
    // for the subtree momentum rate: mass-weighted centres of mass and their velocities
    std::vector<Eigen::Vector3d> mc, mv;
    std::vector<double> msum;
};

State *S = nullptr;

void rotate_rows(const Eigen::Matrix3d &Rt, const Eigen::Ref<const Eigen::Matrix<double, 6, Eigen::Dynamic>> &X,
                 Eigen::Ref<Eigen::MatrixXd> out)
{
    // out = (blockdiag(Rt, Rt) X)[rows]
    const int cols = (int)X.cols();
    Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, NV> Y(6, cols);
    Y.topRows<3>().noalias() = Rt * X.topRows<3>();
    Y.bottomRows<3>().noalias() = Rt * X.bottomRows<3>();
    for (int i = 0; i < (int)S->rows.size(); ++i) out.row(i) = Y.row(S->rows[i]);
}

Eigen::Vector3d vee_skew(const Eigen::Matrix3d &E)
{
    return 0.5 * Eigen::Vector3d(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1));
}

void generalised_force(const double *q, const double *v, const double *tau)
{
    Map qm(q, NV), vm(v, NV), tm(tau, NA);
    S->tau_all.head<NB>() = -(S->Kb.array() * (qm.head<NB>() - S->qrest_b).array()).matrix()
                            - (S->Db.array() * vm.head<NB>().array()).matrix();
    S->tau_all.tail<NA>() = tm - (S->Dm.array() * vm.tail<NA>().array()).matrix();
}

// Everything every mode needs (the generated laws output detA and the momentum in every mode).
struct Quantities {
    MatBB H_b;
    MatBA H_bm;
    MatAA H_m;
    VecB c_b;
    VecA c_m;
    MatTA J_e;
    MatTB J_eb;
    VecT drift, Vdot_r;
    Eigen::Matrix3d R_b;
    MatMA H_mom;
    VecM L_mom;
    double detA;
    double margin;
};

void compute_subtree_momentum_map(Quantities &Q, const VecA &qdot)
{
    // H_mom = m (R_b^T Jcom_subtree[:, k:])[axes], from data.J of the current kinematics.
    auto &d = *S->data;
    S->Jsub.setZero();
    pin::jacobianSubtreeCenterOfMass(S->model, d, S->subtree, S->Jsub);
    const Mat3A H = d.mass[S->subtree] * (Q.R_b.transpose() * S->Jsub.rightCols<NA>());
    for (int i = 0; i < NM; ++i) Q.H_mom.row(i) = H.row(S->mom_axes[i]);
    Q.L_mom = Q.H_mom * qdot;
}

// d/dt (H_mom) qdot along v for the subtree momentum rows, analytically: needs
// computeJointJacobiansTimeVariation (data.J, data.dJ, data.ov, data.oMi) first.
VecM subtree_momentum_rate(const Quantities &Q, const VecA &qdot)
{
    const auto &m = S->model;
    const auto &d = *S->data;
    const auto &sub = m.subtrees[S->subtree];
    for (auto j : sub) {
        const auto &Y = m.inertias[j];
        const Eigen::Vector3d c = d.oMi[j].act(Y.lever());
        S->mc[j] = Y.mass() * c;
        S->mv[j] = Y.mass() * (d.ov[j].linear() + d.ov[j].angular().cross(c));
        S->msum[j] = Y.mass();
    }
    for (auto it = sub.rbegin(); it != sub.rend(); ++it) {
        const auto j = *it;
        if (j == S->subtree) continue;
        const auto p = m.parents[j];
        S->mc[p] += S->mc[j];
        S->mv[p] += S->mv[j];
        S->msum[p] += S->msum[j];
    }
    // H (world, mass-weighted) columns of the arm joints, and their time derivatives.
    Eigen::Vector3d Hu = Eigen::Vector3d::Zero(), dHu = Eigen::Vector3d::Zero();
    for (auto j : sub) {
        const int col = m.idx_vs[j];
        if (col < NB) continue;
        const double mj = S->msum[j];
        const Eigen::Vector3d com = S->mc[j] / mj, vcom = S->mv[j] / mj;
        const auto J = d.J.col(col);
        const auto dJ = d.dJ.col(col);
        const double u = qdot[col - NB];
        Hu += (mj * u) * (J.head<3>() + J.tail<3>().cross(com));
        dHu += (mj * u) * (dJ.head<3>() + dJ.tail<3>().cross(com) + J.tail<3>().cross(vcom));
    }
    // world angular velocity of the je_frame: d/dt R_b^T = -R_b^T [w]x
    const Eigen::Vector3d w = d.ov[S->base_joint].angular();
    const Eigen::Vector3d rate = Q.R_b.transpose() * (dHu - w.cross(Hu));
    VecM out;
    for (int i = 0; i < NM; ++i) out[i] = rate[S->mom_axes[i]];
    return out;
}

void quantities(const double *q, const double *v, const double *ref, const double *gains,
                Quantities &Q)
{
    auto &m = S->model;
    auto &d = *S->data;
    const CRef qr = Map(q, NV), vr = Map(v, NV), zr = S->zero_v;
    pin::crba(m, d, qr);
    d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
    pin::nonLinearEffects(m, d, qr, vr);
    Q.H_b = d.M.topLeftCorner<NB, NB>();
    Q.H_bm = d.M.topRightCorner<NB, NA>();
    Q.H_m = d.M.bottomRightCorner<NA, NA>();
    Q.c_b = d.nle.head<NB>();
    Q.c_m = d.nle.tail<NA>();

    pin::forwardKinematics(m, d, qr, vr, zr);
    pin::computeJointJacobians(m, d);
    pin::updateFramePlacement(m, d, S->ee);
    pin::updateFramePlacement(m, d, S->base);
    S->Jw.setZero();
    pin::getFrameJacobian(m, d, S->ee, pin::LOCAL_WORLD_ALIGNED, S->Jw);
    const Vec6 drift = pin::getFrameClassicalAcceleration(m, d, S->ee, pin::LOCAL_WORLD_ALIGNED).toVector();
    Q.R_b = d.oMf[S->base].rotation();
    const Eigen::Matrix3d Rt = Q.R_b.transpose();
    const Eigen::Vector3d p = d.oMf[S->ee].translation();
    const Eigen::Matrix3d R = d.oMf[S->ee].rotation();
    rotate_rows(Rt, S->Jw.rightCols<NA>(), Q.J_e);
    rotate_rows(Rt, S->Jw.leftCols<NB>(), Q.J_eb);
    rotate_rows(Rt, drift, Q.drift);

    // resolved acceleration (eq. 15), world frame, then into the je_frame
    const Eigen::Map<const Eigen::Vector3d> p_d(ref + FBM_REF_P_D);
    const Eigen::Map<const Eigen::Matrix3d> R_d(ref + FBM_REF_R_D);
    const Eigen::Map<const Vec6> V_d(ref + FBM_REF_V_D), A_d(ref + FBM_REF_VDOT_D);
    const Eigen::Map<const Vec6> Kp(gains + FBM_GAIN_KP), Kd(gains + FBM_GAIN_KD);
    Vec6 error;
    error << p_d - p, vee_skew(R_d * R.transpose());
    const Vec6 V_e = S->Jw * vr;
    const Vec6 Vdot_r = A_d + (Kd.array() * (V_d - V_e).array()).matrix() + (Kp.array() * error.array()).matrix();
    rotate_rows(Rt, Vdot_r, Q.Vdot_r);

    Eigen::Matrix<double, NT + NB, NA> A;
    A << Q.J_e, Q.H_bm;
    Q.detA = det_measure(A);
    {  // reaction margin k / (|H_bm|_F |(H_bm P_Je)^+|_F), |(H P)^+|_F^2 = tr((H P H^T)^-1)
        MinNorm solver;
        solver.compute(Q.J_e);
        const MatAB Ht = Q.H_bm.transpose();
        const MatBB HPHt = Q.H_bm * (Ht - solver.solve((Q.J_e * Ht).eval()));
        Q.margin = NB / (Q.H_bm.norm() * std::sqrt(Eigen::PartialPivLU<MatBB>(HPHt).inverse().trace()));
    }

    const VecA qdot = vr.tail<NA>();
    if (S->coupling) {
        Q.H_mom = Q.H_bm.template topRows<NM>();
        Q.L_mom = Q.H_mom * qdot;
    } else {
        compute_subtree_momentum_map(Q, qdot);
    }
}

// (d/dt H_bm) qdot = ((C + C^T) [0; qdot])[:k] (Mdot = C + C^T).
VecB hbm_dot_qdot(const double *q, const double *v)
{
    auto &d = *S->data;
    pin::computeCoriolisMatrix(S->model, d, CRef(Map(q, NV)), CRef(Map(v, NV)));
    const VecA qdot = Map(v, NV).tail<NA>();
    return d.C.topRightCorner<NB, NA>() * qdot + d.C.bottomLeftCorner<NA, NB>().transpose() * qdot;
}

} // namespace

void init(const Config &c)
{
    static State state;
    S = &state;
    pin::urdf::buildModel(c.str("urdf"), S->model);
    const auto g = c.nums("gravity");
    S->model.gravity.linear(Eigen::Vector3d(g[0], g[1], g[2]));
    S->data.reset(new pin::Data(S->model));
    if (S->model.nv != NV || c.integer("k") != NB || c.integer("n") != NA || c.integer("m") != NT)
        throw std::runtime_error("baseline: the config's dimensions differ from the generated header's");
    S->ee = S->model.getFrameId(c.str("ee_frame"));
    S->base = S->model.getFrameId(c.str("je_frame"));
    S->base_joint = S->model.frames[S->base].parentJoint;
    S->subtree = S->model.getJointId(c.str("subtree_joint"));
    S->rows = c.ints("task_rows");
    S->keep = c.ints("mc_keep");
    S->coupling = c.str("mc_momentum") == "coupling";
    if (!S->coupling) S->mom_axes = c.ints("mc_momentum_axes");
    if ((int)(S->coupling ? NB : S->mom_axes.size()) != NM)
        throw std::runtime_error("baseline: momentum rows differ from FBM_NMOM");
    S->base_acceleration = c.str("base_acceleration");
    if (c.str("zeta") != "eq21") throw std::runtime_error("baseline: only zeta = eq21 is written");
    if (c.str("nullspace") != "pinv") throw std::runtime_error("baseline: only nullspace = pinv is written");
    if (S->base_acceleration != "model" && S->base_acceleration != "delayed")
        throw std::runtime_error("baseline: base_acceleration = " + S->base_acceleration + " is not written");
    const auto kb = c.nums("base_stiffness"), db = c.nums("base_damping"), dm = c.nums("arm_damping"),
               qr = c.nums("q_rest");
    for (int i = 0; i < NB; ++i) {
        S->Kb[i] = kb[i];
        S->Db[i] = db[i];
        S->qrest_b[i] = qr[i];
    }
    for (int i = 0; i < NA; ++i) S->Dm[i] = dm[i];
    S->zero_v = Eigen::VectorXd::Zero(NV);
    S->tau_all = Eigen::VectorXd::Zero(NV);
    S->qd = Eigen::VectorXd::Zero(NV);
    S->vd = Eigen::VectorXd::Zero(NV);
    S->Jw = pin::Data::Matrix6x::Zero(6, NV);
    S->Jsub = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, NV);
    S->mc.assign(S->model.njoints, Eigen::Vector3d::Zero());
    S->mv.assign(S->model.njoints, Eigen::Vector3d::Zero());
    S->msum.assign(S->model.njoints, 0.0);
    if (!S->coupling) {
        for (pin::JointIndex j = 1; j < (pin::JointIndex)S->model.njoints; ++j) {
            if (S->model.nvs[j] != 1) throw std::runtime_error("baseline: one-DOF joints only");
        }
        const auto &sub = S->model.subtrees[S->subtree];
        int arm_in_subtree = 0;
        for (auto j : sub) arm_in_subtree += S->model.idx_vs[j] >= NB;
        if (arm_in_subtree != NA) throw std::runtime_error("baseline: the arm must lie in the momentum subtree");
    }
}

std::string describe()
{
    return "fd: aba (Convention::WORLD, faster than LOCAL here); control: crba + nonLinearEffects + forwardKinematics(q, v, 0) + computeJointJacobians + "
           "updateFramePlacement + getFrameJacobian + getFrameClassicalAcceleration (LOCAL_WORLD_ALIGNED); "
           "computeCoriolisMatrix for (d/dt H_bm) qdot; jacobianSubtreeCenterOfMass and "
           "computeJointJacobiansTimeVariation for the subtree momentum and its rate; fixed-size Eigen: "
           "HouseholderQR of J^T for minimum-norm solves, PartialPivLU for det A and the k x k systems";
}

void mass(const double *q, double *M)
{
    auto &d = *S->data;
    pin::crba(S->model, d, CRef(Map(q, NV)));
    d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
    mapped<Eigen::Matrix<double, NV, NV>>(M) = d.M;
}

void bias(const double *q, const double *v, double *b)
{
    auto &d = *S->data;
    pin::nonLinearEffects(S->model, d, CRef(Map(q, NV)), CRef(Map(v, NV)));
    mapped<VecV>(b) = d.nle;
}

void je(const double *q, double *J)
{
    auto &m = S->model;
    auto &d = *S->data;
    S->Jw.setZero();
    pin::computeFrameJacobian(m, d, CRef(Map(q, NV)), S->ee, pin::LOCAL_WORLD_ALIGNED, S->Jw);
    pin::updateFramePlacement(m, d, S->base);
    Eigen::Map<MatTA> out(J);
    MatTA tmp;
    rotate_rows(d.oMf[S->base].rotation().transpose(), S->Jw.rightCols<NA>(), tmp);
    out = tmp;
}

double det_a(const double *q)
{
    auto &m = S->model;
    auto &d = *S->data;
    const CRef qr = Map(q, NV);
    pin::crba(m, d, qr);
    S->Jw.setZero();
    pin::computeFrameJacobian(m, d, qr, S->ee, pin::LOCAL_WORLD_ALIGNED, S->Jw);
    pin::updateFramePlacement(m, d, S->base);
    MatTA J;
    rotate_rows(d.oMf[S->base].rotation().transpose(), S->Jw.rightCols<NA>(), J);
    Eigen::Matrix<double, NT + NB, NA> A;
    A << J, d.M.topRightCorner<NB, NA>();
    return det_measure(A);
}

void fd(const double *q, const double *v, const double *tau, double *vdot)
{
    generalised_force(q, v, tau);
    // WORLD: faster than the default LOCAL convention on both models (same result to 1e-13)
    const auto &a = pin::aba(S->model, *S->data, CRef(Map(q, NV)), CRef(Map(v, NV)), CRef(S->tau_all),
                             pin::Convention::WORLD);
    mapped<VecV>(vdot) = a;
}

void rk4(double *q, double *v, const double *tau, double dt)
{
    static const double weight[4] = {1.0, 2.0, 2.0, 1.0};
    static const double offset[4] = {0.0, 0.5, 0.5, 1.0};
    Eigen::Map<VecV> qm(q), vm(v);
    VecV dq[4], dv[4], qs, vs;
    for (int stage = 0; stage < 4; ++stage) {
        if (stage == 0) {
            qs = qm;
            vs = vm;
        } else {
            qs = qm + offset[stage] * dt * dq[stage - 1];
            vs = vm + offset[stage] * dt * dv[stage - 1];
        }
        dq[stage] = vs;
        fd(qs.data(), vs.data(), tau, dv[stage].data());
    }
    VecV sq = VecV::Zero(), sv = VecV::Zero();
    for (int stage = 0; stage < 4; ++stage) {
        sq += weight[stage] * dq[stage];
        sv += weight[stage] * dv[stage];
    }
    qm += dt / 6.0 * sq;
    vm += dt / 6.0 * sv;
}

void ctrl(int mode, const double *q, const double *v, const double *ref, const double *mom_hold,
          const double *gains, const double *vdot_b_meas, double *out)
{
    Quantities Q;
    quantities(q, v, ref, gains, Q);
    const Map vm(v, NV), qm(q, NV);
    const VecB v_b = vm.head<NB>();
    const VecA qdot = vm.tail<NA>();
    VecA g0;  // qddot_r at vdot_b = 0
    MatAB G;  // d qddot_r / d vdot_b
    if (mode == 2) {
        const int nk = (int)S->keep.size();
        MatXA A_mc(nk + NM, NA);
        VecX b_mc(nk + NM);
        MatXB B(nk + NM, NB);
        B.setZero();
        for (int i = 0; i < nk; ++i) {
            A_mc.row(i) = Q.J_e.row(S->keep[i]);
            b_mc[i] = Q.Vdot_r[S->keep[i]] - Q.drift[S->keep[i]];
            B.row(i) = Q.J_eb.row(S->keep[i]);
        }
        VecM rate;
        if (S->coupling) {
            rate = hbm_dot_qdot(q, v).template topRows<NM>();
        } else {
            pin::computeJointJacobiansTimeVariation(S->model, *S->data, CRef(Map(q, NV)), CRef(Map(v, NV)));
            rate = subtree_momentum_rate(Q, qdot);
        }
        const Eigen::Map<const VecM> Kmc(gains + FBM_GAIN_KMC), hold(mom_hold);
        A_mc.bottomRows<NM>() = Q.H_mom;
        b_mc.tail<NM>() = (Kmc.array() * (hold - Q.L_mom).array()).matrix() - rate;
        MinNorm solver;
        solver.compute(A_mc);
        g0 = solver.solve(b_mc);
        G = -solver.solve(B);
    } else {
        MinNorm solver;
        solver.compute(Q.J_e);
        g0 = solver.solve(Q.Vdot_r - Q.drift);
        G = -solver.solve(Q.J_eb);
        if (mode == 0) {
            const Eigen::Map<const VecB> Kvs(gains + FBM_GAIN_KVS);
            const VecB w = (Kvs.array() * v_b.array()).matrix() - hbm_dot_qdot(q, v);
            const MatAB Ht = Q.H_bm.transpose();
            const MatAB PHt = Ht - solver.solve((Q.J_e * Ht).eval());
            const MatBB HPHt = Q.H_bm * PHt;
            g0 += PHt * Eigen::PartialPivLU<MatBB>(HPHt).solve(w);
            g0 -= gains[FBM_GAIN_KL] * (qdot - solver.solve((Q.J_e * qdot).eval()));  // -K_L P qdot
        }
    }
    VecB vdot_b;
    if (S->base_acceleration == "model") {
        const VecB spring = (S->Db.array() * v_b.array()).matrix()
                            + (S->Kb.array() * (qm.head<NB>() - S->qrest_b).array()).matrix();
        const MatBB lhs = Q.H_b + Q.H_bm * G;
        vdot_b = Eigen::PartialPivLU<MatBB>(lhs).solve(-(Q.H_bm * g0 + Q.c_b + spring));
    } else {
        vdot_b = Eigen::Map<const VecB>(vdot_b_meas);
    }
    const VecA qddot_r = g0 + G * vdot_b;
    const VecA tau = Q.H_m * qddot_r + Q.c_m + (S->Dm.array() * qdot.array()).matrix()
                     + Q.H_bm.transpose() * vdot_b;
    static const int offsets[FBM_LAW_N_OUT] = FBM_LAW_OUT_OFFSETS;
    mapped<VecA>(out + offsets[FBM_LAW_OUT_TAU]) = tau;
    mapped<VecA>(out + offsets[FBM_LAW_OUT_QDDOT_R]) = qddot_r;
    mapped<VecB>(out + offsets[FBM_LAW_OUT_VDOT_B]) = vdot_b;
    out[offsets[FBM_LAW_OUT_DETA]] = Q.detA;
    out[offsets[FBM_LAW_OUT_MARGIN]] = Q.margin;
    mapped<VecM>(out + offsets[FBM_LAW_OUT_MOMENTUM]) = Q.L_mom;
}

} // namespace pin_baseline
} // namespace bench
