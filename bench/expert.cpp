// The expert Pinocchio baseline (see expert.hpp and bench/notes.md, "The expert baseline"):
// Pinocchio header-only (no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so no call goes into the
// wheel's precompiled libpinocchio_default, and no Eigen::Ref<VectorXd> argument), on a joint
// collection of the joint types the model has (bench/pin_model.hpp), fixed-size Eigen for
// everything the baseline owns, one Data and nothing allocated per call.
//
// A law is three of Pinocchio's passes, the fastest combination measured (computeAllTerms,
// which fills the same and more in one pass, is slower here: bench/notes.md), and dense algebra
// on their results:
// - computeJointJacobiansTimeVariation (oMi, v, ov, J, dJ): the tip's Jacobian, velocity and
//   classical drift (getFrameJacobian, getFrameJacobianTimeVariation, LOCAL_WORLD_ALIGNED:
//   drift = dJ v), and (d/dt H_bm) qdot, for which Pinocchio has no call, by an O(n) pass over
//   the bodies (arm_momentum; not the O(n^2) Coriolis matrix);
// - crba in the WORLD convention (M, Ag) and nonLinearEffects (nle);
// - one Householder QR J_e^T = Q [R; 0], applied to H_bm^T and qdot: H_bm Q = [C_1, B],
//   det A = det R det B det Q, the reaction margin from B^-1, the VS null-space term
//   Q_2 B^-1 w, the switching-free law's damped reaction (B^-1 w above its margin threshold,
//   a QR of [B; lambda I] below it), the self-motion damping -K_L Q_2 (Q_2^T qdot), and the
//   base row of eq. 1 in the QR's coordinates; MC extends the QR by the momentum rows (a QR
//   of the k_mom columns left in the null space of the kept tip rows) and solves for qddot_r
//   and its Jacobian in Vdot_b at once;
// - the torque of eq. 17 from the rows of M.
#define BENCH_AXIS_MODEL
#include "pin_model.hpp"  // first: it sets Boost.Variant's get (see there)

#include "expert.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"

#include "rk4.hpp"

extern "C" {
#include "fbm_model.h"
}

#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
#error "the expert baseline is compiled header-only: no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION"
#endif

namespace bench {
namespace expert {
namespace {

namespace pin = pinocchio;

constexpr int NV = FBM_NV, NB = FBM_NB, NA = FBM_NA, NT = FBM_NT, NM = FBM_NMOM;
constexpr int NN = NA - NT;  // the null space of J_e
static_assert(NN >= NB, "A = [J_e; H_bm] needs m + k <= n");

template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;
template <int R>
using Vec = Eigen::Matrix<double, R, 1>;
using ConstMap = Eigen::Map<const Vec<NV>>;
using TaskQr = Eigen::HouseholderQR<Mat<NA, NT>>;
// MC's kept tip rows (at most NT), and its columns left in their null space
using KeepQr = Eigen::HouseholderQR<Eigen::Matrix<double, NA, Eigen::Dynamic, 0, NA, NT>>;
using RestQr = Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, NM, 0, NA, NM>>;
// right-hand sides [b0, -E] of MC's rows (at most NA)
using McRhs = Eigen::Matrix<double, Eigen::Dynamic, NB + 1, 0, NA, NB + 1>;

struct Setup {
    AxisModel model;
    std::unique_ptr<AxisData> data;
    pin::FrameIndex ee = 0, base = 0;
    pin::JointIndex base_joint = 0;
    std::vector<int> rows, keep, axes;
    bool keep_all = false, coupling = true, model_base_acceleration = true;
    Vec<NB> Kb, Db, q_rest;
    Vec<NA> Dm;
};

Setup *S = nullptr;

// What every law needs: J_e, J_eb, rhs0 in the je_frame's coordinates and the task rows.
struct Terms {
    Mat<NV, NV> M;  // both triangles
    Vec<NV> nle;
    Mat<NT, NA> J_e;
    Mat<NT, NB> J_eb;
    Vec<NT> rhs0;  // Vdot_r - drift: the tip equation's right-hand side at Vdot_b = 0
    Eigen::Matrix3d Rt;  // R_b^T
    Eigen::Vector3d w_b;  // the je_frame's angular velocity, world frame

