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

/* The number of entries of a CasADi sparsity pattern (nrow, ncol, then 1 for dense, or
 * colind[ncol + 1] and row[nnz]). */
static casadi_int pattern_nnz(const casadi_int *sp)
{
    return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]];
}

static int sizes_match(genfn_sparsity_t sparsity, int n, const int *sizes)
{
    int i;
    for (i = 0; i < n; ++i) {
        const casadi_int *sp = sparsity((casadi_int)i);
        if (sp == NULL || pattern_nnz(sp) != (casadi_int)sizes[i]) {
            return 0;
        }
    }
    return 1;
}

genfn_status_t genfn_check_layout(const genfn_t *fn, int n_in, const int *in_sizes, int n_out,
                                  const int *out_sizes)
{
    if (fn->n_in() != (casadi_int)n_in || fn->n_out() != (casadi_int)n_out ||
        !sizes_match(fn->sparsity_in, n_in, in_sizes) || !sizes_match(fn->sparsity_out, n_out, out_sizes)) {
        return GENFN_ERR_LAYOUT;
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
        if (in[i] == NULL) { /* the generated code reads every input (codegen/emit/generate.py) */
            return -1;
        }
        mem->arg[i] = in[i];
    }
    for (i = 0; i < n_out; ++i) {
        mem->res[i] = out[i];
    }
    return fn->eval(mem->arg, mem->res, mem->iw, mem->w, 0);
}
