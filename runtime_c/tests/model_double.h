/* A test double of a model's generated functions, for the C tests of the runtime's own logic.
 *
 * The runtime is compiled as for use, against a model's header (-DFBM_MODEL_HEADER, the
 * dimensions, the laws' layout and the modes of codegen/contract.py), and linked with
 * model_double.c instead of the model's generated C. The double defines the functions the
 * runtime calls under their generated names:
 *   - every law of FBM_MODES (a mode added to the contract gets its law here with no edit):
 *     returns the outputs the test put in g_double_out and records what it was given in
 *     g_double_in, so a test scripts det A, the margin, the base acceleration and the momentum
 *     step by step and reads back which law ran with which held momentum and K_L;
 *   - tip: the tip at the origin, orientation the identity, whatever q;
 *   - fd: independent damped oscillators with a closed-form solution,
 *       vdot_i = -g_double_w2[i] (q_i - q_rest_i) - g_double_c[i] v_i + (i >= FBM_NB ? tau_{i - FBM_NB} : 0);
 *   - fd_param: the same oscillators, its plant parameters (fourth input) not read: a run with
 *     a drawn plant integrates the double's fd.
 * Every input and output is dense; no work memory. */
#ifndef MODEL_DOUBLE_H
#define MODEL_DOUBLE_H

#include "fbm_model.h"

/* What every law returns (qddot_r is zero). */
typedef struct {
    double tau[FBM_NA];
    double vdot_b[FBM_NB];
    double det_a;
    double margin;
    double momentum[FBM_NMOM];
} double_law_out_t;

/* What the last law call was given. */
typedef struct {
    int mode;                    /* FBM_MODE_* of the law that ran, -1 before any call */
    long calls;                  /* law calls so far */
    double mom_hold[FBM_NMOM];   /* its mom_hold input */
    double kl;                   /* the K_L entry of its gains input */
} double_law_in_t;

extern double_law_out_t g_double_out;
extern double_law_in_t g_double_in;

/* The oscillators of fd: squared natural frequencies (1/s^2) and damping (1/s). */
extern double g_double_w2[FBM_NV];
extern double g_double_c[FBM_NV];

#endif /* MODEL_DOUBLE_H */