    auto H_b() const { return M.topLeftCorner<NB, NB>(); }
    auto H_bm() const { return M.topRightCorner<NB, NA>(); }
};

Eigen::Vector3d vee_skew(const Eigen::Matrix3d &E)
{
    return 0.5 * Eigen::Vector3d(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1));
}

// rows of blockdiag(Rt, Rt) X
template <class X>
Mat<NT, X::ColsAtCompileTime> in_base_rows(const Eigen::Matrix3d &Rt, const Eigen::MatrixBase<X> &x)
{
    Mat<6, X::ColsAtCompileTime> y;
    y.template topRows<3>().noalias() = Rt * x.template topRows<3>();
    y.template bottomRows<3>().noalias() = Rt * x.template bottomRows<3>();
    Mat<NT, X::ColsAtCompileTime> out;
    for (int i = 0; i < NT; ++i) out.row(i) = y.row(S->rows[i]);
    return out;
}

// the resolved acceleration of eq. 15, world frame
Vec<6> resolved_acceleration(const pin::SE3 &tip, const Vec<6> &V_e, const double *ref, const double *gains)
{
    const Eigen::Map<const Eigen::Vector3d> p_d(ref + FBM_REF_P_D);
    const Eigen::Map<const Eigen::Matrix3d> R_d(ref + FBM_REF_R_D);
    const Eigen::Map<const Vec<6>> V_d(ref + FBM_REF_V_D), A_d(ref + FBM_REF_VDOT_D);
    const Eigen::Map<const Vec<6>> Kp(gains + FBM_GAIN_KP), Kd(gains + FBM_GAIN_KD);
    Vec<6> error;
    error << p_d - tip.translation(), vee_skew(R_d * tip.rotation().transpose());
    return A_d + Kd.cwiseProduct(V_d - V_e) + Kp.cwiseProduct(error);
}

// The arm's spatial momentum when only the arm moves, h = sum_i I_i m_i (world frame, about
// the origin; m_i = sum over the arm joints b up to body i of S_b qdot_b), and its rate with
// qdot held, dh = sum_i [v_i x* (I_i m_i) + I_i (dm_i - v_i x m_i)] (dm_i: the same sum of
// dS_b qdot_b, dS_b = v_b x S_b): H_bm qdot = S_a . h for every base column a, so
// (d/dt H_bm) qdot = dS_a . h + S_a . dh. Needs oMi, ov, J and dJ of the current state.
struct ArmMomentum {
    pin::Force h = pin::Force::Zero(), dh = pin::Force::Zero();
};

ArmMomentum arm_momentum(const Vec<NA> &qdot)
{
    const auto &m = S->model;
    const auto &d = *S->data;
    ArmMomentum a;
    pin::Motion u = pin::Motion::Zero(), du = pin::Motion::Zero();
    for (pin::JointIndex j = NB + 1; j < (pin::JointIndex)m.njoints; ++j) {
        const int col = (int)j - 1;
        u += pin::Motion(d.J.col(col)) * qdot[col - NB];
        du += pin::Motion(d.dJ.col(col)) * qdot[col - NB];
        const pin::Inertia I = d.oMi[j].act(m.inertias[j]);
        const pin::Force f = I * u;
        a.h += f;
        a.dh += d.ov[j].cross(f) + I * (du - d.ov[j].cross(u));
    }
    return a;
}

Vec<NB> coupling_rate(const ArmMomentum &a)
{
    const auto &d = *S->data;
    Vec<NB> out;
    for (int c = 0; c < NB; ++c) out[c] = d.dJ.col(c).dot(a.h.toVector()) + d.J.col(c).dot(a.dh.toVector());
    return out;
}

// The tip's Jacobian, velocity and classical drift (LOCAL_WORLD_ALIGNED, from J and dJ), then
// M (crba, WORLD) and the nonlinear effects; the arm's momentum when `momentum` is set.
void compute_terms(const double *q, const double *v, const double *ref, const double *gains, bool momentum,
                   Terms &T, ArmMomentum &arm)
{
    const auto &m = S->model;
    auto &d = *S->data;
    const ConstMap qm(q), vm(v);
    pin::computeJointJacobiansTimeVariation(m, d, qm, vm);
    const pin::SE3 &tip = pin::updateFramePlacement(m, d, S->ee);
    T.Rt = pin::updateFramePlacement(m, d, S->base).rotation().transpose();
    T.w_b = d.ov[S->base_joint].angular();
    Mat<6, NV> J, dJ;
    J.setZero();
    dJ.setZero();
    pin::getFrameJacobian(m, d, S->ee, pin::LOCAL_WORLD_ALIGNED, J);
    pin::getFrameJacobianTimeVariation(m, d, S->ee, pin::LOCAL_WORLD_ALIGNED, dJ);
    const Mat<NT, NV> J_rows = in_base_rows(T.Rt, J);
    T.J_e = J_rows.rightCols<NA>();
    T.J_eb = J_rows.leftCols<NB>();
    T.rhs0 = in_base_rows(T.Rt, resolved_acceleration(tip, J * vm, ref, gains) - dJ * vm);
    if (momentum) arm = arm_momentum(vm.tail<NA>());
    pin::crba(m, d, qm, pin::Convention::WORLD);
    T.M = d.M;
    T.M.triangularView<Eigen::StrictlyLower>() = T.M.transpose();
    pin::nonLinearEffects(m, d, qm, vm);
    T.nle = d.nle;
}

// J_e^T = Q [R; 0] and what the laws take from it.
struct TaskFactors {
    TaskQr qr;
    Mat<NB, NT> C1;  // H_bm Q_1
    Mat<NB, NN> B;   // H_bm Q_2
    Mat<NN, NB> B_pinv;
    Vec<NN> qdot_null;  // Q_2^T qdot
    double detA = 0.0, margin = 0.0;

