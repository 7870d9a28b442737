/* Calling CasADi-generated functions safely: a descriptor per function, and the checks made
 * once at init (work memory large enough, every output dense). */
#ifndef GENFN_H
#define GENFN_H

#include "fbm_model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*genfn_eval_t)(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                            casadi_real *w, int mem);
typedef int (*genfn_work_t)(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw,
                            casadi_int *sz_w);
typedef const casadi_int *(*genfn_sparsity_t)(casadi_int i);
typedef casadi_int (*genfn_count_t)(void);

typedef struct {
    genfn_eval_t eval;
    genfn_work_t work;
    genfn_sparsity_t sparsity_in;
    genfn_sparsity_t sparsity_out;
    genfn_count_t n_in;
    genfn_count_t n_out;
} genfn_t;

/* A descriptor of the generated function FBM_FN(term). */
#define GENFN(term)                                                                        \
    { FBM_FN(term), FBM_FN(term##_work), FBM_FN(term##_sparsity_in),                       \
      FBM_FN(term##_sparsity_out), FBM_FN(term##_n_in), FBM_FN(term##_n_out) }

/* Work arrays of one caller, sized from the generated macros (overridable for fault tests). */
#ifndef GENFN_ARG_SIZE
#define GENFN_ARG_SIZE FBM_ATLEAST1(FBM_SZ_ARG)
#endif
#ifndef GENFN_RES_SIZE
#define GENFN_RES_SIZE FBM_ATLEAST1(FBM_SZ_RES)
#endif
#ifndef GENFN_IW_SIZE
#define GENFN_IW_SIZE FBM_ATLEAST1(FBM_SZ_IW)
#endif
#ifndef GENFN_W_SIZE
#define GENFN_W_SIZE FBM_ATLEAST1(FBM_SZ_W)
#endif

typedef struct {
    const casadi_real *arg[GENFN_ARG_SIZE];
    casadi_real *res[GENFN_RES_SIZE];
    casadi_int iw[GENFN_IW_SIZE];
    casadi_real w[GENFN_W_SIZE];
} genfn_work_mem_t;

typedef enum {
    GENFN_OK = 0,
    GENFN_ERR_WORK = 1,      /* more work memory than the arrays hold */
    GENFN_ERR_SPARSITY = 2,  /* an output is not dense */
    GENFN_ERR_LAYOUT = 3     /* the number or the sizes of the inputs or outputs differ */
} genfn_status_t;

/* Check that fn fits the work arrays and that all its outputs are dense. */
genfn_status_t genfn_check(const genfn_t *fn);

/* Check that fn has n_in inputs and n_out outputs of the given numbers of entries (the layout
 * the caller was compiled for, e.g. FBM_LAW_IN_SIZES): a library generated for another layout
 * is refused instead of read out of bounds. */
genfn_status_t genfn_check_layout(const genfn_t *fn, int n_in, const int *in_sizes, int n_out,
                                  const int *out_sizes);

/* Evaluate fn: inputs and outputs as arrays of pointers (n_in and n_out entries; n_in is
 * every input of fn, none null: the generated code reads every input, codegen/emit/generate.py).
 * Returns the generated function's own return value (0 on success), -1 for a null input. */
int genfn_call(const genfn_t *fn, genfn_work_mem_t *mem, const double *const *in, int n_in,
               double *const *out, int n_out);

#ifdef __cplusplus
}
#endif

#endif /* GENFN_H */
