/* Calling CasADi-generated functions: see genfn.h. */
#include <stddef.h>

#include "genfn.h"

genfn_status_t genfn_check(const genfn_t *fn)
{
    casadi_int sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0, i, n_out;
    if (fn->work(&sz_arg, &sz_res, &sz_iw, &sz_w) != 0 || sz_arg > GENFN_ARG_SIZE ||
        sz_res > GENFN_RES_SIZE || sz_iw > GENFN_IW_SIZE || sz_w > GENFN_W_SIZE) {
        return GENFN_ERR_WORK;
    }
    n_out = fn->n_out();
    for (i = 0; i < n_out; ++i) {
        /* CasADi's patterns: nrow, ncol, then 1 for dense, or colind[ncol + 1] (colind[0] = 0)
         * and row[nnz] for compressed columns, dense when colind[ncol] = nrow * ncol. */
        const casadi_int *sp = fn->sparsity_out(i);
        if (sp == NULL || (sp[2] != 1 && sp[2 + sp[1]] != sp[0] * sp[1])) {
            return GENFN_ERR_SPARSITY;
        }
    }
    return GENFN_OK;
}

int genfn_call(const genfn_t *fn, genfn_work_mem_t *mem, const double *const *in, int n_in,
               double *const *out, int n_out)
{
    int i;
    if (n_in > GENFN_ARG_SIZE || n_out > GENFN_RES_SIZE) {
        return -1;
    }
    for (i = 0; i < n_in; ++i) {
        if (in[i] == NULL) { /* the generated code reads every input (codegen/generate.py) */
            return -1;
        }
        mem->arg[i] = in[i];
    }
    for (i = 0; i < n_out; ++i) {
        mem->res[i] = out[i];
    }
    return fn->eval(mem->arg, mem->res, mem->iw, mem->w, 0);
}