    // R^-T b, b a column or a matrix of them
    template <class Rhs>
    Mat<NT, Rhs::ColsAtCompileTime> r_transpose_solve(const Eigen::MatrixBase<Rhs> &b) const
    {
        const auto R = qr.matrixQR().template topLeftCorner<NT, NT>().template triangularView<Eigen::Upper>();
        return R.transpose().solve(b);
    }
};

template <class Qr>
double det_q(const Qr &qr)
{
    double s = 1.0;
    for (int i = 0; i < qr.hCoeffs().size(); ++i) s = qr.hCoeffs()[i] != 0.0 ? -s : s;
    return s;
}

void factor_task(const Terms &T, const Vec<NA> &qdot, TaskFactors &F)
{
    F.qr.compute(T.J_e.transpose());
    Mat<NA, NB + 1> X;
    X << T.H_bm().transpose(), qdot;
    X.applyOnTheLeft(F.qr.householderQ().adjoint());
    F.C1 = X.topLeftCorner<NT, NB>().transpose();
    F.B = X.bottomLeftCorner<NN, NB>().transpose();
    F.qdot_null = X.bottomRightCorner<NN, 1>();
    const double det_r = F.qr.matrixQR().diagonal().prod();
    if constexpr (NN == NB) {  // A square: det A = det R det B det Q
        F.B_pinv = F.B.inverse();
        F.detA = det_r * F.B.determinant() * det_q(F.qr);
    } else {  // det(A A^T) = det(J_e J_e^T) det(B B^T)
        const Mat<NB, NB> BBt = F.B * F.B.transpose();
        F.B_pinv = F.B.transpose() * BBt.inverse();
        F.detA = det_r * det_r * BBt.determinant();
    }
    // k / (|H_bm|_F |(H_bm P_Je)^+|_F), |(H_bm P_Je)^+|_F = |B^+|_F
    F.margin = NB / (T.H_bm().norm() * F.B_pinv.norm());
}

Vec<NB> spring_force(const double *q, const double *v)
{
    const ConstMap qm(q), vm(v);
    return S->Db.cwiseProduct(vm.head<NB>()) + S->Kb.cwiseProduct(qm.head<NB>() - S->q_rest);
}

// Vdot_b: the base row of eq. 1 with qddot = qddot_r, lhs Vdot_b = -known, or the measured one
Vec<NB> base_acceleration(const Mat<NB, NB> &lhs, const Vec<NB> &known, const double *vdot_b_meas)
{
    if (!S->model_base_acceleration) return Eigen::Map<const Vec<NB>>(vdot_b_meas);
    return lhs.partialPivLu().solve(-known);
}

struct Command {
    Vec<NA> qddot_r;
    Vec<NB> vdot_b;
};

// The laws the baseline writes; every mode of the generated header names one (LAWS below).
enum class Law { vs, vs_off, mc, sr };

// The switching-free law's reaction in the null space of J_e, B^# w with the damped inverse
// B^# = (B^T B + lambda^2 I)^-1 B^T: lambda^2 = (sr_lambda |H_bm|_F)^2 (1 - (margin / sr_eps)^2)^2
// below sr_eps, zero above it (then B^+ w, the inverse the factorisation already has); damped,
// the least-squares solution of [B; lambda I] z = [w; 0] by a Householder QR (no normal
// equations), w = K_vs v_b - sr_h (d/dt H_bm) qdot.
Vec<NN> sr_reaction(const Terms &T, const TaskFactors &F, const ArmMomentum &arm, const double *v,
                    const double *gains)
{
    const Eigen::Map<const Vec<NB>> Kvs(gains + FBM_GAIN_KVS);
    const Vec<NB> w = Kvs.cwiseProduct(ConstMap(v).head<NB>()) - gains[FBM_GAIN_SR_H] * coupling_rate(arm);
    const double x = F.margin / std::max(gains[FBM_GAIN_SR_EPS], 1e-300);
    if (!(x < 1.0)) return F.B_pinv * w;
    const double lam = gains[FBM_GAIN_SR_LAMBDA] * T.H_bm().norm() * (1.0 - x * x);
    Mat<NB + NN, NN> stacked;
    stacked << F.B, lam * Mat<NN, NN>::Identity();
    Vec<NB + NN> rhs;
    rhs << w, Vec<NN>::Zero();
    return Eigen::HouseholderQR<Mat<NB + NN, NN>>(stacked).solve(rhs);
}

// VS, VS off and SR in the QR's coordinates: qddot_r = Q [R^-T (rhs0 - J_eb Vdot_b); tail]
Command task_law(Law law, const Terms &T, const TaskFactors &F, const ArmMomentum &arm, const double *q,
                 const double *v, const double *gains, const double *vdot_b_meas)
{
    Vec<NN> tail = Vec<NN>::Zero();
    if (law == Law::vs) {
        const Eigen::Map<const Vec<NB>> Kvs(gains + FBM_GAIN_KVS);
        const Vec<NB> w = Kvs.cwiseProduct(ConstMap(v).head<NB>()) - coupling_rate(arm);
        tail = F.B_pinv * w - gains[FBM_GAIN_KL] * F.qdot_null;
    } else if (law == Law::sr) {
        tail = sr_reaction(T, F, arm, v, gains) - gains[FBM_GAIN_KL] * F.qdot_null;
    }
    const Vec<NT> y0 = F.r_transpose_solve(T.rhs0);
    const Mat<NT, NB> Y = F.r_transpose_solve(T.J_eb);
    Command c;
    c.vdot_b = base_acceleration(T.H_b() - F.C1 * Y, F.C1 * y0 + F.B * tail + T.nle.head<NB>() + spring_force(q, v),
                                 vdot_b_meas);
    c.qddot_r << y0 - Y * c.vdot_b, tail;
    c.qddot_r.applyOnTheLeft(F.qr.householderQ());
    return c;
}

// MC's momentum map H_mom and its rate (d/dt H_mom) qdot
struct Momentum {
    Mat<NM, NA> H;
    Vec<NM> rate;
};

// H_mom: H_bm, or the subtree's linear momentum in the je_frame, R_b^T Ag_lin[:, k:] (crba's Ag
// about the world origin; every arm joint is in the subtree); its rate from the arm's momentum,
// R_b^T (dh_lin - w_b x h_lin), when `arm` is given.
Momentum mc_momentum(const Terms &T, const ArmMomentum *arm)
{
    Momentum out;
    if (S->coupling) {
        out.H = T.H_bm().topRows<NM>();
        if (arm) out.rate = coupling_rate(*arm).head<NM>();
        return out;
    }
    const Mat<3, NA> H = T.Rt * S->data->Ag.topRows<3>().rightCols<NA>();
    Eigen::Vector3d rate = Eigen::Vector3d::Zero();
    if (arm) rate = T.Rt * (arm->dh.linear() - T.w_b.cross(arm->h.linear()));
    for (int i = 0; i < NM; ++i) {
        out.H.row(i) = H.row(S->axes[i]);
        out.rate[i] = rate[S->axes[i]];
    }
    return out;
}

// Minimum-norm solutions of A_mc x = rhs (each column), A_mc = [J_keep; H_mom]: the QR of
// J_keep^T = Q_k [R_k; 0] extended, A_mc^T = Q_k diag(I, Q_2) [[R_k, X_1]; [0, R_2]; 0] with
// Q_k^T H_mom^T = [X_1; X_2] and X_2 = Q_2 [R_2; 0].
template <class Qr>
Mat<NA, NB + 1> mc_solve(const Qr &qk, const Mat<NM, NA> &H_mom, const McRhs &rhs)
{
    const int nk = (int)qk.matrixQR().cols(), rest = NA - nk;
    Mat<NA, NM> Z = H_mom.transpose();
    Z.applyOnTheLeft(qk.householderQ().adjoint());
    const RestQr q2(Z.bottomRows(rest));
    const auto Rk = qk.matrixQR().topLeftCorner(nk, nk).template triangularView<Eigen::Upper>();
    const auto R2 = q2.matrixQR().template topRows<NM>().template triangularView<Eigen::Upper>();
    Mat<NA, NB + 1> x = Mat<NA, NB + 1>::Zero();
    x.topRows(nk) = Rk.transpose().solve(rhs.topRows(nk));
    x.middleRows(nk, NM) = R2.transpose().solve(rhs.bottomRows(NM) - Z.topRows(nk).transpose() * x.topRows(nk));
    x.bottomRows(rest).applyOnTheLeft(q2.householderQ());
    x.applyOnTheLeft(qk.householderQ());
    return x;
}

Command mc_law(const Terms &T, const TaskFactors &F, const Momentum &mom, const double *q, const double *v,
               const double *mom_hold, const double *gains, const double *vdot_b_meas)
{
    const int nk = (int)S->keep.size();
    const Vec<NA> qdot = ConstMap(v).tail<NA>();
    const Eigen::Map<const Vec<NM>> Kmc(gains + FBM_GAIN_KMC), hold(mom_hold);
    McRhs rhs = McRhs::Zero(nk + NM, NB + 1);
    for (int i = 0; i < nk; ++i) {
        rhs(i, 0) = T.rhs0[S->keep[i]];
        rhs.row(i).tail<NB>() = -T.J_eb.row(S->keep[i]);
    }
    rhs.col(0).tail<NM>() = Kmc.cwiseProduct(hold - mom.H * qdot) - mom.rate;
    Mat<NA, NB + 1> x;
    if (S->keep_all) {
        x = mc_solve(F.qr, mom.H, rhs);
    } else {
        Eigen::Matrix<double, NA, Eigen::Dynamic, 0, NA, NT> Jt(NA, nk);
        for (int i = 0; i < nk; ++i) Jt.col(i) = T.J_e.row(S->keep[i]).transpose();
        x = mc_solve(KeepQr(Jt), mom.H, rhs);
    }
    const Vec<NA> g0 = x.col(0);
    const Mat<NA, NB> G = x.rightCols<NB>();
    Command c;
    c.vdot_b = base_acceleration(T.H_b() + T.H_bm() * G, T.H_bm() * g0 + T.nle.head<NB>() + spring_force(q, v),
                                 vdot_b_meas);
    c.qddot_r = g0 + G * c.vdot_b;
    return c;
}

// The law of every mode of the generated header, in mode order (FBM_MODES: codegen/contract.py):
// a mode added to the contract without a law here does not compile (expert_<term> undeclared).
constexpr Law expert_ctrl_vs = Law::vs, expert_ctrl_vs_off = Law::vs_off, expert_ctrl_mc = Law::mc,
              expert_ctrl_sr = Law::sr;
#define EXPERT_LAW(mode, term, name) expert_##term,
constexpr Law LAWS[FBM_N_MODES] = {FBM_MODES(EXPERT_LAW)};
#undef EXPERT_LAW

template <int N>
void put(double *out, int block, const Vec<N> &x)
{
    static const int offsets[FBM_LAW_N_OUT] = FBM_LAW_OUT_OFFSETS;
    Eigen::Map<Vec<N>>(out + offsets[block]) = x;
}

void read_options(const Config &c)
{
    if (c.str("zeta") != "eq21") throw std::runtime_error("expert: only zeta = eq21 is written");
    if (c.str("nullspace") != "pinv") throw std::runtime_error("expert: only nullspace = pinv is written");
    const std::string base_acceleration = c.str("base_acceleration");
    if (base_acceleration != "model" && base_acceleration != "delayed")
        throw std::runtime_error("expert: base_acceleration = " + base_acceleration + " is not written");
    S->model_base_acceleration = base_acceleration == "model";
    S->rows = c.ints("task_rows");
    S->keep = c.ints("mc_keep");
    S->keep_all = (int)S->keep.size() == NT;
    for (int i = 0; S->keep_all && i < NT; ++i) S->keep_all = S->keep[i] == i;
    S->coupling = c.str("mc_momentum") == "coupling";
    if (!S->coupling) S->axes = c.ints("mc_momentum_axes");
    if ((int)(S->coupling ? NB : S->axes.size()) != NM || (int)S->rows.size() != NT)
        throw std::runtime_error("expert: the config's task or momentum rows differ from the header's");
    const auto kb = c.nums("base_stiffness"), db = c.nums("base_damping"), dm = c.nums("arm_damping"),
               qr = c.nums("q_rest");
    for (int i = 0; i < NB; ++i) S->Kb[i] = kb[i], S->Db[i] = db[i], S->q_rest[i] = qr[i];
    for (int i = 0; i < NA; ++i) S->Dm[i] = dm[i];
}

// What the formulas above assume of the kinematic tree: one-DOF joints, the base joints
// first, every arm joint in the subtree of every base joint and of the momentum subtree.
void check_structure(const Config &c)
{
    const auto &m = S->model;
    const auto &d = *S->data;
    for (pin::JointIndex j = 1; j < (pin::JointIndex)m.njoints; ++j)
        if (m.nvs[j] != 1 || m.idx_vs[j] != (int)j - 1 || m.parents[j] != j - 1)
            throw std::runtime_error("expert: a chain of one-DOF joints only");
    for (pin::JointIndex j = 1; j <= (pin::JointIndex)NB; ++j)
        if (m.idx_vs[j] + d.nvSubtree[j] != NV) throw std::runtime_error("expert: an arm joint outside a base joint's subtree");
    const pin::JointIndex root = m.getJointId(c.str("subtree_joint"));
    if (!S->coupling && (m.idx_vs[root] != NB || d.nvSubtree[root] != NA))
        throw std::runtime_error("expert: the momentum subtree must hold the arm");
}

} // namespace

void init(const Config &c)
{
    static Setup setup;
    S = &setup;
    const auto g = c.nums("gravity");
    S->model = axis_model(describe_urdf(c.str("urdf")), Eigen::Vector3d(g[0], g[1], g[2]));
    S->data.reset(new AxisData(S->model));
    if (S->model.nv != NV || c.integer("k") != NB || c.integer("n") != NA || c.integer("m") != NT)
        throw std::runtime_error("expert: the config's dimensions differ from the generated header's");
    S->ee = S->model.getFrameId(c.str("ee_frame"));
    S->base = S->model.getFrameId(c.str("je_frame"));
    S->base_joint = S->model.frames[S->base].parentJoint;
    read_options(c);
    check_structure(c);
}

std::string describe()
{
    return "fd: aba (Convention::WORLD); control: computeJointJacobiansTimeVariation, crba (WORLD), "
           "nonLinearEffects, getFrameJacobian and getFrameJacobianTimeVariation (LOCAL_WORLD_ALIGNED), "
           "(d/dt H_bm) qdot and the subtree momentum by an O(n) pass over the bodies, one fixed-size Householder "
           "QR of J_e^T for the minimum-norm solves, det A, the reaction margin and the null-space term, extended "
           "by the momentum rows for MC; SR's damped reaction by a QR of [B; lambda I] where it is damped; "
           "revolute joints about negative axes as RX/RY/RZ on a six-type joint collection; header-only, "
           "compiled with the build's flags";
}

void fd(const double *q, const double *v, const double *tau, double *vdot)
{
    const ConstMap qm(q), vm(v);
    Vec<NV> tau_all;
    tau_all.head<NB>() = -spring_force(q, v);
    tau_all.tail<NA>() = Eigen::Map<const Vec<NA>>(tau) - S->Dm.cwiseProduct(vm.tail<NA>());
    Eigen::Map<Vec<NV>> out(vdot);
    out = pin::aba(S->model, *S->data, qm, vm, tau_all, pin::Convention::WORLD);
}

void rk4(double *q, double *v, const double *tau, double dt)
{
    rk4_step<NV>(fd, q, v, tau, dt);
}

void ctrl(int mode, const double *q, const double *v, const double *ref, const double *mom_hold,
          const double *gains, const double *vdot_b_meas, double *out)
{
    const Law law = LAWS[mode];
    Terms T;
    ArmMomentum arm;
    const bool rates = law != Law::vs_off;  // VS, SR and MC need (d/dt H_bm) qdot or (d/dt H_mom) qdot
    compute_terms(q, v, ref, gains, rates, T, arm);
    const Vec<NA> qdot = ConstMap(v).tail<NA>();
    TaskFactors F;
    factor_task(T, qdot, F);
    const Momentum mom = mc_momentum(T, rates ? &arm : nullptr);
    const Command c = law == Law::mc ? mc_law(T, F, mom, q, v, mom_hold, gains, vdot_b_meas)
                                     : task_law(law, T, F, arm, q, v, gains, vdot_b_meas);
    Vec<NV> acc;
    acc << c.vdot_b, c.qddot_r;
    const Vec<NA> tau = T.M.bottomRows<NA>() * acc + T.nle.tail<NA>() + S->Dm.cwiseProduct(qdot);
    put(out, FBM_LAW_OUT_TAU, tau);
    put(out, FBM_LAW_OUT_QDDOT_R, c.qddot_r);
    put(out, FBM_LAW_OUT_VDOT_B, c.vdot_b);
    put(out, FBM_LAW_OUT_DETA, Vec<1>(F.detA));
    put(out, FBM_LAW_OUT_MARGIN, Vec<1>(F.margin));
    put(out, FBM_LAW_OUT_MOMENTUM, Vec<NM>(mom.H * qdot));
}

} // namespace expert
} // namespace bench
